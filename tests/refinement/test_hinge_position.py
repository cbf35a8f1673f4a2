"""The hinge fit: a one-joint hinge's line moved through the centre the moved points turn about."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.geometry import point_line_distance, rotation_about_axis
from pipeline.oksm import OKSM, Joint
from pipeline.refinement.hinge_position import REGISTRATIONS, fitted_hinge_position, turning_centre
from pipeline.refinement.registration import moving_part
from pipeline.scoring.comparison import position_error_cm
from tests.refinement.turning import HINGE, door_clouds, one_hinge

DOWN = np.array([0.0, 0.0, -1.0])  # the door's hinge, signed so that its states open it outwards
DENSE = 12.0  # about 1 cm between points on the door, as FPS leaves on a shard's 1024 points


def test_the_centre_of_turns_is_found_across_their_axis() -> None:
    axis = np.array([0.0, 0.6, 0.8])
    through = np.array([0.5, -0.2, 1.0])
    turns = list(rotation_about_axis(axis, through, np.radians([2.0, 30.0, 60.0])))
    centre = turning_centre(turns, axis)
    assert centre is not None
    np.testing.assert_allclose(centre, through - (through @ axis) * axis, atol=1e-9)
    assert turning_centre(turns[:1], axis) is None  # 2°: too little turn to place it
    across = rotation_about_axis(np.array([0.0, 0.8, -0.6]), through, np.radians([30.0, 60.0]))
    assert turning_centre(list(across), axis) is None  # turns about another axis say nothing of this one


@pytest.mark.parametrize("scale", [0.6, 1.0, 1.4])
def test_sparse_clouds_and_wrong_states_still_place_the_hinge(scale: float) -> None:
    """800 points a frame (3-4 cm apart, as a shard's 1024 on a real-sized cabinet) and
    predicted states 40 % short or long: the part is followed a frame at a time, so a hinge
    6 cm off comes onto the true one."""
    for seed in range(3):
        points, states = door_clouds(seed=seed)
        true = one_hinge(DOWN, states).joints[0]
        predicted = one_hinge(DOWN, scale * states, position=HINGE + np.array([0.0, 0.06, 0.0]))
        fitted = fitted_hinge_position(predicted, points).joints[0]
        assert position_error_cm(fitted, true) < 0.5, (seed, position_error_cm(fitted, true))


def test_a_hinge_placed_off_the_door_edge_is_moved_near_it() -> None:
    points, states = door_clouds(density=DENSE)
    true = one_hinge(DOWN, states).joints[0]
    # Across the door; off in depth (and along the axis, which moves no line).
    for offset in ([0.0, 0.06, 0.0], [-0.03, -0.02, 0.3]):
        predicted = one_hinge(DOWN, states, position=HINGE + np.array(offset))
        before = position_error_cm(predicted.joints[0], true)
        fitted = fitted_hinge_position(predicted, points).joints[0]
        assert position_error_cm(fitted, true) < min(0.5 * before, 2.5), offset  # 6 and 3.6 cm before
        np.testing.assert_array_equal(fitted.direction, predicted.joints[0].direction)
        np.testing.assert_array_equal(fitted.states, states)


def test_what_it_cannot_fit_passes_unchanged() -> None:
    points, states = door_clouds(density=DENSE)
    still = np.repeat(points[:1], len(points), axis=0)  # nothing moved
    off = one_hinge(DOWN, states, position=HINGE + np.array([0.0, 0.06, 0.0]))
    assert fitted_hinge_position(off, still) is off
    barely = one_hinge(DOWN, np.radians(np.linspace(0.0, 8.0, len(states))))  # no frame turns 10°
    assert fitted_hinge_position(barely, points) is barely
    far = one_hinge(DOWN, states, position=HINGE + np.array([0.0, 0.5, 0.0]))  # the clouds disagree wholly
    fitted = fitted_hinge_position(far, points)
    assert fitted is far or position_error_cm(fitted.joints[0], far.joints[0]) == pytest.approx(0.0)


def test_each_joint_is_fitted_on_its_own_frames() -> None:
    """A door that opens, then a slide: the door's frames are those before the slide moves."""
    points, states = door_clouds(density=DENSE)
    half = len(states) // 2
    door_states = np.concatenate([states[:half], np.full(len(states) - half, states[half - 1])])
    frames = np.concatenate([points[:half], np.repeat(points[half - 1 : half], len(states) - half, axis=0)])
    frames[half:, :, 0] += np.linspace(0.02, 0.1, len(states) - half)[:, None]  # the whole cloud slides
    door = one_hinge(DOWN, door_states, position=HINGE + np.array([0.0, 0.05, 0.0])).joints[0]
    slide_states = np.concatenate([np.zeros(half), np.linspace(0.02, 0.1, len(states) - half)])
    slide = Joint.with_unit_direction(
        type="prismatic",
        direction=np.array([1.0, 0.0, 0.0]),
        position=np.zeros(3),
        states=slide_states,
        limits=(0.0, 0.1),
    )
    fitted = fitted_hinge_position(OKSM("cabinet", "box", "prediction", len(states), (door, slide)), frames)
    true = one_hinge(DOWN, states).joints[0]
    assert position_error_cm(fitted.joints[0], true) < 2.5  # 5 cm before
    assert fitted.joints[1] is slide


def test_each_way_of_registering_alone_finds_the_door_turning_about_its_hinge() -> None:
    """The chained registrations and, where they give no centre, those from the predicted
    turn: with the predicted states right, either places a hinge 6 cm off within 1 cm."""
    points, states = door_clouds(seed=1)
    extent = float(np.linalg.norm(points[0].max(axis=0) - points[0].min(axis=0)))
    off = one_hinge(DOWN, states, position=HINGE + np.array([0.0, 0.06, 0.0])).joints[0]
    part = moving_part(off, points, extent)
    assert part is not None
    for registrations in REGISTRATIONS:
        transforms = registrations(off, points, part)
        centre = turning_centre(transforms, DOWN)
        assert centre is not None and len(transforms) >= 3, registrations.__name__
        assert point_line_distance(centre, HINGE, DOWN) < 0.01, registrations.__name__
