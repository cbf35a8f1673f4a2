"""PartNet-Mobility objects at real sizes: the scaled URDF's joints as SAPIEN loads them are the
ones the labels use, the size lies in its category's range, and bad objects are refused by name."""

from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pipeline.geometry import axis_angle_deg, nearest_point_on_line
from pipeline.sim import partnet
from pipeline.sim.camera import CameraConfig
from pipeline.sim.real_size import REAL_SIZE_M, draw_scale, real_size_range
from pipeline.sim.render.base import Renderer
from pipeline.sim.sample import (
    ATTEMPT_SEED_STEP,
    NotInViewError,
    SampleSettings,
    SampleTask,
    build_object,
    render_sample,
)
from pipeline.sim.sim_error import SimError
from tests.conftest import REALDATA, require
from tests.sim.conftest import PARTNET, require_sapien

KITCHEN = REALDATA / "partnet_mobility_kitchen"


@pytest.mark.parametrize("object_id", ["12553", "41083", "100189"])
def test_scaled_labels_match_sapiens_own_joints(object_id: str, tmp_path: Path) -> None:
    require_sapien()
    import sapien

    folder = require(PARTNET / object_id)
    obj = partnet.load_object(folder, np.random.default_rng(3), 3, tmp_path)
    low, high = real_size_range(obj.category)
    assert low - 1e-6 <= partnet.largest_side(obj.articulation) <= high + 1e-6
    scene = sapien.Scene()
    loader = scene.create_urdf_loader()
    loader.fix_root_link = True
    loaded = loader.load(str(obj.urdf))
    ours = obj.articulation
    q = ours.qpos(
        {name: 0.3 * joint.limits[0] + 0.7 * joint.limits[1] for name, joint in ours.joints.items()}
    )
    loaded.set_qpos(q[[ours.actuated.index(j.name) for j in loaded.get_active_joints()]].astype(np.float32))
    poses = ours.link_poses(q)
    for joint in loaded.get_active_joints():
        frame = joint.get_global_pose().to_transformation_matrix()
        direction, origin = ours.joint_frame(joint.name, q)
        assert axis_angle_deg(frame[:3, 0], direction) < 0.01, joint.name
        gap = np.linalg.norm(frame[:3, 3] - nearest_point_on_line(frame[:3, 3], origin, direction))
        assert gap < 1e-4, (joint.name, gap)
    for link in loaded.get_links():
        placed = link.entity_pose.to_transformation_matrix()
        assert np.allclose(placed[:3, 3], poses[link.name][:3, 3], atol=1e-4), link.name


def test_the_scale_gives_a_size_in_the_categorys_range() -> None:
    rng = np.random.default_rng(0)
    for category, (low, high) in REAL_SIZE_M.items():
        sizes = [draw_scale(category, 1.3, rng) * 1.3 for _ in range(50)]
        assert low <= min(sizes) and max(sizes) <= high and max(sizes) - min(sizes) > 0.3 * (high - low)
    with pytest.raises(ValueError, match="toaster"):
        draw_scale("toaster", 1.0, rng)


def test_joints_and_prismatic_ranges_scale_with_the_object(tmp_path: Path) -> None:
    folder = require(PARTNET / "12553")
    unit = partnet.load_object(folder, np.random.default_rng(3), 3)
    real = partnet.load_object(folder, np.random.default_rng(3), 3, tmp_path)
    scale = partnet.largest_side(real.articulation) / partnet.largest_side(unit.articulation)
    assert abs(scale - 1) > 0.05
    closed = unit.articulation.qpos({})
    for name, joint in unit.articulation.joints.items():
        factor = scale if joint.type == "prismatic" else 1.0
        assert np.allclose(np.array(real.articulation.joints[name].limits), np.array(joint.limits) * factor)
        origin = unit.articulation.joint_frame(name, closed)[1]
        assert np.allclose(real.articulation.joint_frame(name, closed)[1], origin * scale, atol=1e-6)


def test_objects_without_a_part_that_opens_are_refused_by_name(tmp_path: Path) -> None:
    commented = require(KITCHEN / "32354")  # its three drawer joints are commented out in the URDF
    reason = partnet.refusal(commented)
    assert (
        reason is not None
        and "32354" in reason
        and "mobility.urdf" in reason
        and "no movable joint" in reason
    )
    knobs = require(KITCHEN / "102060")  # a cooktop: knobs only
    reason = partnet.refusal(knobs)
    assert reason is not None and "102060" in reason and "knob" in reason and "no part that opens" in reason
    door = partnet.load_object(require(PARTNET / "8867"), np.random.default_rng(0), 3)
    assert [op.joint for op in door.operations] == ["joint_1"]  # the door, not its handle
    assert partnet.refusal(require(KITCHEN / "101773")) is None  # an oven: a door among its knobs
    assert partnet.refusal(require(KITCHEN / "10144")) is None  # links renamed: semantics.txt names none
    oven = partnet.load_object(KITCHEN / "101773", np.random.default_rng(0), 3)
    assert [op.joint for op in oven.operations] == ["joint_0"]  # the door, never a knob or a button
    broken = tmp_path / "7310"
    shutil.copytree(require(PARTNET / "7310"), broken)
    (broken / "mobility.urdf").write_text("<robot")
    assert "7310" in (partnet.refusal(broken) or "")
    with pytest.raises(SimError, match="32354"):
        partnet.load_object(commented, np.random.default_rng(0))


def test_a_demonstration_no_camera_could_see_is_drawn_again(
    sapien_renderer: Renderer, tmp_path: Path
) -> None:
    """7296's tray turns inside the microwave: turned before the door opens, no view shows it
    move, and the sample is drawn again from the next seed, which the row records."""
    folder = require(KITCHEN / "7296")
    settings = SampleSettings(points=256, camera=CameraConfig(width=160, height=120))
    task = SampleTask("partnet-7296-1", "microwave", "partnet", 1, "test", str(folder))
    sample = render_sample(task, settings, sapien_renderer, tmp_path)
    assert sample.row["seed"] == 1 + ATTEMPT_SEED_STEP and sample.timings.rejected_views >= 8
    assert sample.obj.order == ("joint_1", "joint_0")  # the door, then the tray behind it
    rebuilt = build_object(replace(task, seed=int(sample.row["seed"])), tmp_path / "again", 3)
    assert rebuilt.order == sample.obj.order  # the planner rebuilds it from the row's seed
    once = replace(settings, object_attempts=1)
    with pytest.raises(NotInViewError, match="7296"):
        render_sample(task, once, sapien_renderer, tmp_path)
