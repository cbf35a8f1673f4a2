"""The planner's waypoints against the true object's kinematics (URDF forward kinematics)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pipeline.geometry import invert, make_transform
from pipeline.oksm import Joint, JointType
from pipeline.planning.paths import (
    PathConfig,
    distance_to_true_path,
    joint_path,
    plan,
    target_state,
    transform_oksm,
)
from pipeline.sim import demonstration, procedural
from pipeline.sim.hand import contact_frame
from pipeline.sim.labels import camera_oksm
from tests.conftest import make_joint, make_oksm


def _world_truth(category: str, seed: int, workdir: Path):  # type: ignore[no-untyped-def]
    obj = procedural.generate(category, seed, workdir)
    demo = demonstration.plan(obj, 12, np.random.default_rng(seed), 0.4)
    return obj, camera_oksm(obj, demo, np.eye(4))  # identity camera: the world frame


@pytest.mark.parametrize(("category", "seed"), [("fridge", 0), ("drawer", 1), ("box", 2), ("furniture", 3)])
def test_waypoints_are_the_handle_moved_by_the_true_joint(category: str, seed: int, tmp_path: Path) -> None:
    """Every waypoint of a true OKSM's plan is where forward kinematics puts the hand on the
    link at that state: on the true arc or line, and turned with the link."""
    obj, truth = _world_truth(category, seed, tmp_path)
    paths = plan(truth, [joint.contact_pose for joint in truth.joints], PathConfig())
    assert [path.index for path in paths] == list(range(truth.dof))
    for path, operation in zip(paths, obj.operations, strict=True):
        sign = 1.0 if operation.open_limit >= operation.closed else -1.0
        for state, pose in zip(path.states[::7], path.poses[::7], strict=True):
            q = obj.articulation.qpos({operation.joint: operation.closed + sign * state})
            link = obj.articulation.link_poses(q)[operation.contact.link]
            expected = link @ contact_frame(operation.contact)
            assert np.allclose(pose[:3, 3], expected[:3, 3], atol=1e-6)
            assert np.allclose(pose[:3, :3], expected[:3, :3], atol=1e-6)
        assert distance_to_true_path(path.positions, path.joint, path.positions[0]).max() < 1e-9
        steps = np.diff(path.states)
        expected_step = math.radians(1.0) if path.joint.type is JointType.REVOLUTE else 0.01
        assert np.all(np.abs(steps) <= expected_step + 1e-12) and np.abs(steps).max() > 0.9 * expected_step
        assert path.target == pytest.approx(float(np.max(path.joint.states)))


def plan_joint(joint: Joint, grasp: np.ndarray, config: PathConfig) -> np.ndarray:
    """Waypoint positions of one joint from ``grasp`` to its target."""
    return joint_path(joint, grasp, target_state(joint, config), config).positions


def test_a_wrong_axis_leaves_the_true_path() -> None:
    """Waypoints about an axis 20 degrees off leave the true arc by centimetres."""
    true = make_joint("revolute", direction=np.array([0.0, 0.0, 1.0]), position=np.array([0.0, 0.0, 1.0]))
    tilted = Rotation.from_euler("x", 20, degrees=True).apply([0.0, 0.0, 1.0])
    wrong = make_joint("revolute", direction=tilted, position=np.array([0.0, 0.0, 1.0]))
    grasp = make_transform(np.eye(3), [0.5, 0.0, 1.0])
    config = PathConfig()
    right_path = plan_joint(true, grasp, config)
    wrong_path = plan_joint(wrong, grasp, config)
    assert distance_to_true_path(right_path, true, grasp[:3, 3]).max() < 1e-9
    assert distance_to_true_path(wrong_path, true, grasp[:3, 3]).max() > 0.1


def test_targets_and_frames() -> None:
    """A user's opening replaces the demonstrated limit, in the joint's opening sense; an OKSM
    moved to another frame and back is unchanged."""
    closing = make_joint("revolute", states=-np.linspace(0, 1.0, 12), limits=(-1.0, 0.0))
    assert target_state(closing, PathConfig()) == pytest.approx(-1.0)
    assert target_state(closing, PathConfig(target_deg=60)) == pytest.approx(-math.radians(60))
    slider = make_joint("prismatic")
    assert target_state(slider, PathConfig(target_m=0.1)) == pytest.approx(0.1)
    oksm = make_oksm()
    transform = make_transform(Rotation.from_euler("xyz", [10, -30, 45], degrees=True), [0.3, -0.2, 1.0])
    back = transform_oksm(transform_oksm(oksm, transform), invert(transform))
    for a, b in zip(oksm.joints, back.joints, strict=True):
        assert np.allclose(a.direction, b.direction) and np.allclose(a.position, b.position)
        assert np.allclose(a.contact_pose, b.contact_pose)
    with pytest.raises(ValueError, match="grasp poses"):
        plan(oksm, [np.eye(4)], PathConfig())
