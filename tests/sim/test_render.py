"""Rendering: labels match SAPIEN's own joints, points reproject, and the two back-ends agree."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import open3d as o3d
import pytest
from scipy.spatial.transform import Rotation

from pipeline.geometry import axis_angle_deg, invert, point_line_distance, transform_points
from pipeline.oksm import oksm_from_dict
from pipeline.sim.camera import CameraConfig
from pipeline.sim.procedural import CATEGORIES, generate
from pipeline.sim.render.base import HAND, Renderer
from pipeline.sim.sample import SampleSettings, SampleTask, render_sample
from tests.sim.conftest import NOISELESS


def sapien_joint_axes(renderer: Any) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """SAPIEN's own axis (the x axis of each joint's global frame) and origin, world frame."""
    axes = {}
    for joint in renderer._articulation.get_active_joints():
        matrix = joint.get_global_pose().to_transformation_matrix()
        axes[joint.name] = (matrix[:3, 0], matrix[:3, 3])
    return axes


@pytest.mark.parametrize("category", sorted(CATEGORIES))
def test_sapien_loads_generated_objects_and_its_joints_match_the_labels(
    category: str, sapien_renderer: Renderer, settings: SampleSettings, workdir: Path
) -> None:
    for seed in range(2):
        task = SampleTask(f"{category}-{seed}", category, "procedural", seed, "train")
        sample = render_sample(task, settings, sapien_renderer, workdir)
        oksm = oksm_from_dict(sample.row["oksm"])
        world_from_camera = np.asarray(sample.row["camera_pose"], dtype=np.float64)
        camera_from_world = invert(world_from_camera)
        # Re-load into SAPIEN at frame 0 and read back SAPIEN's joints and links.
        sapien_renderer.load(sample.obj, settings.camera)
        active = [j.name for j in sapien_renderer._articulation.get_active_joints()]
        sapien_renderer.render(sample.demonstration.qpos[0], None, world_from_camera)
        axes = sapien_joint_axes(sapien_renderer)
        sapien_renderer.unload()
        assert sorted(active) == sorted(sample.obj.articulation.actuated)
        for joint, name in zip(oksm.joints, sample.obj.order, strict=True):
            axis, origin = axes[name]
            assert joint.type.value == sample.obj.articulation.joints[name].type
            assert axis_angle_deg(joint.direction, camera_from_world[:3, :3] @ axis) < 0.01
            assert (
                point_line_distance(
                    joint.position, transform_points(camera_from_world, origin), joint.direction
                )
                < 1e-4
            )
            assert joint.states[0] == 0.0 and joint.limits[1] > 0.0
            assert oksm.dof == sample.row["dof"] == len(sample.obj.order)


def test_states_match_sapien_link_motion(
    sapien_renderer: Renderer, settings: SampleSettings, workdir: Path
) -> None:
    """The labelled states are the motion SAPIEN's links really make between frames."""
    task = SampleTask("fridge-5", "fridge", "procedural", 5, "train")
    sample = render_sample(task, settings, sapien_renderer, workdir)
    oksm = oksm_from_dict(sample.row["oksm"])
    demo = sample.demonstration
    sapien_renderer.load(sample.obj, settings.camera)
    links = {link.name: link for link in sapien_renderer._articulation.get_links()}
    poses = []
    for f in range(settings.frames):
        sapien_renderer.render(demo.qpos[f], None, np.asarray(sample.row["camera_pose"], float))
        poses.append({n: link.get_entity_pose().to_transformation_matrix() for n, link in links.items()})
    sapien_renderer.unload()
    for joint in oksm.joints:
        for f in range(settings.frames):
            motion = poses[f][joint.link] @ invert(poses[0][joint.link])
            if joint.type.value == "revolute":
                measured = np.linalg.norm(Rotation.from_matrix(motion[:3, :3]).as_rotvec())
            else:
                measured = np.linalg.norm(motion[:3, 3])
            assert measured == pytest.approx(abs(joint.states[f]), abs=1e-4)


