"""Ingest: the four formats give the same frames; pairing under jitter; camera topics found or refused."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pipeline.recordings.decode import DecodeError, colour_image, depth_millimetres
from pipeline.recordings.formats import Recording, RecordingError
from pipeline.recordings.ingest import IngestConfig, ingest_recording
from pipeline.recordings.pairing import NearestPairer
from pipeline.recordings.writers import FORMATS, SUFFIX
from tests.conftest import REALDATA, require
from tests.recordings.helpers import write_stereo as _write

RIG = '{"dictionary": "DICT_4X4_50", "markers": {"0": "base"}, "base": "base"}'


def _ingest(path: Path, tolerance_ms: float = 10.0) -> tuple[list[dict[str, object]], object]:
    rows: list[dict[str, object]] = []
    report = ingest_recording(
        Recording(path), IngestConfig(pair_tolerance_ms=tolerance_ms), rows.append, path.name
    )
    return rows, report


def test_the_four_formats_give_the_same_frames(tmp_path: Path) -> None:
    results = {}
    for fmt in FORMATS:
        path = tmp_path / f"demo_{fmt}{SUFFIX[fmt]}"
        _write(path, fmt, 6, [0] * 6)
        results[fmt] = _ingest(path)[0]
    reference = results["ros2_sqlite3"]
    assert len(reference) == 6
    for fmt, rows in results.items():
        assert len(rows) == len(reference), fmt
        for row, expected in zip(rows, reference, strict=True):
            for key in ("stamp_ns", "rgb", "depth", "intrinsics", "camera2_from_camera1"):
                assert np.array_equal(np.asarray(row[key]), np.asarray(expected[key])), (fmt, key)
    first = reference[0]
    assert np.allclose(np.asarray(first["camera2_from_camera1"])[:3, 3], [-0.3, 0, 0])  # from /tf_static
    depth = np.asarray(first["depth"])
    assert depth.dtype == np.uint16 and 300 < depth.max() < 3000  # millimetres, as recorded


def test_pairing_under_jitter_and_a_dropped_frame(tmp_path: Path) -> None:
    jitter = [3_000_000, -4_000_000, 2_000_000, -1_000_000, 4_000_000, -3_000_000, 0, 1_000_000]
    path = tmp_path / "jitter.mcap"
    _write(path, "mcap", 8, jitter, drop={5})
    rows, report = _ingest(path, tolerance_ms=10.0)
    assert len(rows) == 7
    gaps = [int(np.diff(np.asarray(r["stamp_ns"]))[0]) for r in rows]
    assert gaps == [j for i, j in enumerate(jitter) if i != 5]
    assert report.unpaired["camera1_without_camera2"] == 1  # type: ignore[attr-defined]
    rows, _ = _ingest(path, tolerance_ms=2.0)  # tighter than the jitter: the far ones are left out
    assert len(rows) == sum(abs(j) <= 2_000_000 for i, j in enumerate(jitter) if i != 5)


def test_pairer_memory_stays_bounded_on_a_long_stream() -> None:
    pairer: NearestPairer[int, int] = NearestPairer(10_000_000)
    pairs, held = 0, 0
    for i in range(20_000):
        stamp = i * 33_000_000
        pairs += len(list(pairer.push_a(stamp, i)))
        pairs += len(list(pairer.push_b(stamp + 2_000_000, i)))
        held = max(held, pairer.held)
    pairs += len(list(pairer.finish()))
    assert pairs == 20_000 and held <= 4


def test_a_recording_without_two_rgbd_cameras_is_refused_naming_the_topics() -> None:
    path = require(REALDATA / "mcap/ros2_sensor_msgs/rosbag2_2025_09_10-13_03_56_0.mcap")
    with pytest.raises(RecordingError) as caught:
        _ingest(path)
    assert "found 0 RGB-D camera(s)" in str(caught.value) and "/image" in str(caught.value)


class _Image:
    def __init__(self, encoding: str, data: bytes, height: int = 2, width: int = 2, step: int = 0) -> None:
        self.encoding, self.data, self.height, self.width = (
            encoding,
            np.frombuffer(data, np.uint8),
            height,
            width,
        )
        self.step, self.is_bigendian = step or len(data) // height, 0


def test_image_encodings_decode_and_unknown_ones_are_refused() -> None:
    bgr = _Image("bgr8", bytes([1, 2, 3] * 4))
    assert colour_image(bgr)[0, 0].tolist() == [3, 2, 1]
    mono = _Image("mono8", bytes([7, 8, 9, 10]))
    assert colour_image(mono)[1, 1].tolist() == [10, 10, 10]
    depth = _Image("32FC1", np.array([1.5, np.nan, 0.0, 70.0], np.float32).tobytes())
    assert depth_millimetres(depth).tolist() == [[1500, 0], [0, 0]]  # NaN and beyond 65.535 m: invalid
    millimetres = _Image("16UC1", np.array([1500, 0, 7, 65535], "<u2").tobytes())
    assert depth_millimetres(millimetres).tolist() == [[1500, 0], [7, 65535]]
    with pytest.raises(DecodeError, match="yuv422"):
        colour_image(_Image("yuv422", bytes(8)))
    with pytest.raises(DecodeError, match="bytes"):
        colour_image(_Image("rgb8", bytes(5), step=6))


def test_the_stage_refuses_an_unknown_frame_codec_before_touching_its_output(tmp_path: Path) -> None:
    output = tmp_path / "frames"
    output.mkdir()
    (output / "kept.txt").write_text("from the last run")
    params = tmp_path / "params.yaml"
    params.write_text(
        "ingest:\n"
        f"  folders: [{tmp_path / 'raw'}]\n  cameras: null\n  pair_tolerance_ms: 10.0\n  strict: false\n"
        f"  compression: {{default: lz4, rbg: none}}\n  output: {output}\n  metrics: {tmp_path / 'm.json'}\n"
    )
    result = _run_stage(params)
    assert result.returncode != 0
    assert str(params) in result.stderr and "no column rbg" in result.stderr
    assert (output / "kept.txt").read_text() == "from the last run"


@pytest.mark.parametrize(
    ("block", "key"),
    [
        ("  folders: data/raw/sim\n", "ingest.folders"),  # a string, not a list of folders
        ("  folders: [raw]\n  pair_tolerance_ms: -5\n", "ingest.pair_tolerance_ms"),
        (
            "  folders: [raw]\n  cameras: [{image: a, depth: b, inf: c}, {image: a, depth: b, info: c}]\n",
            "inf",
        ),
        ("  folders: [raw]\n  compresion: lz4\n", "ingest.compresion"),
    ],
)
def test_the_stage_refuses_bad_params_naming_the_key_and_keeps_its_output(
    tmp_path: Path, block: str, key: str
) -> None:
    output = tmp_path / "frames"
    output.mkdir()
    (output / "kept.txt").write_text("from the last run")
    params = tmp_path / "params.yaml"
    params.write_text(f"ingest:\n{block}  output: {output}\n  metrics: {tmp_path / 'm.json'}\n")
    result = _run_stage(params)
    last = result.stderr.strip().splitlines()[-1]
    assert result.returncode != 0 and str(params) in last and key in last and "Traceback" not in result.stderr
    assert (output / "kept.txt").read_text() == "from the last run"


def test_a_session_folder_without_a_rig_description_is_named(tmp_path: Path) -> None:
    (tmp_path / "raw" / "s1").mkdir(parents=True)
    (tmp_path / "raw" / "s1" / "rig.json").write_text("{}")
    params = tmp_path / "params.yaml"
    params.write_text(
        f"ingest:\n  folders: [{tmp_path / 'raw'}]\n"
        f"  output: {tmp_path / 'f'}\n  metrics: {tmp_path / 'm.json'}\n"
    )
    result = _run_stage(params)
    last = result.stderr.strip().splitlines()[-1]
    assert result.returncode != 0 and "Traceback" not in result.stderr
    assert str(tmp_path / "raw" / "s1" / "rig.json") in last and "dictionary" in last


def test_the_stage_fails_when_it_finds_no_session(tmp_path: Path) -> None:
    (tmp_path / "raw").mkdir()
    params = tmp_path / "params.yaml"
    folders, output = tmp_path / "raw", tmp_path / "frames"
    params.write_text(
        f"ingest:\n  folders: [{folders}]\n  output: {output}\n  metrics: {tmp_path / 'm.json'}\n"
    )
    result = _run_stage(params)
    assert result.returncode != 0 and "no session" in result.stderr and str(tmp_path / "raw") in result.stderr


def _run_stage(params: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "stages/ingest.py", "--params", str(params)],
        capture_output=True,
        text=True,
        cwd=Path(__file__).parents[2],
    )


def _last_output_and_params(tmp_path: Path) -> tuple[Path, Path]:
    """A frames folder as a previous run left it, and params ingesting ``tmp_path/raw`` into it."""
    output = tmp_path / "frames"
    output.mkdir()
    (output / "kept.txt").write_text("from the last run")
    params = tmp_path / "params.yaml"
    params.write_text(
        f"ingest:\n  folders: [{tmp_path / 'raw'}]\n  output: {output}\n  metrics: {tmp_path / 'm.json'}\n"
    )
    return output, params


def test_a_stage_that_refuses_every_session_keeps_the_last_output(tmp_path: Path) -> None:
    session = tmp_path / "raw" / "broken-session"
    session.mkdir(parents=True)
    (session / "rig.json").write_text(RIG)
    (session / "demo.mcap").write_bytes(b"\x89MCAP0\r\n" + bytes(64))  # a magic, then nothing readable
    output, params = _last_output_and_params(tmp_path)
    result = _run_stage(params)
    last = result.stderr.strip().splitlines()[-1]
    assert result.returncode != 0 and "every session" in last and "broken-session" in last
    assert (output / "kept.txt").read_text() == "from the last run"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames", "params.yaml", "raw"]  # no staging left
    assert not (tmp_path / "m.json").exists()  # metrics are written last, on success


def test_a_killed_ingest_stage_leaves_the_last_output_and_a_rerun_recovers(tmp_path: Path) -> None:
    import signal
    import time

    for name in ("s1", "s2", "s3"):
        session = tmp_path / "raw" / name
        session.mkdir(parents=True)
        (session / "rig.json").write_text(RIG)
        _write(session / "demo.mcap", "mcap", 60, [0] * 60)
    output, params = _last_output_and_params(tmp_path)
    command = [sys.executable, "stages/ingest.py", "--params", str(params)]
    stage = subprocess.Popen(command, cwd=Path(__file__).parents[2], stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob(".frames.staging-new-*/s1/demo")) and time.monotonic() < deadline:
        time.sleep(0.05)
    stage.send_signal(signal.SIGKILL)  # mid-way: session 1 written into staging, the others not
    stage.wait()
    assert stage.returncode == -signal.SIGKILL
    assert [p.name for p in output.iterdir()] == ["kept.txt"] and not (tmp_path / "m.json").exists()
    assert list(tmp_path.glob(".frames.staging-new-*"))  # what the killed run left
    rerun = _run_stage(params)
    assert rerun.returncode == 0, rerun.stderr
    assert sorted(p.name for p in output.iterdir()) == ["report.json", "s1", "s2", "s3"]
    assert not list(tmp_path.glob(".frames.staging-*"))  # cleaned


def test_sessions_name_their_recordings_by_path_and_share_one_calibration(tmp_path: Path) -> None:
    from pipeline.recordings.frames import ingest_session
    from pipeline.recordings.session_folders import find_sessions
    from pipeline.shards.provenance import Provenance

    store = tmp_path / "logs"  # recordings as the rig wrote them, under their own names
    store.mkdir()
    _write(store / "take_07.mcap", "mcap", 6, [0] * 6)
    _write(store / "board_morning.mcap", "mcap", 4, [0] * 4)
    (tmp_path / "linked").symlink_to(store)  # reached through a symbolic link
    for name, take in (("s1", "take_07.mcap"), ("s2", "take_07.mcap")):
        folder = tmp_path / "sessions" / name
        folder.mkdir(parents=True)
        rig = json.loads(RIG) | {
            "demo": f"../../linked/{take}",
            "calibration": str(store / "board_morning.mcap"),
        }
        (folder / "rig.json").write_text(json.dumps(rig))
    sessions = find_sessions([tmp_path / "sessions"])
    assert [s.name for s in sessions] == ["s1", "s2"]
    assert {s.calibration for s in sessions} == {(store / "board_morning.mcap").resolve()}
    report = ingest_session(sessions[1], IngestConfig(), tmp_path / "frames", Provenance())
    assert report["recordings"]["demo"]["frames"] == 6 and report["recordings"]["calibration"]["frames"] == 4
    missing = tmp_path / "sessions" / "s3"
    missing.mkdir()
    (missing / "rig.json").write_text(json.dumps(json.loads(RIG) | {"demo": "nowhere.mcap"}))
    with pytest.raises(RecordingError, match=r"s3/rig.json: demo: 'nowhere.mcap' not found"):
        find_sessions([tmp_path / "sessions"])
