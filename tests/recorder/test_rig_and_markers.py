"""The recorder's rig framing and marker placement (no rendering needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.geometry import invert, transform_points
from pipeline.recorder.markers import place_markers
from pipeline.recorder.record import RecorderConfig, plan_recording
from pipeline.recorder.rig import RigConfig
from pipeline.sim import procedural


def _pixels(rig: RigConfig, world_from_camera: np.ndarray, points: np.ndarray) -> np.ndarray:
    camera = transform_points(invert(world_from_camera), points)
    return camera[:, :2] / camera[:, 2:] * rig.focal + np.array([rig.width, rig.height]) / 2


def test_the_rig_frames_every_point_from_the_nearest_distance() -> None:
    rig = RigConfig()
    points = np.random.default_rng(0).uniform([-0.4, -0.3, 0.0], [0.4, 0.3, 0.9], (500, 3))
    first, second = rig.poses(np.random.default_rng(1), points, np.array([1.0, 0.0, 0.0]))
    border = np.array([rig.width, rig.height])
    largest = 0.0
    for pose in (first, second):
        pixels = _pixels(rig, pose, points)
        assert (pixels > 0.05 * border).all() and (pixels < 0.95 * border).all()
        largest = max(largest, float(np.abs(pixels / border - 0.5).max()))
    assert largest > 0.43  # nearest: some point sits at the 6 % margin, none far inside it
    assert np.isclose(np.linalg.norm(first[:3, 3] - second[:3, 3]), rig.baseline)


def test_a_lid_carries_tabs_and_the_base_none(tmp_path: Path) -> None:
    obj = procedural.generate("box", 1, tmp_path)
    config = RecorderConfig()
    rng = np.random.default_rng([1, 7])
    demo, _ = plan_recording(obj, config, rng)
    samples = [demo.qpos[i] for i in np.linspace(0, len(demo.qpos) - 1, 7).round().astype(int)]
    vertices = np.concatenate(
        [m.vertices for q in samples for m in obj.articulation.world_meshes(q).values()]
    )
    cameras = config.rig.poses(rng, vertices, obj.front)
    markers = place_markers(obj, cameras, samples, 0.06)
    lid = [m for m in markers if m.link == "lid"]
    assert lid and all(m.label == 1 for m in lid)
    assert any(m.tab for m in lid)
    assert not any(m.tab for m in markers if m.link == "base")
    closed = obj.articulation.link_poses(obj.closed_qpos())
    center = obj.bounds()[0]
    for marker in (m for m in lid if m.tab):  # a tab stands off the object, not into it
        world = transform_points(closed["lid"], marker.corners.mean(axis=0))
        assert np.linalg.norm(world - center) > 0.1
