"""A recording as a sample: the floor found the same on every run, the object cut as
``oksm predict`` cuts it, the labels those of the frames taken."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pipeline.clouds.floor import floor_plane
from pipeline.geometry import axis_angle_deg
from pipeline.groundtruth.samples import recording_sample
from pipeline.oksm import OKSM, oksm_from_dict
from pipeline.recordings.formats import RecordingError
from pipeline.recordings.prediction_input import camera1_depths, recording_input
from pipeline.simrig.rig import RigConfig
from pipeline.simrig.session_recorder import RecorderConfig, record_session
from tests.sim.conftest import require_sapien


def _scene(seed: int = 0) -> np.ndarray:
    """A floor 1 m below a camera looking level (OpenCV axes: y down), with a box on it."""
    rng = np.random.default_rng(seed)
    floor = np.c_[rng.uniform(-1, 1, 30000), 1.0 + rng.normal(0, 0.002, 30000), rng.uniform(1, 3, 30000)]
    box = rng.uniform([-0.3, 0.4, 1.6], [0.3, 1.0, 2.2], (6000, 3))
    return np.concatenate([floor, box])


def test_the_floor_is_found_facing_up_and_the_same_on_every_call() -> None:
    scene = _scene()
    planes = [floor_plane(scene) for _ in range(10)]
    assert all(p is not None for p in planes)
    first = planes[0]
    assert first is not None
    assert axis_angle_deg(first[:3], [0.0, -1.0, 0.0]) < 2.0  # the normal points up (-y)
    assert abs(first[3] / np.linalg.norm(first[:3]) - 1.0) < 0.01  # 1 m below the camera
    for plane in planes[1:]:
        np.testing.assert_array_equal(plane, first)  # a seeded RANSAC, thread-independent: dvc repro repeats


def test_a_recording_sample_holds_what_oksm_predict_sees_and_its_frames_labels(tmp_path: Path) -> None:
    require_sapien()
    config = RecorderConfig(rig=RigConfig(rate_hz=8.0), calibration_views=3, room=True, clutter=2)
    record_session(tmp_path / "s", "drawer", 2, "mcap", config, tmp_path / "truth.json")
    truth = oksm_from_dict(json.loads((tmp_path / "truth.json").read_text())["oksm"])
    recording = tmp_path / "s" / "demo.mcap"
    depths, K = camera1_depths(recording)
    row, chosen = recording_sample(depths, K, truth, 12, 256, np.random.default_rng(0), recording)
    seen = recording_input(recording, 12, 256)
    np.testing.assert_array_equal(row["points"], seen.points)  # the cut of oksm predict, not the markers'
    np.testing.assert_array_equal(chosen, seen.frame_indices)
    assert row["dof"] == truth.dof and (row["point_link"] == -1).all()
    for joint, full in zip(row["oksm"]["joints"], truth.joints, strict=True):
        np.testing.assert_allclose(joint["states"], full.states[chosen] - full.states[chosen[0]])


def test_a_recording_without_an_object_in_view_is_refused_naming_it(tmp_path: Path) -> None:
    wall = np.full((240, 320), 4000, np.uint16)  # a blank wall 4 m off: nothing moves, nothing stands
    K = np.array([[300.0, 0, 160], [0, 300.0, 120], [0, 0, 1]])
    truth = OKSM("empty", "drawer", "recording", 12, ())
    with pytest.raises(RecordingError, match=r"blank\.mcap"):
        recording_sample([wall] * 12, K, truth, 12, 64, np.random.default_rng(0), tmp_path / "blank.mcap")
