"""Predicted hinge lines moved to where the clouds say the parts turn about.

Each revolute joint is fitted on its own frames: from the last before its predicted states
move to the last before another joint's do. Points of the window's first frame farther than
``MOVED_SPACINGS`` point spacings (at least ``MOVED_M``) from every point of the frame of
largest predicted turn are the part where it was (the clouds are sampled afresh each frame,
so a fixed gap below their spacing calls most points moved). ICP (open3d, point-to-point,
correspondences within ``CHAINED_SHARE`` of the object's extent) registers that part onto
each later frame's whole cloud, each frame started from the one before: a step at a time it
follows the part whatever the predicted states say. Each registration is then refined onto
where the part has gone (that frame's points off the first's, within ``MOVED_SHARE``), so
that the standing body beside the hinge does not pull it. Where that gives no centre near
the line (a laptop's lid slides along its base), the part is registered onto where it has
gone from the predicted turn instead. Of either, the registrations of frames the predicted
states turn at least ``MIN_TURN_DEG``, that match at least ``MIN_FITNESS`` of the part and
turn at least ``MIN_ICP_TURN_DEG`` about an axis within ``MAX_AXIS_DEG`` of the predicted
direction share one centre of rotation across it (least squares over all of them: a flat
door slides along itself in any one registration, less so in all at once); the hinge line is
moved through it, unless that is more than ``MAX_SHIFT_SHARE`` of the extent away.
Directions and states stay as predicted."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import open3d as o3d
from numpy.typing import NDArray
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from pipeline.geometry import nearest_point_on_line, rotation_about_axis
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
#: Largest angle (degrees) between a registration's rotation axis and the predicted direction.
MAX_AXIS_DEG = 10.0
#: Least turn (degrees) of a registration that counts: a smaller one places the centre poorly.
MIN_ICP_TURN_DEG = 5.0
#: Largest move of a hinge line, as a share of the extent: beyond it the clouds are not trusted.
MAX_SHIFT_SHARE = 0.2
#: Fewest moved points a registration needs, in either frame.
MIN_POINTS = 20
#: A joint has begun to move once its predicted state is this far from its first (deg, m).
ONSET_DEG, ONSET_M = 3.0, 0.01


def _cloud(points: Array) -> o3d.geometry.PointCloud:
    return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))


@dataclass(frozen=True)
class _Reference:
    """A cloud's tree and the gap beyond which a point is off it."""

    tree: cKDTree
    gap: float
    """``MOVED_SPACINGS`` times the cloud's median neighbour spacing, at least ``MOVED_M``."""

    @classmethod
    def of(cls, cloud: Array) -> _Reference:
        tree = cKDTree(cloud)
        spacing = float(np.median(tree.query(cloud, k=2)[0][:, 1]))
        return cls(tree, max(MOVED_M, MOVED_SPACINGS * spacing))

    def off(self, points: Array) -> Array:
        """The ``points`` farther than ``gap`` from every point of the cloud."""
        off: Array = points[self.tree.query(points)[0] > self.gap]
        return off


@dataclass(frozen=True)
class _Part:
    """What both ways of registering share over a joint's window."""

    was: Array
    """The part where it was: first-frame points off the frame of largest predicted turn."""
    first: _Reference
    """The window's first frame."""
    extent: float
    """The object's extent (frame 0's box diagonal), m."""


def _turn(rotation: Array) -> tuple[float, Array]:
    """Angle (degrees) and unit axis of ``rotation`` (3, 3); the axis is zero without a turn."""
    vector = Rotation.from_matrix(rotation).as_rotvec()
    angle = float(np.linalg.norm(vector))
    return float(np.degrees(angle)), vector / angle if angle > 1e-12 else np.zeros(3)


def turning_centre(transforms: list[Array], direction: Array) -> Array | None:
    """The point, across unit ``direction``, that rigid ``transforms`` ((4, 4) each) all turn
    about (least squares), of those turning at least ``MIN_ICP_TURN_DEG`` about an axis within
    ``MAX_AXIS_DEG`` of ``direction``; None when there is none."""
    rows, values = [], []
    for transform in transforms:
        rotation, translation = transform[:3, :3], transform[:3, 3]
        angle, axis = _turn(rotation)
        if angle >= MIN_ICP_TURN_DEG and abs(float(axis @ direction)) >= np.cos(np.radians(MAX_AXIS_DEG)):
            rows.append(np.eye(3) - rotation)  # R c + t = c for c on the axis, along it aside
            values.append(translation - (translation @ direction) * direction)
    if not rows:
        return None
    centre: Array = np.linalg.lstsq(np.concatenate(rows), np.concatenate(values), rcond=None)[0]
    return centre - (centre @ direction) * direction


def _onset(joint: Joint) -> int:
    """The first frame whose predicted state is ``ONSET_DEG`` / ``ONSET_M`` from the first's."""
    states = np.asarray(joint.states, np.float64)
    scale = np.radians(ONSET_DEG) if joint.type is JointType.REVOLUTE else ONSET_M
    moving = np.flatnonzero(np.abs(states - states[0]) > scale)
    return int(moving[0]) if len(moving) else len(states)


