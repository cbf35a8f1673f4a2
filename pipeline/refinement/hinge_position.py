"""Predicted hinge lines moved to where the clouds say the parts turn about.

Each revolute joint is fitted on its own frames: from the last before its predicted states
move to the last before another joint's do. Points of a frame farther than ``MOVED_M`` from
every point of the window's first frame are where the part has gone; points of the first frame
that far from the frame of largest turn are where it was. In each frame the predicted states
have turned at least ``MIN_TURN_DEG``, ICP (open3d, point-to-point, correspondences within
``ICP_SHARE`` of the object's extent) registers where the part was onto where it has gone,
started from the predicted turn. The registrations that match at least ``MIN_FITNESS`` of their
points and turn at least ``MIN_ICP_TURN_DEG`` share one centre of rotation across the
predicted direction (least squares over all of them: a flat door slides along itself in any
one registration, less so in all at once); the hinge line is moved through it, unless that is
more than ``MAX_SHIFT_SHARE`` of the extent away. Directions and states stay as predicted.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import open3d as o3d
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from pipeline.geometry import nearest_point_on_line, rotation_about_axis
from pipeline.oksm import OKSM, Joint, JointType

Array = NDArray[np.float64]

#: Distance (m) to the first frame's nearest point beyond which a point has moved.
MOVED_M = 0.01
#: Least predicted turn (degrees) of a frame registered.
MIN_TURN_DEG = 10.0
#: ICP's correspondence distance, as a share of the object's extent (frame 0's box diagonal).
ICP_SHARE = 0.02
#: Least share of the moved points ICP matches for a registration to count.
MIN_FITNESS = 0.3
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


def _moved(points: Array, reference: cKDTree) -> Array:
    """The points farther than ``MOVED_M`` from every point of the ``reference`` tree."""
    distance, _ = reference.query(points)
    moved: Array = points[distance > MOVED_M]
    return moved


def turning_centre(transforms: list[Array], direction: Array) -> Array | None:
    """The point, across unit ``direction``, that rigid ``transforms`` ((4, 4) each) all turn
    about (least squares); None when none turns at least ``MIN_ICP_TURN_DEG``."""
    rows, values = [], []
    for transform in transforms:
        rotation, translation = transform[:3, :3], transform[:3, 3]
        if np.degrees(np.arccos(np.clip((np.trace(rotation) - 1.0) / 2.0, -1.0, 1.0))) >= MIN_ICP_TURN_DEG:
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


def _registrations(joint: Joint, points: Array, extent: float) -> list[Array]:
    """Transforms (4, 4) of the registrations, over ``points`` ((T, N, 3): the joint's window),
    of where the part was onto where it has gone that match ``MIN_FITNESS`` of their points."""
    states = np.asarray(joint.states, np.float64) - float(joint.states[0])
    was = _moved(points[0], cKDTree(points[int(np.argmax(np.abs(states)))]))
    if len(was) < MIN_POINTS:
        return []
    source, first, transforms = _cloud(was), cKDTree(points[0]), []
    for t in np.flatnonzero(np.abs(states) >= np.radians(MIN_TURN_DEG)):
        gone = _moved(points[t], first)
        if len(gone) < MIN_POINTS:
            continue
        result = o3d.pipelines.registration.registration_icp(
            source,
            _cloud(gone),
            ICP_SHARE * extent,
            rotation_about_axis(joint.direction, joint.position, states[t])[0],
            o3d.pipelines.registration.TransformationEstimationPointToPoint(),
            o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=50),
        )
        if result.fitness >= MIN_FITNESS:
            transforms.append(np.asarray(result.transformation))
    return transforms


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
        centre = turning_centre(_registrations(window, points[first : last + 1], extent), joint.direction)
        if centre is None:
            continue
        position = nearest_point_on_line(joint.position, centre, joint.direction)
        if np.linalg.norm(position - joint.position) <= MAX_SHIFT_SHARE * extent:
            joints[k] = replace(joint, position=position)
    unchanged = all(a is b for a, b in zip(joints, oksm.joints, strict=True))
    return oksm if unchanged else replace(oksm, joints=tuple(joints))
