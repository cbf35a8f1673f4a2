"""Sessions recorded by worker processes: the same logs as alone, in job order, errors named."""

from __future__ import annotations

from pathlib import Path

import pytest

from pipeline.recorder.record import RecorderConfig
from pipeline.recorder.rig import RigConfig
from pipeline.recorder.sessions import SessionJob, record_sessions
from tests.sim.conftest import require_sapien

#: Small and quick: what is compared is the bytes, not the detections.
CONFIG = RecorderConfig(rig=RigConfig(width=320, height=240, focal=300.0, rate_hz=6.0), calibration_views=2)


def _job(root: Path, category: str, seed: int, fmt: str) -> SessionJob:
    name = f"{category}-{seed}-{fmt}"
    return SessionJob(category, seed, fmt, root / name, root / f"{name}.json")


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_sessions_recorded_at_once_are_those_recorded_alone(tmp_path: Path) -> None:
    require_sapien()
    jobs = [_job(tmp_path / "pool", "microwave", 3, "mcap"), _job(tmp_path / "pool", "box", 1, "ros1")]
    summaries = list(record_sessions(jobs, CONFIG, workers=2))
    assert [s["session"] for s in summaries] == ["microwave-3-mcap", "box-1-ros1"]
    alone = _job(tmp_path / "alone", "box", 1, "ros1")
    assert list(record_sessions([alone], CONFIG, workers=1)) == summaries[1:]
    pooled = _files(jobs[1].folder)
    assert set(pooled) == {"demo.bag", "calibration.bag", "rig.json"}
    assert pooled == _files(alone.folder)  # byte for byte: a session depends on its job alone
    assert jobs[1].truth.read_bytes() == alone.truth.read_bytes()


def test_a_failing_session_is_named(tmp_path: Path) -> None:
    require_sapien()
    jobs = [_job(tmp_path, "toaster", 0, "mcap"), _job(tmp_path, "microwave", 3, "mcap")]
    with pytest.raises(RuntimeError, match=r"session toaster-0-mcap: SimError: .*unknown category"):
        list(record_sessions(jobs, CONFIG, workers=2))