def _pixels(frame_xyz: np.ndarray, K: np.ndarray) -> np.ndarray:
    z = frame_xyz[:, 2]
    return np.stack(
        [K[0, 0] * frame_xyz[:, 0] / z + K[0, 2], K[1, 1] * frame_xyz[:, 1] / z + K[1, 2]], axis=1
    )


@pytest.mark.parametrize("backend", ["sapien", "open3d"])
def test_points_reproject_onto_the_depth_image(
    backend: str, request: pytest.FixtureRequest, workdir: Path
) -> None:
    renderer: Renderer = request.getfixturevalue(f"{backend}_renderer")
    settings = SampleSettings(points=512, camera=CameraConfig(width=160, height=120), noise=NOISELESS)
    sample = render_sample(
        SampleTask("drawer-1", "drawer", "procedural", 1, "train"), settings, renderer, workdir
    )
    K = np.asarray(sample.row["camera_intrinsics"], dtype=np.float64)
    for f in (0, 11):
        frame = sample.frames[f]
        v, u = np.nonzero(frame.xyz[..., 2] > 0)
        pixels = _pixels(frame.xyz[v, u].astype(np.float64), K)
        # Every rendered point projects back onto its own pixel centre (OpenCV convention).
        assert np.abs(pixels - np.stack([u, v], axis=1)).max() < 0.02
        points = np.asarray(sample.row["points"][f], dtype=np.float64)
        projected = np.round(_pixels(points, K)).astype(int)
        depth = frame.xyz[projected[:, 1], projected[:, 0], 2]
        assert np.allclose(depth, points[:, 2], atol=1e-4)
        labels = frame.link[projected[:, 1], projected[:, 0]]
        assert ((labels >= 0) | (labels == HAND)).all(), "a point on the floor or background"
        stored = np.asarray(sample.row["point_link"][f])
        assert ((stored == -1) == (labels == HAND)).all()  # the hand kept, labelled -1
    assert (np.asarray(sample.row["point_link"]) == -1).any(), "the hand is in view in some frame"


def test_the_two_back_ends_agree(sapien_renderer: Renderer, open3d_renderer: Renderer, workdir: Path) -> None:
    settings = SampleSettings(camera=CameraConfig(width=320, height=240), noise=NOISELESS)
    obj = generate("fridge", 2, workdir)
    world_from_camera = settings.camera.sample_pose(np.random.default_rng(0), *obj.bounds(), obj.front)
    qpos = obj.articulation.qpos({op.joint: 0.5 * op.open_limit for op in obj.operations})
    frames = []
    for renderer in (sapien_renderer, open3d_renderer):
        renderer.load(obj, settings.camera)
        frames.append(renderer.render(qpos, None, world_from_camera))
        renderer.unload()
    sapien_frame, open3d_frame = frames
    both = (sapien_frame.link >= 0) & (open3d_frame.link >= 0)
    assert both.sum() > 2000
    assert (sapien_frame.link[both] == open3d_frame.link[both]).mean() > 0.99
    depth_gap = np.abs(sapien_frame.xyz[..., 2] - open3d_frame.xyz[..., 2])[both]
    assert np.median(depth_gap) < 1e-3
    # Median distance of SAPIEN's points to the true surfaces (the meshes placed by our kinematics).
    scene = o3d.t.geometry.RaycastingScene()
    for mesh in obj.articulation.world_meshes(qpos).values():
        scene.add_triangles(
            o3d.core.Tensor.from_numpy(mesh.vertices.astype(np.float32)),
            o3d.core.Tensor.from_numpy(mesh.faces.astype(np.uint32)),
        )
    points = transform_points(world_from_camera, sapien_frame.xyz[sapien_frame.link >= 0].astype(np.float64))
    distance = scene.compute_distance(o3d.core.Tensor.from_numpy(points.astype(np.float32))).numpy()
    assert np.median(distance) < 1e-3


