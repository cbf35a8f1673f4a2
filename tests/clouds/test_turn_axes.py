"""The turn check: a one-joint hinge read across the axis the clouds turn about is moved onto it."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation
from scipy.stats import wasserstein_distance

from pipeline.clouds.turn_axes import checked_turn_axis, turn_spread
from pipeline.oksm import OKSM, Joint

Array = NDArray[np.float64]
FRAMES = 10
FRAME = np.eye(3)  # the object's axes are the camera's: x out of the front, z up


def _grid(low: Array, span: Array, count: int, rng: np.random.Generator) -> Array:
    """About ``count`` points spread evenly over a box (a farthest-point sample's even cover),
    jittered by a quarter of their spacing."""
    spacing = (np.prod(span[span > 0]) / count) ** (1.0 / np.count_nonzero(span))
    axes = [np.arange(0.5, max(s / spacing, 1.0)) * spacing if s > 0 else np.zeros(1) for s in span]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return low + grid + rng.uniform(-0.25, 0.25, grid.shape) * spacing * (span > 0)


def _turning(axis: Array, hinge: Array, seed: int) -> tuple[Array, Array]:
    """(T, N, 3) clouds of a cabinet's standing sides and a front panel (x = 0.3) turning about
    ``axis`` through ``hinge``, each frame's points drawn anew with 2 mm noise; and the states (rad)."""
    rng = np.random.default_rng(seed)
    states = np.linspace(0.0, 1.2, FRAMES)
    frames = []
    for state in states:
        side = _grid(np.array([-0.4, 0.0, 0.0]), np.array([0.7, 0.0, 0.8]), 250, rng)
        top = _grid(np.array([-0.4, 0.0, 0.8]), np.array([0.7, 0.6, 0.0]), 250, rng)
        panel = _grid(np.array([0.3, 0.0, 0.0]), np.array([0.0, 0.6, 0.8]), 300, rng)
        turned = Rotation.from_rotvec(state * axis).apply(panel - hinge) + hinge
        cloud = np.concatenate([side, top, turned])
        frames.append(cloud + rng.normal(0.0, 0.002, cloud.shape))
    count = min(len(f) for f in frames)
    return np.stack([f[:count] for f in frames]), states


def _door(seed: int = 0) -> tuple[Array, Array]:
    """A door on the front (x = 0.3), hinged on its left edge (y = 0), opening outwards."""
    return _turning(np.array([0.0, 0.0, -1.0]), np.array([0.3, 0.0, 0.0]), seed)


def _flap(seed: int = 0) -> tuple[Array, Array]:
    """A flap on the front hinged on its bottom edge (z = 0), falling open outwards."""
    return _turning(np.array([0.0, 1.0, 0.0]), np.array([0.3, 0.0, 0.0]), seed)


def _predicted(direction: Array, states: Array, joints: int = 1) -> OKSM:
    joint = Joint.with_unit_direction(
        type="revolute",
        direction=direction,
        position=np.array([0.3, 0.0, 0.0]),
        states=states,
        limits=(float(states.min()), float(states.max())),
    )
    return OKSM("cabinet", "storage_furniture", "prediction", len(states), (joint,) * joints)


def _angle_deg(a: Array, b: Array) -> float:
    return float(np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1))))


def test_the_points_keep_their_spread_along_the_axis_they_turn_about() -> None:
    points, _ = _door()
    axis = np.array([0.3, -0.4, 0.5]) / np.linalg.norm([0.3, -0.4, 0.5])
    along = points @ axis
    expected = np.mean([wasserstein_distance(along[t], along[t - 1]) for t in range(1, FRAMES)])
    assert turn_spread(points, axis) == pytest.approx(expected, rel=1e-9)  # scipy's distance
    along_hinge = turn_spread(points, np.array([0.0, 0.0, 1.0]))
    assert along_hinge < 0.3 * min(turn_spread(points, np.array(a, float)) for a in ([1, 0, 0], [0, 1, 0]))


def test_a_door_read_as_a_flap_gets_its_hinge_back_turning_the_way_the_clouds_do() -> None:
    for seed in range(3):
        points, states = _door(seed)
        for wrong in ([0.0, 1.0, 0.0], [0.3, -1.0, 0.2]):  # a flap's hinge, and a hedge near it
            checked = checked_turn_axis(_predicted(np.array(wrong), states), points, FRAME).joints[0]
            # The opening sense too: +states about the checked axis turn the door outwards.
            assert _angle_deg(checked.direction, np.array([0.0, 0.0, -1.0])) < 1e-6, (seed, wrong)
            assert np.array_equal(checked.states, states) and np.array_equal(checked.position, [0.3, 0, 0])


def test_a_flap_read_as_a_door_is_turned_the_other_way() -> None:
    points, states = _flap()
    checked = checked_turn_axis(_predicted(np.array([0.0, 0.0, 1.0]), states), points, FRAME).joints[0]
    assert _angle_deg(checked.direction, np.array([0.0, 1.0, 0.0])) < 1e-6


def test_right_and_several_joint_predictions_pass_unchanged() -> None:
    points, states = _door()
    near = np.array([0.05, 0.0, -1.0])  # 3 degrees off the hinge: the network's, not the frame's
    right = _predicted(near, states)
    assert checked_turn_axis(right, points, FRAME) is right
    two = _predicted(np.array([0.0, 1.0, 0.0]), states, joints=2)  # which frames are whose is unknown
    assert checked_turn_axis(two, points, FRAME) is two
    still = np.repeat(points[:1], FRAMES, axis=0)  # nothing turns: no axis drifts less than another
    wrong = _predicted(np.array([0.0, 1.0, 0.0]), states)
    assert checked_turn_axis(wrong, still, FRAME) is wrong
