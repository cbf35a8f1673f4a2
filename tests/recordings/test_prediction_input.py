"""The object found in a room: a recording the recorder made with walls and clutter around the
object is cut to the object (walls and clutter removed), judged against the object's true
surface (meshes and marker cards at the recorder's poses)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from pipeline.clouds.floor import floor_plane, off_walls
from pipeline.clouds.pinhole import backproject
from pipeline.recordings.prediction_input import camera1_depths, object_points, recording_input
from pipeline.simrig.rig import RigConfig
from pipeline.simrig.session_recorder import RecorderConfig, record_session
from pipeline.simrig.truth_surface import crop_scores, true_surface
from tests.sim.conftest import require_sapien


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
    assert plane is not None
    kept = object_points(scene, plane, found.crop)
    # Every point a wall-free, floor-free frame holds: object or not, by its distance to the truth.
    visible = off_walls(scene[scene @ plane[:3] + plane[3] > 0.015], found.crop.walls)
    iou, _, _ = crop_scores(visible, kept, true_surface(truth))
    assert iou >= 0.8, f"object crop IoU {iou:.2f}"
