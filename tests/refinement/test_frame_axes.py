"""The snap: directions near an object-frame axis put on it, hedges between two axes kept."""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from pipeline.networks.targets import object_frame
from pipeline.oksm import OKSM
from pipeline.refinement.frame_axes import nearest_frame_axis, snapped_to_frame
from tests.conftest import make_joint

#: A camera looking down at 30° from 1.5 m, turned 40° about the world's vertical.
POSE = np.eye(4)
POSE[:3, :3] = (
    Rotation.from_euler("z", 40, degrees=True) * Rotation.from_euler("x", -120, degrees=True)
).as_matrix()
POSE[:3, 3] = [0.3, -1.2, 1.5]
OBJECT = object_frame(POSE, np.empty((0, 0, 3)), math.radians(25.0))


def _in_camera(local: list[float]) -> np.ndarray:
    vector = np.asarray(local, np.float64)
    return OBJECT.T @ (vector / np.linalg.norm(vector))


def _off_deg(direction: np.ndarray, local_axis: list[float]) -> float:
    return math.degrees(math.acos(min(abs(float(direction @ _in_camera(local_axis))), 1.0)))


def test_an_axis_off_the_frame_is_turned_onto_its_nearest_axis_with_its_sign() -> None:
    tilt = math.radians(0.5)
    off_y = _in_camera([math.sin(tilt), -math.cos(tilt), 0.0])
    snapped = nearest_frame_axis(off_y, OBJECT)
    np.testing.assert_allclose(snapped, -OBJECT[1], atol=1e-12)  # the frame's -y, in the camera frame
    assert np.isclose(math.degrees(math.acos(snapped @ off_y)), 0.5)


def test_directions_near_an_axis_are_put_on_it_and_hedges_between_two_stay() -> None:
    near = make_joint("revolute", direction=_in_camera([0.0, -0.4, -1.0]))  # 21.8° off -z
    hedge = make_joint("revolute", direction=_in_camera([1.0, 0.9, 0.0]))  # 42° off x, 48° off y
    slide = make_joint("prismatic", direction=_in_camera([1.0, 0.05, 0.1]))
    predicted = OKSM("obj", "fridge", "prediction", 12, (near, hedge, slide))
    snapped = snapped_to_frame(predicted, OBJECT, 30.0)
    np.testing.assert_allclose(snapped.joints[0].direction, -OBJECT[2], atol=1e-12)  # the sign kept
    np.testing.assert_array_equal(snapped.joints[1].direction, hedge.direction)
    np.testing.assert_allclose(snapped.joints[2].direction, OBJECT[0], atol=1e-12)
    for after, before in zip(snapped.joints, predicted.joints, strict=True):
        np.testing.assert_array_equal(after.position, before.position)
        np.testing.assert_array_equal(after.states, before.states)
        assert after.type == before.type
    assert _off_deg(snapped_to_frame(predicted, OBJECT, 20.0).joints[0].direction, [0, 0, 1]) > 21.0
    assert snapped_to_frame(predicted, OBJECT, 0.0) == predicted
