"""A predicted hinge checked against the clouds: a part turning about an axis keeps its spread along it.

Every point of a part turning about an axis keeps its coordinate along that axis, and the parts
that stand still keep theirs, so the points' distribution along the true axis stays put from
one frame to the next (sampling, noise and what comes into view aside), while along an axis
across it, it drifts. ``turn_spread`` measures that drift (the 1-D Wasserstein distance between
consecutive frames); ``checked_turn_axis`` moves the hinge of a one-joint prediction onto
the object frame's axis that drifts least when the predicted one drifts ``ratio`` times more: a
door's vertical hinge read as a flap's horizontal one. With several joints the frames would have
to be shared out among them by the predicted states, and that made the check worse
(reports/experiments.md), so such predictions pass unchanged.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from pipeline.oksm import OKSM, Joint, JointType

Array = NDArray[np.float64]

#: Drift of the predicted hinge, as a multiple of the best frame axis's, above which it moves.
TURN_RATIO = 1.5
#: Smallest angle (degrees) between the predicted hinge and a frame axis worth a move.
MIN_MOVE_DEG = 10.0
#: Distance (m) to the frame before beyond which a point counts as moved (the swing's sense).
MOVED_M = 0.01
#: Frame steps the swing's sense is read from (those the predicted states turn most).
SWING_PAIRS = 3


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


def checked_turn_axis(oksm: OKSM, points: Array, frame: Array, ratio: float = TURN_RATIO) -> OKSM:
    """``oksm`` (camera frame) with its one revolute joint's direction moved onto the axis of
    ``frame`` ((3, 3), camera to object: its rows the object's axes) along which ``points``
    ((T, N, 3), camera frame) drift least, where along the predicted direction they drift more
    than ``ratio`` times as much. Position and states are kept, the axis signed so that the
    states turn the part the way the clouds show. Any other OKSM is returned as it is."""
    if len(oksm.joints) != 1 or oksm.joints[0].type is not JointType.REVOLUTE or len(points) < 2:
        return oksm
    joint, points = oksm.joints[0], np.asarray(points, np.float64)
    spreads = [turn_spread(points, axis) for axis in frame]
    best = frame[int(np.argmin(spreads))]
    if np.degrees(np.arccos(min(abs(float(best @ joint.direction)), 1.0))) < MIN_MOVE_DEG:
        return oksm
    if turn_spread(points, joint.direction) <= ratio * min(spreads):
        return oksm
    axis = best * swing_sign(joint, best, points)
    return replace(oksm, joints=(replace(joint, direction=axis),))
