"""A predicted joint's part followed through its frames by ICP: what the turn check and the hinge fit read.

Each joint owns a window of frames: from the last before its predicted states move to the
last before another joint's do. Points of the window's first frame farther than
``MOVED_SPACINGS`` point spacings (at least ``MOVED_M``) from every point of the frame of
largest predicted turn are the part where it was (the clouds are sampled afresh each frame,
so a fixed gap below their spacing calls most points moved). ICP (open3d, point-to-point,
correspondences within ``CHAINED_SHARE`` of the object's extent) registers that part onto
each later frame's whole cloud, each frame started from the one before: a step at a time it
follows the part whatever the predicted states say. Each registration is then refined onto
where the part has gone (that frame's points off the first's, within ``MOVED_SHARE``), so
that the standing body beside the hinge does not pull it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import open3d as o3d
from numpy.typing import NDArray
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from pipeline.oksm import OKSM, Joint, JointType

Array = NDArray[np.float64]

#: Least distance (m) to the other frame's nearest point of a point that moved.
MOVED_M = 0.01
#: ... and in point spacings (the median distance between neighbours of the other frame).
MOVED_SPACINGS = 1.5
#: Least predicted turn (degrees) of a frame registered.
MIN_TURN_DEG = 10.0
#: ICP's correspondence distance, as a share of the object's extent (frame 0's box diagonal):
#: chained onto whole clouds, and onto the moved points.
CHAINED_SHARE, MOVED_SHARE = 0.03, 0.02
#: Least share of the moved points ICP matches for a registration to count.
MIN_FITNESS = 0.3
#: Fewest moved points a registration needs, in either frame.
MIN_POINTS = 20
#: A joint has begun to move once its predicted state is this far from its first (deg, m).
ONSET_DEG, ONSET_M = 3.0, 0.01


def _cloud(points: Array) -> o3d.geometry.PointCloud:
    return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))


@dataclass(frozen=True)
class Reference:
    """A cloud's tree and the gap beyond which a point is off it."""

    tree: cKDTree
    gap: float
    """``MOVED_SPACINGS`` times the cloud's median neighbour spacing, at least ``MOVED_M``."""

    @classmethod
    def of(cls, cloud: Array) -> Reference:
        tree = cKDTree(cloud)
        spacing = float(np.median(tree.query(cloud, k=2)[0][:, 1]))
        return cls(tree, max(MOVED_M, MOVED_SPACINGS * spacing))

    def off(self, points: Array) -> Array:
        """The ``points`` farther than ``gap`` from every point of the cloud."""
        off: Array = points[self.tree.query(points)[0] > self.gap]
        return off


@dataclass(frozen=True)
class Part:
    """A joint's part over its window, as every registration of it starts."""

    was: Array
    """The part where it was: first-frame points off the frame of largest predicted turn."""
    first: Reference
    """The window's first frame."""
    extent: float
    """The object's extent (frame 0's box diagonal), m."""


def extent_of(points: Array) -> float:
    """The object's extent: the diagonal (m) of the box around frame 0 of ``points`` (T, N, 3)."""
    return float(np.linalg.norm(points[0].max(axis=0) - points[0].min(axis=0)))


def turn(rotation: Array) -> tuple[float, Array]:
    """Angle (degrees) and unit axis of ``rotation`` (3, 3); the axis is zero without a turn."""
    vector = Rotation.from_matrix(rotation).as_rotvec()
    angle = float(np.linalg.norm(vector))
    return float(np.degrees(angle)), vector / angle if angle > 1e-12 else np.zeros(3)


def _onset(joint: Joint) -> int:
    """The first frame whose predicted state is ``ONSET_DEG`` / ``ONSET_M`` from the first's."""
    states = np.asarray(joint.states, np.float64)
    scale = np.radians(ONSET_DEG) if joint.type is JointType.REVOLUTE else ONSET_M
    moving = np.flatnonzero(np.abs(states - states[0]) > scale)
    return int(moving[0]) if len(moving) else len(states)


