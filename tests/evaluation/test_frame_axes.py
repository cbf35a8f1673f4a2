"""The frame-axes reference: true axes turned onto the object frame's, scored as the floor."""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from pipeline.evaluation.frame_axes import frame_axes_oksm
from pipeline.networks.targets import object_frame
from pipeline.oksm import OKSM
from pipeline.scoring.comparison import compare
from tests.conftest import make_joint

#: A camera looking down at 30° from 1.5 m, turned 40° about the world's vertical.
POSE = np.eye(4)
POSE[:3, :3] = (
    Rotation.from_euler("z", 40, degrees=True) * Rotation.from_euler("x", -120, degrees=True)
).as_matrix()
POSE[:3, 3] = [0.3, -1.2, 1.5]
FRONT_YAW = math.radians(25.0)


def _in_camera(local: np.ndarray, frame: np.ndarray) -> np.ndarray:
    return frame.T @ (local / np.linalg.norm(local))


def test_the_reference_scores_each_axis_by_its_distance_to_the_frame() -> None:
    frame = object_frame(POSE, np.empty((0, 0, 3)), FRONT_YAW)
    tilt = math.radians(0.3)
    hinge = make_joint("revolute", direction=_in_camera(np.array([0.0, 0.0, 1.0]), frame))
    lid = make_joint("revolute", direction=_in_camera(np.array([math.sin(tilt), math.cos(tilt), 0.0]), frame))
    drawer = make_joint("prismatic", direction=_in_camera(np.array([1.0, 0.02, 0.0]), frame))
    true = OKSM("obj", "box", "procedural", 12, (hinge, lid, drawer))
    reference = frame_axes_oksm(true, np.zeros((12, 8, 3)), POSE, FRONT_YAW)
    errors = [j.direction_deg for j in sorted(compare(reference, true).joints, key=lambda j: j.slot)]
    np.testing.assert_allclose(errors, [0.0, 0.3, math.degrees(math.atan(0.02))], atol=1e-6)
    for snapped, joint in zip(reference.joints, true.joints, strict=True):
        np.testing.assert_array_equal(snapped.position, joint.position)
        np.testing.assert_array_equal(snapped.states, joint.states)
        assert snapped.type == joint.type


def test_without_a_front_the_gravity_frame_alone_is_used() -> None:
    """NaN front (the clouds told none): the frame is gravity's, as the models' input is."""
    gravity = object_frame(POSE, np.empty((0, 0, 3)), math.nan)
    along = make_joint("prismatic", direction=gravity.T @ np.array([1.0, 0.0, 0.0]))
    true = OKSM("obj", "drawer", "procedural", 12, (along,))
    reference = frame_axes_oksm(true, np.zeros((12, 8, 3)), POSE, math.nan)
    assert compare(reference, true).joints[0].direction_deg < 1e-6
    turned = frame_axes_oksm(true, np.zeros((12, 8, 3)), POSE, FRONT_YAW)
    assert np.isclose(compare(turned, true).joints[0].direction_deg, 25.0)
