"""Execution by the Sawyer arm in SAPIEN: true OKSMs open their objects; a wrong axis does not."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pipeline.oksm import OKSM, Joint, JointType
from pipeline.planning.adapt import AdaptConfig
from pipeline.planning.execute import Execution, ExecutionConfig, execute
from pipeline.planning.paths import PathConfig, plan
from pipeline.planning.placement import path_score
from pipeline.planning.robot import RobotConfig, base_pose
from pipeline.sim import demonstration, procedural
from pipeline.sim.labels import camera_oksm
from pipeline.sim.procedural import CATEGORIES
from tests.conftest import REALDATA, require
from tests.sim.conftest import require_sapien

SAWYER = REALDATA / "robots" / "sawyer" / "sawyer.urdf"


@pytest.fixture
def robot() -> RobotConfig:
    require_sapien()
    return RobotConfig(urdf=str(require(SAWYER)))


def _truth(category: str, seed: int, workdir: Path):  # type: ignore[no-untyped-def]
    obj = procedural.generate(category, seed, workdir)
    demo = demonstration.plan(obj, 12, np.random.default_rng(seed), 0.4)
    return obj, camera_oksm(obj, demo, np.eye(4))


def test_true_oksms_open_the_objects(robot: RobotConfig, tmp_path: Path) -> None:
    """Three objects of every category (21), executed from their true OKSMs: at least 95 %
    open every joint to 90 % of the demonstrated opening, the hand within 3 cm of the plan."""
    outcomes = []
    for category in sorted(CATEGORIES):
        for seed in range(3):
            obj, truth = _truth(category, seed, tmp_path)
            result = execute(
                obj,
                truth,
                [j.contact_pose for j in truth.joints],
                truth,
                robot,
                PathConfig(),
                ExecutionConfig(),
            )
            outcomes.append(result)
            for joint in result.joints:
                assert joint.path_error < 1e-3  # a true plan is the mechanism's own path
    successes = [r.success for r in outcomes]
    failed = [(r.object_id, [j.reason for j in r.joints]) for r in outcomes if not r.success]
    assert np.mean(successes) >= 0.95, failed
    joints = [j for r in outcomes for j in r.joints]
    assert np.median([j.deviation for j in joints]) < 0.005
    assert np.median([j.share for j in joints]) > 0.98


def test_a_wrong_axis_fails_and_costs_force(robot: RobotConfig, tmp_path: Path) -> None:
    """A microwave door planned about an axis 25 degrees off: the door cannot follow the hand,
    the opening falls short or the deviation passes the threshold, and the grasp pulls harder."""
    obj, truth = _truth("microwave", 0, tmp_path)
    door = truth.joints[0]
    tilted = Rotation.from_rotvec(np.radians(25) * np.array([1.0, 0.0, 0.0])).apply(door.direction)
    wrong = Joint(door.type, tilted, door.position, door.states, door.limits, door.contact_pose, door.link)
    planned = OKSM(truth.object_id, truth.category, "prediction", truth.frames, (wrong,))
    grasps = [door.contact_pose]
    right = execute(obj, truth, grasps, truth, robot, PathConfig(), ExecutionConfig())
    bad = execute(obj, planned, grasps, truth, robot, PathConfig(), ExecutionConfig())
    assert right.success and not bad.success
    assert bad.joints[0].path_error > 0.05
    assert bad.joints[0].force > 5 * right.joints[0].force


def test_the_placement_search_stops_counting_losers_and_finds_the_same_best(
    robot: RobotConfig, tmp_path: Path
) -> None:
    """A roll that has missed as many waypoints as the best so far stops being solved: on
    stands near and far, every path scores what solving every roll out gives, a path given a
    limit reports a score at or over it where the best is no better, and the whole search
    stands the base where the full one does, with the same rolls and arm branches."""
    obj, truth = _truth("fridge", 1, tmp_path)
    execution = Execution(obj, robot, ExecutionConfig())
    paths = plan(truth, [j.contact_pose for j in truth.joints], PathConfig())
    seeds, rolls = execution.ik.seeds()[:3], execution.config.rolls_deg
    sweep = np.concatenate([path.positions for path in paths])
    scores = []
    for standoff, height in [(0.55, 0.0), (1.0, 0.5), (1.3, -0.5)]:
        execution.ik.world_from_base = base_pose(sweep, obj.front, standoff, height, 0.0)
        for path in paths:
            score, roll, branch = path_score(execution.ik, path, seeds, rolls)
            full = path_score(execution.ik, path, seeds, rolls, prune=False)
            assert (score, roll) == full[:2] and np.array_equal(branch, full[2]), (standoff, height)
            for limit in (1, score, score + 1):
                bounded = path_score(execution.ik, path, seeds, rolls, limit)[0]
                assert bounded == score if score < limit else bounded >= limit
            scores.append(score)
    assert min(scores) == 0 and max(scores) > 0  # reachable stands and losing rolls were both met
    pruned = execution.place(paths)
    stand = execution.ik.world_from_base
    full_search = execution.place(paths, prune=False)
    assert np.array_equal(stand, execution.ik.world_from_base) and pruned[0] == full_search[0]
    for (roll, branch), (full_roll, full_branch) in zip(pruned[1], full_search[1], strict=True):
        assert roll == full_roll and np.array_equal(branch, full_branch)


def test_the_closed_loop_opens_what_a_wrong_plan_cannot(robot: RobotConfig, tmp_path: Path) -> None:
    """A microwave door planned about a hinge 25° off and 8 cm aside, and a drawer planned as a
    hinge: open loop both fail; closed loop (refitted to where the held handle goes, the drawer
    first probed straight away from its handle) both open within the deviation threshold."""
    closed_loop = ExecutionConfig(adapt=AdaptConfig())
    obj, truth = _truth("microwave", 0, tmp_path)
    door = truth.joints[0]
    tilted = Rotation.from_rotvec(np.radians(25) * np.array([1.0, 0.0, 0.0])).apply(door.direction)
    aside = door.position + 0.08 * np.cross(door.direction, [0.0, 1.0, 0.0])
    wrong = replace(door, direction=tilted, position=aside)
    drawer, drawer_truth = _truth("drawer", 0, tmp_path / "drawer")
    slide = drawer_truth.joints[0]
    hinged = replace(
        slide,
        type=JointType.REVOLUTE,
        direction=np.array([0.0, 1.0, 0.0]),
        position=slide.contact_pose[:3, 3] + np.array([0.3, 0.0, 0.0]),
        states=slide.states / 0.3,
        limits=(slide.limits[0] / 0.3, slide.limits[1] / 0.3),
    )
    for thing, planned_joint, true_oksm in ((obj, wrong, truth), (drawer, hinged, drawer_truth)):
        name, frames = true_oksm.object_id, true_oksm.frames
        planned = OKSM(name, true_oksm.category, "prediction", frames, (planned_joint,))
        grasps = [true_oksm.joints[0].contact_pose]
        opened = execute(thing, planned, grasps, true_oksm, robot, PathConfig(), ExecutionConfig())
        adapted = execute(thing, planned, grasps, true_oksm, robot, PathConfig(), closed_loop)
        assert not opened.success, thing.object_id
        assert adapted.success, (thing.object_id, adapted.joints[0])
        assert adapted.joints[0].refits > 0 and adapted.joints[0].deviation < 0.03
    assert adapted.joints[0].probed  # the drawer gave only to a straight pull
