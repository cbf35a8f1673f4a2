"""The object found in a room: a recording the recorder made with walls and clutter around the
object is cut to the object (walls and clutter removed), judged against the object's true
surface (meshes and marker cards at the recorder's poses)."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from pipeline.clouds.floor import floor_plane, off_walls
from pipeline.clouds.pinhole import backproject
from pipeline.recordings.prediction_input import camera1_depths, object_points, recording_input
from pipeline.sim import procedural
from pipeline.simrig.rig import RigConfig
from pipeline.simrig.session_recorder import RecorderConfig, record_session
from tests.sim.conftest import require_sapien


def _true_surface(category: str, seed: int, truth: dict[str, Any]) -> NDArray[np.float64]:
    """Points on the object's meshes and marker cards in camera 1's frame at frame 0."""
    poses = {link: np.array(pose) for link, pose in truth["frames"][0]["link_poses"].items()}
    rng = np.random.default_rng(0)
    surface = []
    with tempfile.TemporaryDirectory() as folder:
        obj = procedural.generate(category, seed, folder)
        for link, mesh in obj.articulation.link_meshes.items():
            surface.append(np.asarray(mesh.copy().apply_transform(poses[link]).sample(20000)))
    for marker in truth["markers"].values():  # a card reaches past its printed square
        corners = np.array(marker["corners_link"])
        centre = corners.mean(axis=0)
        card = centre + (corners - centre) * 1.6
        uv = rng.uniform(0, 1, (400, 2))
        spots = card[0] + uv[:, :1] * (card[1] - card[0]) + uv[:, 1:] * (card[3] - card[0])
        pose = poses[marker["link"]]
        surface.append(spots @ pose[:3, :3].T + pose[:3, 3])
    return np.concatenate(surface)


def test_a_recording_in_a_room_is_cut_to_the_object(tmp_path: Path) -> None:
    require_sapien()
    config = RecorderConfig(rig=RigConfig(rate_hz=8.0), calibration_views=3, room=True, clutter=2)
    record_session(tmp_path / "s", "microwave", 1, "mcap", config, tmp_path / "truth.json")
    truth = json.loads((tmp_path / "truth.json").read_text())
    recording = tmp_path / "s" / "demo.mcap"
    found = recording_input(recording)
    assert len(found.crop.walls) >= 1  # the back or the side wall
    depths, K = camera1_depths(recording)
    scene = backproject(depths[found.frame_indices[0]].astype(np.float32) / 1000.0, K)
    plane = floor_plane(scene)
    kept = object_points(scene, plane, found.crop)
    # Every point a wall-free, floor-free frame holds: object or not, by its distance to the truth.
    visible = off_walls(scene[scene @ plane[:3] + plane[3] > 0.015], found.crop.walls)
    on_object = cKDTree(_true_surface("microwave", 1, truth)).query(visible)[0] < 0.015
    in_crop = cKDTree(kept).query(visible)[0] < 1e-9
    iou = (on_object & in_crop).sum() / (on_object | in_crop).sum()
    assert iou >= 0.8, f"object crop IoU {iou:.2f}"
