"""The object found in a room: a recording the recorder made with walls and clutter around the
object is cut to the object (walls and clutter removed), judged against the object's true
surface (meshes and marker cards at the recorder's poses)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from pipeline.clouds.floor import floor_plane, off_walls
from pipeline.clouds.pinhole import backproject
from pipeline.recordings.prediction_input import (
    OBJECT_REACH_M,
    _clusters,
    _object_crop,
    camera1_depths,
    object_points,
    recording_input,
    touching,
)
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


def _box_surface(low: list[float], high: list[float], step: float = 0.005) -> np.ndarray:
    """Points on the faces of an axis-aligned box, ``step`` apart."""
    axes = [np.arange(lo, hi + step / 2, step) for lo, hi in zip(low, high, strict=True)]
    faces = []
    for k in range(3):
        others = [axes[i] for i in range(3) if i != k]
        grid = np.stack(np.meshgrid(*others, indexing="ij"), axis=-1).reshape(-1, 2)
        for value in (low[k], high[k]):
            faces.append(np.insert(grid, k, value, axis=1))
    return np.concatenate(faces)


def test_clutter_two_centimetres_from_a_marker_card_is_cut_off() -> None:
    cabinet = _box_surface([-0.2, -0.2, 1.4], [0.2, 0.2, 1.8])  # camera frame: z away, metres
    card = _box_surface([0.2, -0.05, 1.4], [0.26, 0.05, 1.402])  # a marker card standing off its side
    clutter = _box_surface([0.28, -0.2, 1.35], [0.5, 0.1, 1.6])  # 2 cm past the card's edge
    door = cabinet[np.isclose(cabinet[:, 2], 1.4)]  # the face the demonstration moves
    cloud = np.concatenate([cabinet, card, clutter])
    crop = _object_crop(cloud, (door, door), None, 0.3, Path("room"))
    assert crop.core[:, 0].max() < 0.27  # the cabinet and its card, not the clutter
    kept = touching(cloud, crop.core)
    assert not np.any(kept[:, 0] > 0.275) and np.any(kept[:, 0] > 0.25)  # card kept, clutter not
    # At the reach that finds the object (3 cm) the card bridges the gap: the clutter joins.
    grid, coarse = _clusters(cloud, OBJECT_REACH_M, 10)
    assert len(np.unique(coarse[(grid[:, 0] < 0.0) | (grid[:, 0] > 0.3)])) == 1
