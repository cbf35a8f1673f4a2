"""The refinement's steps in order: the snap, the turn check, then the hinge fit."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.refinement.refine import Refinement
from pipeline.scoring.comparison import position_error_cm
from tests.refinement.turning import FRAME, HINGE, door_clouds, one_hinge


def test_a_hedge_snapped_onto_a_flap_hinge_is_then_checked_against_the_door_clouds() -> None:
    points, states = door_clouds()
    flap = one_hinge(np.array([0.0, 1.0, 0.35]), states)  # 19° off the flap's y: a door read as a flap
    snapped_only = Refinement(turn_check=False).apply(flap, points, FRAME).joints[0]
    np.testing.assert_allclose(snapped_only.direction, [0.0, 1.0, 0.0], atol=1e-12)
    checked = Refinement().apply(flap, points, FRAME).joints[0]
    np.testing.assert_allclose(checked.direction, [0.0, 0.0, -1.0], atol=1e-12)  # opening outwards


def test_a_snap_angle_outside_0_to_90_degrees_is_refused() -> None:
    with pytest.raises(ValueError, match="snap_deg must be in \\[0, 90\\] degrees, not 120"):
        Refinement(snap_deg=120.0)


def test_the_hinge_fit_runs_on_the_checked_direction_and_can_be_left_off() -> None:
    points, states = door_clouds(density=12.0)
    true = one_hinge(np.array([0.0, 0.0, -1.0]), states).joints[0]
    flap = one_hinge(np.array([0.0, 1.0, 0.35]), states, position=HINGE + np.array([0.0, 0.06, 0.0]))
    fitted = Refinement().apply(flap, points, FRAME).joints[0]
    assert position_error_cm(fitted, true) < 2.5
    unfitted = Refinement(hinge_fit=False).apply(flap, points, FRAME).joints[0]
    assert position_error_cm(unfitted, true) == pytest.approx(6.0)
