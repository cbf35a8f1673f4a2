"""Salvage: a cut or corrupted recording of each format is read as far as it can be, what was
lost is counted, the ingest keeps or refuses it by ``salvage_min_share``, and ``strict`` refuses it."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from pipeline.recordings.formats import Recording, RecordingError
from pipeline.recordings.frames import ingest_session
from pipeline.recordings.ingest import IngestConfig
from pipeline.recordings.session_folders import Session
from pipeline.recordings.writers import FORMATS, SUFFIX
from pipeline.shards.info import DatasetInfo
from pipeline.shards.provenance import Provenance
from tests.recordings.helpers import write_stereo

FRAMES = 120
MESSAGES = 1 + FRAMES * 6  # /tf_static, and three topics of two cameras a frame


def storage_file(recording: Path) -> Path:
    """The file holding the messages: the recording, or a bag folder's storage file."""
    if recording.is_file():
        return recording
    return next(p for p in recording.iterdir() if p.suffix in (".mcap", ".db3"))


@pytest.fixture(scope="module")
def originals(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("originals")
    made = {}
    for fmt in FORMATS:
        made[fmt] = root / f"demo_{fmt}{SUFFIX[fmt]}"
        write_stereo(made[fmt], fmt, FRAMES, [0] * FRAMES)
    return made


def damaged_copy(original: Path, folder: Path, cut: float | None = None, flip: float | None = None) -> Path:
    """A copy of ``original``, its storage file cut to ``cut`` of its bytes or a bit flipped at ``flip``."""
    folder.mkdir(parents=True, exist_ok=True)
    copy = folder / original.name
    shutil.copytree(original, copy) if original.is_dir() else shutil.copy2(original, copy)
    target = storage_file(copy)
    data = bytearray(target.read_bytes())
    if cut is not None:
        data = data[: int(len(data) * cut)]
    if flip is not None:
        data[int(len(data) * flip)] ^= 0x08
    target.write_bytes(bytes(data))
    return copy


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("cut", [0.5, 0.9])
def test_a_cut_recording_is_salvaged_up_to_the_cut(
    fmt: str, cut: float, originals: dict[str, Path], tmp_path: Path
) -> None:
    damaged = damaged_copy(originals[fmt], tmp_path, cut=cut)
    with pytest.raises(RecordingError, match=damaged.name):
        list(Recording(damaged).messages())
    recording = Recording(damaged, salvage=True)
    kept = sum(1 for _ in recording.messages())
    assert kept >= 0.9 * cut * MESSAGES
    assert recording.damage is not None and recording.damage.kept_messages == kept
    summary = recording.damage.summary()
    assert float(str(summary["kept_seconds"])) > 0 and str(damaged) in str(summary["file"])
    if fmt != "mcap":  # a plain MCAP file cut short cannot tell what it held
        assert recording.damage.kept_share == pytest.approx(cut, abs=0.06)


def test_a_chunk_failing_its_crc_is_skipped_and_the_rest_kept_unchanged(
    originals: dict[str, Path], tmp_path: Path
) -> None:
    def payloads(recording: Recording) -> dict[tuple[str, int], bytes]:
        return {(m.topic, m.log_time_ns): bytes(getattr(m.data, "data", b"")) for m in recording.messages()}

    original = payloads(Recording(originals["mcap"]))
    damaged = damaged_copy(originals["mcap"], tmp_path, flip=0.4)
    recording = Recording(damaged, salvage=True)
    kept = payloads(recording)
    assert recording.damage is not None and "checksum" in recording.damage.problem.lower()
    assert 0.5 * len(original) < len(kept) < len(original)
    assert all(original[key] == data for key, data in kept.items())  # nothing silently changed


def _session(recording: Path) -> Session:
    return Session(recording.parent.name, recording.parent, recording, None)


@pytest.mark.parametrize("fmt", ["ros1", "ros2_sqlite3"])
def test_the_ingest_keeps_a_salvaged_recording_and_says_what_it_lost(
    fmt: str, originals: dict[str, Path], tmp_path: Path
) -> None:
    damaged = damaged_copy(originals[fmt], tmp_path / "session", cut=0.75)
    report = ingest_session(_session(damaged), IngestConfig(), tmp_path / "frames", Provenance())
    damage = report["recordings"]["demo"]["damage"]
    assert damage["kept_share"] == pytest.approx(0.75, abs=0.06)
    assert FRAMES * 0.7 <= report["recordings"]["demo"]["frames"] < FRAMES
    info = DatasetInfo.read(tmp_path / "frames" / "session")
    assert info.salvaged["demo"]["kept_messages"] == damage["kept_messages"]
    assert json.loads(json.dumps(info.salvaged))["demo"]["problem"]


def test_a_recording_salvaged_under_the_share_or_under_strict_is_refused(
    originals: dict[str, Path], tmp_path: Path
) -> None:
    damaged = damaged_copy(originals["ros2_mcap"], tmp_path / "session", cut=0.4)
    with pytest.raises(RecordingError, match=r"salvage_min_share \(50%\)") as caught:
        ingest_session(_session(damaged), IngestConfig(), tmp_path / "frames", Provenance())
    assert str(damaged) in str(caught.value)
    kept = ingest_session(
        _session(damaged), IngestConfig(salvage_min_share=0.3), tmp_path / "frames", Provenance()
    )
    assert kept["recordings"]["demo"]["damage"]["kept_share"] == pytest.approx(0.4, abs=0.06)
    with pytest.raises(RecordingError, match=damaged.name):  # strict: the params' salvage_min_share is None
        ingest_session(
            _session(damaged), IngestConfig(salvage_min_share=None), tmp_path / "strict", Provenance()
        )


@pytest.mark.parametrize("fmt", ["ros2_mcap", "ros2_sqlite3"])
def test_a_refused_bag_folder_names_the_broken_file_inside_it(
    fmt: str, originals: dict[str, Path], tmp_path: Path
) -> None:
    damaged = damaged_copy(originals[fmt], tmp_path, cut=0.5)
    with pytest.raises(RecordingError) as caught:
        list(Recording(damaged).messages())
    assert f"{storage_file(damaged).name} is cut short" in str(caught.value)