def windows(oksm: OKSM, frames: int) -> list[tuple[int, int]]:
    """Frames ``first``..``last`` (of ``frames``) of each joint of ``oksm``: from the last
    before it moves to the last before another joint starts moving (``last <= first``: no
    frames of its own)."""
    onsets = [_onset(joint) for joint in oksm.joints]
    spans = []
    for k, onset in enumerate(onsets):
        first = max(onset - 1, 0)
        later = [o for i, o in enumerate(onsets) if i != k and o > first]
        spans.append((first, min(later) - 1 if later else frames - 1))
    return spans


def icp(source: Array, target: Array, distance: float, start: Array) -> tuple[Array, float]:
    """Point-to-point ICP of ``source`` onto ``target`` ((N, 3) each) from ``start`` (4, 4),
    correspondences within ``distance``: the transform and the share of ``source`` matched."""
    result = o3d.pipelines.registration.registration_icp(
        _cloud(source),
        _cloud(target),
        distance,
        start,
        o3d.pipelines.registration.TransformationEstimationPointToPoint(),
        o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=50),
    )
    return np.asarray(result.transformation), float(result.fitness)


def moving_part(joint: Joint, points: Array, extent: float) -> Part | None:
    """``joint``'s part where it was over ``points`` (its window), None with under
    ``MIN_POINTS`` of it."""
    states = np.asarray(joint.states, np.float64) - float(joint.states[0])
    was = Reference.of(points[int(np.argmax(np.abs(states)))]).off(points[0])
    return Part(was, Reference.of(points[0]), extent) if len(was) >= MIN_POINTS else None


def onto_gone(part: Part, frame: Array, start: Array) -> Array | None:
    """The transform (4, 4) of ``part`` where it was onto where it has gone in ``frame`` (its
    points off the window's first), from ``start``, within ``MOVED_SHARE`` of the extent; None
    where too few points moved or ICP matches under ``MIN_FITNESS`` of the part."""
    gone = part.first.off(frame)
    if len(gone) < MIN_POINTS:
        return None
    pose, fitness = icp(part.was, gone, MOVED_SHARE * part.extent, start)
    return pose if fitness >= MIN_FITNESS else None


def chained(joint: Joint, points: Array, part: Part) -> list[Array]:
    """Transforms (4, 4) of ``part`` where it was in ``points`` ((T, N, 3): the joint's window)
    onto each later frame's whole cloud, each started from the one before, of the frames
    ``joint`` turns ``MIN_TURN_DEG`` and more whose registration matches ``MIN_FITNESS`` of the
    part; each then refined onto where the part has gone (``onto_gone``)."""
    states = np.asarray(joint.states, np.float64) - float(joint.states[0])
    pose, transforms = np.eye(4), []
    for t in range(1, len(points)):
        pose, fitness = icp(part.was, points[t], CHAINED_SHARE * part.extent, pose)
        if abs(states[t]) >= np.radians(MIN_TURN_DEG) and fitness >= MIN_FITNESS:
            refined = onto_gone(part, points[t], pose)
            transforms.append(pose if refined is None else refined)
    return transforms


@dataclass(frozen=True)
class Followed:
    """A revolute joint's part followed through its window (``chained``)."""

    first: int
    """The window's first frame."""
    last: int
    """The window's last frame."""
    part: Part
    """The part where it was."""
    transforms: list[Array]
    """The chained registrations (4, 4) of the part, in frame order."""

    def window(self, joint: Joint) -> Joint:
        """``joint`` with its states cut to the window."""
        return replace(joint, states=joint.states[self.first : self.last + 1])


def follow(oksm: OKSM, points: Array) -> list[Followed | None]:
    """Each joint of ``oksm`` (camera frame) followed through its window of ``points``
    ((T, N, 3), camera frame); None for a prismatic joint, one without frames of its own
    and one whose part has too few points. It reads only the joints' types and states, so
    the turn check and the hinge fit share it."""
    points = np.asarray(points, np.float64)
    extent = extent_of(points)
    followed: list[Followed | None] = []
    for joint, (first, last) in zip(oksm.joints, windows(oksm, len(points)), strict=True):
        followed.append(None)
        if joint.type is not JointType.REVOLUTE or last <= first:
            continue
        window, frames = replace(joint, states=joint.states[first : last + 1]), points[first : last + 1]
        part = moving_part(window, frames, extent)
        if part is not None:
            followed[-1] = Followed(first, last, part, chained(window, frames, part))
    return followed
