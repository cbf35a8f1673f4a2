"""Predicted hinges checked against the clouds: moved onto the object frame's axis the part turns about.

Two readings of the clouds, the first that speaks decides:
- **Registrations.** Each revolute joint's part is followed through its own frames by ICP
  (``registration.chained``). Where every registration turns about nearly one axis (within
  ``AGREEMENT_DEG`` of their turn-weighted mean), the largest turns ``MIN_REGISTERED_TURN_DEG``
  and that mean lies within ``REGISTERED_AXIS_DEG`` of an axis of the object frame, the hinge
  is put on that axis (signed so that the predicted states turn the part as it turned), or
  kept where it is already on it. A drawer read as a hinge turns its registrations by less;
  a lid sliding along its base turns them about scattered axes.
- **Spread.** Every point of a part turning about an axis keeps its coordinate along it, and
  the parts that stand still keep theirs, so the points' distribution along the true axis
  stays put from one frame to the next, while along an axis across it, it drifts
  (``turn_spread``, the 1-D Wasserstein distance between consecutive frames). A one-joint
  hinge whose registrations say nothing is moved onto the frame axis that drifts least when
  the predicted one drifts ``ratio`` times more. With several joints the frames would have to
  be shared out among them by the predicted states, and that made it worse
  (reports/experiments.md), so they get the registrations' reading only.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from pipeline.geometry import axis_angle_deg
from pipeline.oksm import OKSM, Joint, JointType
from pipeline.refinement.registration import Followed, follow, turn

Array = NDArray[np.float64]

#: Drift of the predicted hinge, as a multiple of the best frame axis's, above which it moves.
TURN_RATIO = 1.5
#: Smallest angle (degrees) between the predicted hinge and a frame axis worth a move.
MIN_MOVE_DEG = 10.0
#: Distance (m) to the frame before beyond which a point counts as moved (the swing's sense).
MOVED_M = 0.01
#: Frame steps the swing's sense is read from (those the predicted states turn most).
SWING_PAIRS = 3
#: Largest angle (degrees) of the registrations' mean rotation axis from the frame axis it names.
REGISTERED_AXIS_DEG = 10.0
#: Largest angle (degrees) of any one registration's rotation axis from their mean.
AGREEMENT_DEG = 15.0
#: Least turn (degrees) of the largest registration: ICP turns a drawer read as a hinge by a
#: median 12° (reports/experiments.md), the test sets' opened doors by 40° and more.
MIN_REGISTERED_TURN_DEG = 25.0


def turn_spread(points: Array, axis: Array) -> float:
    """Mean 1-D Wasserstein distance (m) between consecutive frames of ``points`` ((T, N, 3))
    projected on unit ``axis``: between two samples of N values, the mean gap between their
    sorted values (``scipy.stats.wasserstein_distance``'s, at a fraction of its time)."""
    along = np.sort(points @ axis, axis=1)
    return float(np.mean(np.abs(np.diff(along, axis=0))))


def swing_sign(joint: Joint, axis: Array, points: Array) -> float:
    """+1 or -1: the sense of ``axis`` (through ``joint.position``) in which the points that
    moved between frames ((T, N, 3)) swing as ``joint``'s states grow, over the
    ``SWING_PAIRS`` steps of largest predicted turn."""
    steps = np.abs(np.diff(np.asarray(joint.states, np.float64)))
    total = 0.0
    for t in np.argsort(-steps, kind="stable")[:SWING_PAIRS] + 1:
        distance, nearest = cKDTree(points[t - 1]).query(points[t])
        moved = distance > MOVED_M
        if moved.any():
            offsets = points[t][moved] - points[t - 1][nearest[moved]]
            velocity = np.cross(axis, points[t][moved] - joint.position)
            total += float(joint.states[t] - joint.states[t - 1]) * float(np.sum(offsets * velocity))
    return 1.0 if total >= 0 else -1.0


def registered_axis(followed: Followed, joint: Joint, frame: Array) -> Array | None:
    """The axis of ``frame`` ((3, 3), camera to object: its rows the object's axes) that
    ``joint``'s part, ``followed`` through its window, turns about, signed so that
    ``joint``'s states turn it that way; None where the registrations do not agree on one
    (``AGREEMENT_DEG``), turn too little (``MIN_REGISTERED_TURN_DEG``) or lie off every
    frame axis (``REGISTERED_AXIS_DEG``)."""
    turns = [turn(transform[:3, :3]) for transform in followed.transforms]
    if not turns:
        return None
    angles = np.array([angle for angle, _ in turns])
    largest = int(np.argmax(angles))
    if angles[largest] < MIN_REGISTERED_TURN_DEG:
        return None
    axes = np.array([axis for _, axis in turns])
    axes *= np.where(axes @ axes[largest] < 0, -1.0, 1.0)[:, None]
    mean = angles @ axes
    mean /= np.linalg.norm(mean)
    if float(axis_angle_deg(axes[angles > 0], mean).max()) > AGREEMENT_DEG:
        return None
    nearest = int(np.argmax(np.abs(frame @ mean)))
    if axis_angle_deg(frame[nearest], mean) > REGISTERED_AXIS_DEG:
        return None
    states = np.asarray(followed.window(joint).states, np.float64)
    states = states - states[0]
    opening = 1.0 if states[int(np.argmax(np.abs(states)))] >= 0 else -1.0
    axis: Array = frame[nearest] * (1.0 if frame[nearest] @ mean >= 0 else -1.0) * opening
    return axis


def _spread_checked(joint: Joint, points: Array, frame: Array, ratio: float) -> Joint:
    """``joint`` moved onto the axis of ``frame`` along which ``points`` drift least, where
    along its direction they drift more than ``ratio`` times as much (``turn_spread``)."""
    spreads = [turn_spread(points, axis) for axis in frame]
    best = frame[int(np.argmin(spreads))]
    if axis_angle_deg(best, joint.direction) < MIN_MOVE_DEG:
        return joint
    if turn_spread(points, joint.direction) <= ratio * min(spreads):
        return joint
    return replace(joint, direction=best * swing_sign(joint, best, points))


def checked_turn_axis(
    oksm: OKSM,
    points: Array,
    frame: Array,
    ratio: float = TURN_RATIO,
    followed: list[Followed | None] | None = None,
) -> OKSM:
    """``oksm`` (camera frame) with each revolute joint's direction put on the axis of
    ``frame`` ((3, 3), camera to object) its part turns about in ``points`` ((T, N, 3), camera
    frame) by the registrations of its window (``registered_axis``; ``followed``: ``follow``
    of ``oksm``'s states, made here when None); a one-joint hinge they say nothing of, on the
    axis the points drift least along where along the predicted direction they drift more
    than ``ratio`` times as much. Positions and states are kept."""
    points = np.asarray(points, np.float64)
    if len(points) < 2 or not oksm.joints:
        return oksm
    joints = list(oksm.joints)
    for k, found in enumerate(follow(oksm, points) if followed is None else followed):
        joint = oksm.joints[k]
        axis = None if found is None else registered_axis(found, joint, frame)
        if axis is not None:
            if axis_angle_deg(axis, joint.direction) >= MIN_MOVE_DEG:
                joints[k] = replace(joint, direction=axis)
        elif oksm.dof == 1 and joint.type is JointType.REVOLUTE:
            joints[k] = _spread_checked(joint, points, frame, ratio)
    unchanged = all(a is b for a, b in zip(joints, oksm.joints, strict=True))
    return oksm if unchanged else replace(oksm, joints=tuple(joints))
