"""The turn check: a hinge read across the axis its part turns about in the clouds is moved onto it."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.stats import wasserstein_distance

from pipeline.oksm import OKSM, Joint
from pipeline.refinement.registration import follow
from pipeline.refinement.turn_axes import checked_turn_axis, registered_axis, turn_spread
from tests.refinement.turning import FRAME, FRAMES, door_clouds, flap_clouds, one_hinge, slide_clouds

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


def test_the_registrations_name_the_frame_axis_the_part_turns_about() -> None:
    down, flap_axis = np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0])
    for seed in range(3):
        points, states = door_clouds(seed)
        for sense in (1.0, -1.0):  # signed so that the predicted states open the door as it opened
            wrong = one_hinge(flap_axis, sense * states)
            followed = follow(wrong, points)[0]
            assert followed is not None and len(followed.transforms) >= 3
            axis = registered_axis(followed, wrong.joints[0], FRAME)
            assert axis is not None and _angle_deg(axis, sense * down) < 1e-6, (seed, sense)
        flap, flap_states = flap_clouds(seed)
        door_read = one_hinge(down, flap_states)
        followed = follow(door_read, flap)[0]
        assert followed is not None
        axis = registered_axis(followed, door_read.joints[0], FRAME)
        assert axis is not None and _angle_deg(axis, flap_axis) < 1e-6, seed


def test_each_of_several_joints_is_put_on_the_axis_its_part_turns_about() -> None:
    """A door that opens, then a slide: the door, read as a flap, gets its hinge back from
    its own frames (the spreads are shared by both joints and are not consulted)."""
    points, states = door_clouds()
    half = len(states) // 2
    door_states = np.concatenate([states[:half], np.full(len(states) - half, states[half - 1])])
    frames = np.concatenate([points[:half], np.repeat(points[half - 1 : half], len(states) - half, axis=0)])
    frames[half:, :, 0] += np.linspace(0.02, 0.1, len(states) - half)[:, None]  # the whole cloud slides
    slide = Joint.with_unit_direction(
        type="prismatic",
        direction=np.array([1.0, 0.0, 0.0]),
        position=np.zeros(3),
        states=np.concatenate([np.zeros(half), np.linspace(0.02, 0.1, len(states) - half)]),
        limits=(0.0, 0.1),
    )
    for wrong in ([0.0, 1.0, 0.0], [0.6, 0.8, 0.0]):  # a flap's hinge; a hedge no snap would move
        door = one_hinge(np.array(wrong), door_states).joints[0]
        checked = checked_turn_axis(
            OKSM("cabinet", "box", "prediction", len(states), (door, slide)), frames, FRAME
        )
        assert _angle_deg(checked.joints[0].direction, np.array([0.0, 0.0, -1.0])) < 1e-6, wrong
        np.testing.assert_array_equal(checked.joints[0].position, door.position)
        assert checked.joints[1] is slide


def test_a_slide_read_as_a_hinge_gets_no_axis_from_its_registrations() -> None:
    """A drawer's panel pulled straight out: ICP turns it by a degree or so, under the least
    turn that names an axis, so a hinge predicted for it is left to the spreads."""
    points, _ = slide_clouds()
    read_as_hinge = one_hinge(np.array([0.0, 1.0, 0.0]), np.linspace(0.0, 1.2, FRAMES))
    followed = follow(read_as_hinge, points)[0]
    assert followed is not None and followed.transforms  # the panel was followed out
    assert registered_axis(followed, read_as_hinge.joints[0], FRAME) is None


def test_right_predictions_and_joints_without_frames_of_their_own_pass_unchanged() -> None:
    points, states = door_clouds()
    near = np.array([0.05, 0.0, -1.0])  # 3 degrees off the hinge: the network's, not the frame's
    right = one_hinge(near, states)
    assert checked_turn_axis(right, points, FRAME) is right
    two = one_hinge(np.array([0.0, 1.0, 0.0]), states, joints=2)  # both move at once: whose frames?
    assert checked_turn_axis(two, points, FRAME) is two
    still = np.repeat(points[:1], FRAMES, axis=0)  # nothing turns: no axis drifts less than another
    wrong = one_hinge(np.array([0.0, 1.0, 0.0]), states)
    assert checked_turn_axis(wrong, still, FRAME) is wrong
