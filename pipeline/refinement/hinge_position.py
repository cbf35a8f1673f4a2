"""Predicted hinge lines moved to where the clouds say the parts turn about.

Each revolute joint's part is followed through its window by ICP (``registration``). Where
those chained registrations give no centre near the line (a laptop's lid slides along its
base), the part is registered onto where it has gone from the predicted turn instead. Of
either, the registrations of frames the predicted states turn at least ``MIN_TURN_DEG``,
that match enough of the part and turn at least ``MIN_ICP_TURN_DEG`` about an axis within
``MAX_AXIS_DEG`` of the predicted direction share one centre of rotation across it (least
squares over all of them: a flat door slides along itself in any one registration, less so
in all at once); the hinge line is moved through it, unless that is more than
``MAX_SHIFT_SHARE`` of the extent away. Directions and states stay as predicted."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from pipeline.geometry import nearest_point_on_line, rotation_about_axis
from pipeline.oksm import OKSM, Joint
from pipeline.refinement.registration import MIN_TURN_DEG, Followed, Part, chained, follow, onto_gone, turn

Array = NDArray[np.float64]

#: Largest angle (degrees) between a registration's rotation axis and the predicted direction.
MAX_AXIS_DEG = 10.0
#: Least turn (degrees) of a registration that counts: a smaller one places the centre poorly.
MIN_ICP_TURN_DEG = 5.0
#: Largest move of a hinge line, as a share of the extent: beyond it the clouds are not trusted.
MAX_SHIFT_SHARE = 0.2


def turning_centre(transforms: list[Array], direction: Array) -> Array | None:
    """The point, across unit ``direction``, that rigid ``transforms`` ((4, 4) each) all turn
    about (least squares), of those turning at least ``MIN_ICP_TURN_DEG`` about an axis within
    ``MAX_AXIS_DEG`` of ``direction``; None when there is none."""
    rows, values = [], []
    for transform in transforms:
        rotation, translation = transform[:3, :3], transform[:3, 3]
        angle, axis = turn(rotation)
        if angle >= MIN_ICP_TURN_DEG and abs(float(axis @ direction)) >= np.cos(np.radians(MAX_AXIS_DEG)):
            rows.append(np.eye(3) - rotation)  # R c + t = c for c on the axis, along it aside
            values.append(translation - (translation @ direction) * direction)
    if not rows:
        return None
    centre: Array = np.linalg.lstsq(np.concatenate(rows), np.concatenate(values), rcond=None)[0]
    return centre - (centre @ direction) * direction


def _from_predicted(joint: Joint, points: Array, part: Part) -> list[Array]:
    """Transforms (4, 4) of ``part`` where it was onto where it has gone (``onto_gone``) in
    each frame ``joint`` turns ``MIN_TURN_DEG`` and more, each started from the predicted turn."""
    states = np.asarray(joint.states, np.float64) - float(joint.states[0])
    transforms = []
    for t in np.flatnonzero(np.abs(states) >= np.radians(MIN_TURN_DEG)):
        turned = rotation_about_axis(joint.direction, joint.position, states[t])[0]
        pose = onto_gone(part, points[t], turned)
        if pose is not None:
            transforms.append(pose)
    return transforms


#: The registrations tried, in order, until one gives a centre: chained, then from the prediction.
REGISTRATIONS = (chained, _from_predicted)


def _registrations(joint: Joint, points: Array, followed: Followed) -> Iterator[list[Array]]:
    """The transforms of each of ``REGISTRATIONS`` in turn, made only when asked for (the
    chained ones are ``followed``'s, made once by ``follow``)."""
    yield followed.transforms
    yield _from_predicted(joint, points, followed.part)


def _fitted_position(joint: Joint, points: Array, followed: Followed) -> Array | None:
    """The point of ``joint``'s line moved through the centre the first of ``REGISTRATIONS``
    to give one within ``MAX_SHIFT_SHARE`` of the extent finds on ``points`` (its window);
    None where none does."""
    for transforms in _registrations(joint, points, followed):
        centre = turning_centre(transforms, joint.direction)
        if centre is not None:
            position = nearest_point_on_line(joint.position, centre, joint.direction)
            if np.linalg.norm(position - joint.position) <= MAX_SHIFT_SHARE * followed.part.extent:
                return position
    return None


def fitted_hinge_position(oksm: OKSM, points: Array, followed: list[Followed | None] | None = None) -> OKSM:
    """``oksm`` (camera frame) with each revolute joint's line moved through the centre the
    clouds ``points`` ((T, N, 3), camera frame) turn about in its frames (``followed``:
    ``follow`` of ``oksm``'s states, made here when None); a joint whose clouds say nothing
    firm, and every prismatic one, is kept as it is."""
    points = np.asarray(points, np.float64)
    if len(points) < 2 or not oksm.joints:
        return oksm
    joints = list(oksm.joints)
    for k, found in enumerate(follow(oksm, points) if followed is None else followed):
        if found is not None:
            window = found.window(oksm.joints[k])
            position = _fitted_position(window, points[found.first : found.last + 1], found)
            if position is not None:
                joints[k] = replace(oksm.joints[k], position=position)
    unchanged = all(a is b for a, b in zip(joints, oksm.joints, strict=True))
    return oksm if unchanged else replace(oksm, joints=tuple(joints))
