"""Per-sample comparison of a predicted OKSM with the true one, with SPEC.md's definitions.

- direction error: angle between the axes, sign-invariant, degrees;
- position error: distance from the true axis' reference point (``Joint.position``: the point
  of the true axis nearest the moving link's centroid in frame 0) to the predicted axis line, cm;
- state error: mean absolute error over frames, degrees (revolute) or cm (prismatic);
- DoF, type and order correctness.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.optimize import linear_sum_assignment

from pipeline.geometry import axis_angle_deg, point_line_distance
from pipeline.oksm import OKSM, Joint, JointType

Pairing = Literal["slot", "hungarian"]


def direction_error_deg(predicted: Joint, true: Joint) -> float:
    """Sign-invariant angle between the two axes, degrees in [0, 90]."""
    return float(axis_angle_deg(predicted.direction, true.direction))


def position_error_cm(predicted: Joint, true: Joint) -> float:
    """Distance from the true reference point to the predicted axis line, centimetres."""
    return 100.0 * float(point_line_distance(true.position, predicted.position, predicted.direction))


def state_error(predicted: Joint, true: Joint) -> float:
    """Mean absolute state error over frames: degrees for revolute, cm for prismatic.

    Compared in the true joint's sense: a predicted axis of opposite sign has opposite states.
    """
    if predicted.frames != true.frames:
        raise ValueError(f"states cover {predicted.frames} and {true.frames} frames")
    sign = 1.0 if float(predicted.direction @ true.direction) >= 0 else -1.0
    error = float(np.mean(np.abs(sign * predicted.states - true.states)))
    return float(np.degrees(error)) if true.type is JointType.REVOLUTE else 100.0 * error


@dataclass(frozen=True)
class JointComparison:
    """A predicted joint against the true joint it is paired with."""

    slot: int
    """1-based position of the true joint in manipulation order (the paper's axis 1, 2, 3)."""
    true_type: JointType
    """Type of the true joint."""
    type_correct: bool
    """Whether the predicted type is the true one."""
    direction_deg: float
    """Direction error, degrees."""
    position_cm: float
    """Position error, centimetres."""
    state_error: float | None
    """State error (deg or cm by ``true_type``); None when the types differ."""


@dataclass(frozen=True)
class SampleComparison:
    """A predicted OKSM against the true one."""

    category: str
    """Category of the true object."""
    dof_true: int
    """Number of true joints."""
    dof_predicted: int
    """Number of predicted joints."""
    order_correct: bool
    """Same number of joints, and the best pairing by geometry (ties by the states) keeps the
    predicted order."""
    joints: tuple[JointComparison, ...]
    """One entry per paired joint."""

    @property
    def dof_correct(self) -> bool:
        """Whether the joint count is right."""
        return self.dof_true == self.dof_predicted


#: Weight of the states' mean absolute difference (radians or metres, as stored) in the
#: pairing cost: small enough to decide only between joints the geometry cannot tell apart
#: (two doors on one hinge line, side-by-side drawers), whose order is then their timing.
STATE_TIE_BREAK = 1e-4


def _pair_cost(predicted: OKSM, true: OKSM) -> np.ndarray:
    """Dissimilarity of every (predicted, true) pair: radians plus metres plus 1 for another
    type, ties broken by the states (``STATE_TIE_BREAK``)."""
    cost = np.zeros((predicted.dof, true.dof))
    for i, p in enumerate(predicted.joints):
        for j, t in enumerate(true.joints):
            cost[i, j] = np.radians(direction_error_deg(p, t)) + position_error_cm(p, t) / 100.0
            cost[i, j] += 0.0 if p.type == t.type else 1.0
            if p.frames == t.frames:
                sign = 1.0 if float(p.direction @ t.direction) >= 0 else -1.0
                cost[i, j] += STATE_TIE_BREAK * float(np.mean(np.abs(sign * p.states - t.states)))
    return cost


def compare(predicted: OKSM, true: OKSM, pairing: Pairing = "slot") -> SampleComparison:
    """Compare two OKSMs. ``slot`` pairs joint k with joint k (the prediction claims the order);
    ``hungarian`` pairs them by least geometric cost (``scipy.optimize.linear_sum_assignment``)."""
    cost = _pair_cost(predicted, true)
    rows, cols = linear_sum_assignment(cost) if cost.size else (np.array([], int), np.array([], int))
    order_correct = predicted.dof == true.dof and bool(np.all(rows == cols))
    if pairing == "slot":
        count = min(predicted.dof, true.dof)
        pairs = list(zip(range(count), range(count), strict=True))
    else:
        pairs = list(zip(rows.tolist(), cols.tolist(), strict=True))
    joints = []
    for i, j in pairs:
        p, t = predicted.joints[i], true.joints[j]
        same_type = p.type == t.type
        joints.append(
            JointComparison(
                slot=j + 1,
                true_type=t.type,
                type_correct=same_type,
                direction_deg=direction_error_deg(p, t),
                position_cm=position_error_cm(p, t),
                state_error=state_error(p, t) if same_type else None,
            )
        )
    return SampleComparison(
        category=true.category,
        dof_true=true.dof,
        dof_predicted=predicted.dof,
        order_correct=order_correct,
        joints=tuple(sorted(joints, key=lambda c: c.slot)),
    )
