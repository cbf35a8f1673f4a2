"""The turn check: a one-joint hinge read across the axis the clouds turn about is moved onto it."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.stats import wasserstein_distance

from pipeline.refinement.turn_axes import checked_turn_axis, turn_spread
from tests.refinement.turning import FRAME, FRAMES, door_clouds, flap_clouds, one_hinge

Array = NDArray[np.float64]


def _angle_deg(a: Array, b: Array) -> float:
    return float(np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1))))


def test_the_points_keep_their_spread_along_the_axis_they_turn_about() -> None:
    points, _ = door_clouds()
    axis = np.array([0.3, -0.4, 0.5]) / np.linalg.norm([0.3, -0.4, 0.5])
    along = points @ axis
    expected = np.mean([wasserstein_distance(along[t], along[t - 1]) for t in range(1, FRAMES)])
    assert turn_spread(points, axis) == pytest.approx(expected, rel=1e-9)  # scipy's distance
    along_hinge = turn_spread(points, np.array([0.0, 0.0, 1.0]))
    assert along_hinge < 0.3 * min(turn_spread(points, np.array(a, float)) for a in ([1, 0, 0], [0, 1, 0]))


def test_a_door_read_as_a_flap_gets_its_hinge_back_turning_the_way_the_clouds_do() -> None:
    for seed in range(3):
        points, states = door_clouds(seed)
        for wrong in ([0.0, 1.0, 0.0], [0.3, -1.0, 0.2]):  # a flap's hinge, and a hedge near it
            checked = checked_turn_axis(one_hinge(np.array(wrong), states), points, FRAME).joints[0]
            # The opening sense too: +states about the checked axis turn the door outwards.
            assert _angle_deg(checked.direction, np.array([0.0, 0.0, -1.0])) < 1e-6, (seed, wrong)
            assert np.array_equal(checked.states, states) and np.array_equal(checked.position, [0.3, 0, 0])


def test_a_flap_read_as_a_door_is_turned_the_other_way() -> None:
    points, states = flap_clouds()
    checked = checked_turn_axis(one_hinge(np.array([0.0, 0.0, 1.0]), states), points, FRAME).joints[0]
    assert _angle_deg(checked.direction, np.array([0.0, 1.0, 0.0])) < 1e-6


def test_right_and_several_joint_predictions_pass_unchanged() -> None:
    points, states = door_clouds()
    near = np.array([0.05, 0.0, -1.0])  # 3 degrees off the hinge: the network's, not the frame's
    right = one_hinge(near, states)
    assert checked_turn_axis(right, points, FRAME) is right
    two = one_hinge(np.array([0.0, 1.0, 0.0]), states, joints=2)  # which frames are whose is unknown
    assert checked_turn_axis(two, points, FRAME) is two
    still = np.repeat(points[:1], FRAMES, axis=0)  # nothing turns: no axis drifts less than another
    wrong = one_hinge(np.array([0.0, 1.0, 0.0]), states)
    assert checked_turn_axis(wrong, still, FRAME) is wrong