def _window(onsets: list[int], k: int, frames: int) -> tuple[int, int]:
    """Frames ``first``..``last`` of joint ``k``: from the last before it moves to the last
    before another joint starts moving."""
    first = max(onsets[k] - 1, 0)
    later = [o for i, o in enumerate(onsets) if i != k and o > first]
    return first, (min(later) - 1 if later else frames - 1)


def _icp(source: Array, target: Array, distance: float, start: Array) -> tuple[Array, float]:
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


def _chained(joint: Joint, points: Array, part: _Part) -> list[Array]:
    """Transforms (4, 4) of ``part`` where it was in ``points`` ((T, N, 3): the joint's window)
    onto each later frame's whole cloud, each started from the one before, of the frames
    ``joint`` turns ``MIN_TURN_DEG`` and more whose registration matches ``MIN_FITNESS`` of the
    part; each then refined onto where the part has gone (``_onto_gone``)."""
    states = np.asarray(joint.states, np.float64) - float(joint.states[0])
    pose, transforms = np.eye(4), []
    for t in range(1, len(points)):
        pose, fitness = _icp(part.was, points[t], CHAINED_SHARE * part.extent, pose)
        if abs(states[t]) >= np.radians(MIN_TURN_DEG) and fitness >= MIN_FITNESS:
            refined = _onto_gone(part, points[t], pose)
            transforms.append(pose if refined is None else refined)
    return transforms


def _onto_gone(part: _Part, frame: Array, start: Array) -> Array | None:
    """The transform (4, 4) of ``part`` where it was onto where it has gone in ``frame`` (its
    points off the window's first), from ``start``, within ``MOVED_SHARE`` of the extent; None
    where too few points moved or ICP matches under ``MIN_FITNESS`` of the part."""
    gone = part.first.off(frame)
    if len(gone) < MIN_POINTS:
        return None
    pose, fitness = _icp(part.was, gone, MOVED_SHARE * part.extent, start)
    return pose if fitness >= MIN_FITNESS else None


def _from_predicted(joint: Joint, points: Array, part: _Part) -> list[Array]:
    """Transforms (4, 4) of ``part`` where it was onto where it has gone (``_onto_gone``) in
    each frame ``joint`` turns ``MIN_TURN_DEG`` and more, each started from the predicted turn."""
    states = np.asarray(joint.states, np.float64) - float(joint.states[0])
    transforms = []
    for t in np.flatnonzero(np.abs(states) >= np.radians(MIN_TURN_DEG)):
        turned = rotation_about_axis(joint.direction, joint.position, states[t])[0]
        pose = _onto_gone(part, points[t], turned)
        if pose is not None:
            transforms.append(pose)
    return transforms


def moving_part(joint: Joint, points: Array, extent: float) -> _Part | None:
    """``joint``'s part where it was over ``points`` (its window), None with under
    ``MIN_POINTS`` of it."""
    states = np.asarray(joint.states, np.float64) - float(joint.states[0])
    was = _Reference.of(points[int(np.argmax(np.abs(states)))]).off(points[0])
    return _Part(was, _Reference.of(points[0]), extent) if len(was) >= MIN_POINTS else None


#: The registrations tried, in order, until one gives a centre: chained, then from the prediction.
REGISTRATIONS = (_chained, _from_predicted)


def _fitted_position(joint: Joint, points: Array, extent: float) -> Array | None:
    """The point of ``joint``'s line moved through the centre the first of ``REGISTRATIONS``
    to give one within ``MAX_SHIFT_SHARE`` of ``extent`` finds on ``points`` (its window); None
    where none does."""
    part = moving_part(joint, points, extent)
    if part is None:
        return None
    for registrations in REGISTRATIONS:
        centre = turning_centre(registrations(joint, points, part), joint.direction)
        if centre is not None:
            position = nearest_point_on_line(joint.position, centre, joint.direction)
            if np.linalg.norm(position - joint.position) <= MAX_SHIFT_SHARE * extent:
                return position
    return None


def fitted_hinge_position(oksm: OKSM, points: Array) -> OKSM:
    """``oksm`` (camera frame) with each revolute joint's line moved through the centre the
    clouds ``points`` ((T, N, 3), camera frame) turn about in its frames; a joint whose clouds
    say nothing firm, and every prismatic one, is kept as it is."""
    points = np.asarray(points, np.float64)
    if len(points) < 2 or not oksm.joints:
        return oksm
    extent = float(np.linalg.norm(points[0].max(axis=0) - points[0].min(axis=0)))
    onsets = [_onset(j) for j in oksm.joints]
    joints = list(oksm.joints)
    for k, joint in enumerate(oksm.joints):
        first, last = _window(onsets, k, len(points))
        if joint.type is not JointType.REVOLUTE or last <= first:
            continue
        window = replace(joint, states=joint.states[first : last + 1])
        position = _fitted_position(window, points[first : last + 1], extent)
        if position is not None:
            joints[k] = replace(joint, position=position)
    unchanged = all(a is b for a, b in zip(joints, oksm.joints, strict=True))
    return oksm if unchanged else replace(oksm, joints=tuple(joints))