def test_the_two_sapien_shaders_give_the_same_points_and_links(
    sapien_renderer: Renderer, workdir: Path
) -> None:
    """``minimal`` reads depth from the depth buffer and back-projects it; ``default`` reads
    ``Position``: the same pixels are hit, by the same links, at the same points."""
    obj = generate("microwave", 3, workdir)
    frames = []
    for shader in ("default", "minimal"):
        camera = CameraConfig(width=320, height=240, shader=shader)
        world_from_camera = camera.sample_pose(np.random.default_rng(1), *obj.bounds(), obj.front)
        qpos = obj.articulation.qpos({op.joint: 0.7 * op.open_limit for op in obj.operations})
        sapien_renderer.load(obj, camera)
        frames.append(sapien_renderer.render(qpos, None, world_from_camera))
        sapien_renderer.unload()
    default, minimal = frames
    assert ((default.xyz[..., 2] > 0) == (minimal.xyz[..., 2] > 0)).mean() > 0.999
    assert (default.link == minimal.link).mean() > 0.999
    on_object = (default.link >= 0) & (minimal.link >= 0)
    assert on_object.sum() > 5000
    gap = np.linalg.norm(default.xyz[on_object] - minimal.xyz[on_object], axis=1)
    assert gap.max() < 5e-4, f"points differ by up to {gap.max() * 1e3:.2f} mm"


def test_links_are_told_apart_after_the_scene_has_handed_out_thousands_of_ids(
    sapien_renderer: Renderer, workdir: Path
) -> None:
    """One scene serves every object a worker renders, and each load takes new entity ids:
    a larger run passed 4096 of them. Past that, a frame's links are those of a fresh scene."""
    obj = generate("fridge", 2, workdir)
    camera = CameraConfig(width=160, height=120)
    world_from_camera = camera.sample_pose(np.random.default_rng(0), *obj.bounds(), obj.front)
    qpos = obj.articulation.qpos({op.joint: 0.6 * op.open_limit for op in obj.operations})
    frames = []
    for fillers in (0, 4200):
        scene = sapien_renderer._scene  # type: ignore[attr-defined]
        added = [scene.create_actor_builder().build_kinematic(name="filler") for _ in range(fillers)]
        for entity in added:
            scene.remove_entity(entity)
        sapien_renderer.load(obj, camera)
        ids = [link.entity.per_scene_id for link in sapien_renderer._articulation.get_links()]  # type: ignore[attr-defined]
        frames.append(sapien_renderer.render(qpos, None, world_from_camera))
        sapien_renderer.unload()
    assert min(ids) > 4096
    assert (frames[0].link >= 0).sum() > 1000
    assert len(np.unique(frames[0].link[frames[0].link >= 0])) == len(ids)
    np.testing.assert_array_equal(frames[1].link, frames[0].link)
    np.testing.assert_array_equal(frames[1].xyz, frames[0].xyz)


def test_an_unknown_shader_is_refused_when_configured() -> None:
    with pytest.raises(ValueError, match=r"unknown camera shader 'pbr'.*minimal, default"):
        CameraConfig(shader="pbr")


def test_auto_falls_back_to_open3d_with_one_log_line(tmp_path: Path) -> None:
    """With no Vulkan driver at all, ``auto`` resolves to Open3D and says so once."""
    script = (
        "import logging; logging.basicConfig(level=logging.WARNING)\n"
        "from pipeline.sim.render import resolve_backend, make_renderer\n"
        "name = resolve_backend('auto'); make_renderer(name); print('BACKEND', name)\n"
    )
    environment = {**os.environ, "VK_ICD_FILENAMES": str(tmp_path / "no-driver.json")}
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=environment, timeout=300
    )
    assert result.returncode == 0, result.stderr
    assert "BACKEND open3d" in result.stdout
    warnings = [line for line in result.stderr.splitlines() if "rendering with Open3D" in line]
    assert len(warnings) == 1, result.stderr
