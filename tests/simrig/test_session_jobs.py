"""Sessions recorded by worker processes: the same logs as alone, in job order, errors named."""

from __future__ import annotations

from pathlib import Path

import pytest

from pipeline.simrig.rig import RigConfig
from pipeline.simrig.session_jobs import SessionJob, record_sessions, session_jobs
from pipeline.simrig.session_recorder import RecorderConfig
from tests.sim.conftest import require_sapien

#: Small and quick: what is compared is the bytes, not the detections.
CONFIG = RecorderConfig(
    rig=RigConfig(width=320, height=240, focal=300.0, rate_hz=6.0),
    calibration_views=2,
    min_marker_px=10.0,  # the full-size rig's 20 px, at half its width
)


def _job(root: Path, category: str, seed: int, fmt: str) -> SessionJob:
    name = f"{category}-{seed}-{fmt}"
    return SessionJob(category, seed, fmt, root / name, root / f"{name}.json", CONFIG)


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_sessions_recorded_at_once_are_those_recorded_alone(tmp_path: Path) -> None:
    require_sapien()
    jobs = [_job(tmp_path / "pool", "microwave", 3, "mcap"), _job(tmp_path / "pool", "box", 1, "ros1")]
    summaries = list(record_sessions(jobs, workers=2))
    assert [s["session"] for s in summaries] == ["microwave-3-mcap", "box-1-ros1"]
    alone = _job(tmp_path / "alone", "box", 1, "ros1")
    assert list(record_sessions([alone], workers=1)) == summaries[1:]
    pooled = _files(jobs[1].folder)
    assert set(pooled) == {"demo.bag", "calibration.bag", "rig.json"}
    assert pooled == _files(alone.folder)  # byte for byte: a session depends on its job alone
    assert jobs[1].truth.read_bytes() == alone.truth.read_bytes()


def test_a_failing_session_is_named(tmp_path: Path) -> None:
    require_sapien()
    jobs = [_job(tmp_path, "toaster", 0, "mcap"), _job(tmp_path, "microwave", 3, "mcap")]
    with pytest.raises(RuntimeError, match=r"session toaster-0-mcap: SimError: .*unknown category"):
        list(record_sessions(jobs, workers=2))


def test_jobs_cycle_formats_and_place_a_category_s_rig_apart(tmp_path: Path) -> None:
    folders = (tmp_path / "raw", tmp_path / "truth")
    layouts = ("zed", "azure_kinect", "namespaced")
    drawer_rig = {"drawer": (15.0, 30.0)}
    jobs = session_jobs(["box", "drawer"], 3, ["ros1", "mcap"], 2, folders, CONFIG, drawer_rig, layouts)
    names = [job.folder.name for job in jobs]
    assert names == [
        "box-2000-ros1",
        "box-2001-mcap",
        "box-2002-ros1",
        "drawer-2003-mcap",
        "drawer-2004-ros1",
        "drawer-2005-mcap",
    ]
    assert jobs[4].truth == tmp_path / "truth" / "drawer-2004-ros1.json"
    assert {job.config.rig.elevation_deg for job in jobs[:3]} == {CONFIG.rig.elevation_deg}
    assert {job.config.rig.elevation_deg for job in jobs[3:]} == {(15.0, 30.0)}
    assert jobs[3].config.rig.rate_hz == CONFIG.rig.rate_hz  # the rest of the rig kept
    assert [job.config.layout for job in jobs] == [*layouts, *layouts]
    with pytest.raises(ValueError, match=r"unknown categories \['drawers'\]"):
        session_jobs(["drawer"], 1, ["ros1"], 0, folders, CONFIG, {"drawers": (15.0, 30.0)})
