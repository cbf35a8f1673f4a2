"""The recorder writes the topics of several camera drivers; each ingests to the same frames."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pipeline.recordings.formats import Recording
from pipeline.recordings.frames import ingest_session
from pipeline.recordings.ingest import IngestConfig, find_cameras
from pipeline.recordings.session_folders import open_session
from pipeline.shards.provenance import Provenance
from pipeline.shards.reader import open_dataset
from pipeline.simrig.rig import RigConfig
from pipeline.simrig.session_recorder import RecorderConfig, marker_sizing, record_session
from pipeline.simrig.topic_layouts import LAYOUTS
from tests.sim.conftest import require_sapien

#: Small and quick: what is compared is the frames, not the detections.
CONFIG = RecorderConfig(
    rig=RigConfig(width=160, height=120, focal=150.0, rate_hz=4.0, supersample=1),
    calibration_views=3,
    room=False,
    marker_size_m=None,
    marker_pixels=9.0,  # the full-size rig's 36 px, at a quarter of its width
    min_marker_px=4.0,  # nothing decodes at this size: the frames compared need markers placed, not read
)


def _frames(root: Path, layout: str) -> tuple[list[str], dict[str, np.ndarray]]:
    """The colour topics found in a session recorded in ``layout``, and its ingested frames."""
    raw = root / "raw" / layout
    record_session(raw, "microwave", 3, "mcap", replace(CONFIG, layout=layout), root / f"{layout}.json")
    with Recording(raw / "demo.mcap") as recording:
        cameras = [camera.image for camera in find_cameras(recording)]
    ingest_session(open_session(raw), IngestConfig(), root / "frames", Provenance())
    columns = ["rgb", "depth", "camera2_from_camera1"]
    groups = list(open_dataset(root / "frames" / layout, "demo").iter_arrays(columns))
    return cameras, {name: np.concatenate([np.asarray(g[name]) for g in groups]) for name in columns}


def test_every_layout_is_found_unnamed_and_ingests_to_the_same_frames(tmp_path: Path) -> None:
    require_sapien()
    reference = None
    for name, layout in LAYOUTS.items():
        cameras, frames = _frames(tmp_path, name)
        assert cameras == [layout.topics(1)["image"], layout.topics(2)["image"]]  # camera 1 first
        if reference is None:
            reference = frames
            continue
        np.testing.assert_array_equal(frames["rgb"], reference["rgb"], err_msg=f"{name}: colour")
        np.testing.assert_array_equal(frames["depth"], reference["depth"], err_msg=f"{name}: depth")
        # /tf_static names this driver's frames: the extrinsics still come from it
        np.testing.assert_allclose(frames["camera2_from_camera1"], reference["camera2_from_camera1"])


def test_an_unknown_layout_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match=r"unknown topic layout 'kinect2' \(known: realsense"):
        RecorderConfig(layout="kinect2")


def test_markers_are_sized_and_counted_by_their_own_draws() -> None:
    rng = np.random.default_rng(0)
    by_pixels = RecorderConfig(marker_size_m=None, markers_per_link=(6, 6))
    assert marker_sizing(by_pixels, 1.5, rng) == (36.0 * 1.5 / 600.0, 6)  # 36 px at the object
    small = RecorderConfig(marker_size_m=(0.03, 0.06), markers_per_link=(2, 4))
    drawn = [marker_sizing(small, 1.5, rng) for _ in range(200)]
    assert all(0.03 <= size <= 0.06 for size, _ in drawn)
    assert {count for _, count in drawn} == {2, 3, 4}
