"""Fuzz: the project's own recordings (four formats) and shards broken the ways real logs break
(cut at five points and by the last 100 bytes, emptied, a bit flipped at ten points, a bag
folder's metadata.yaml missing or garbled; a shard flipped in a page or its footer, or cut),
each read as the ingest and the shard readers read it. Asserted over every variant: no crash
and no hang, every refusal names the file, a cut keeps >= 90 % of the messages before the cut,
and no frame is changed silently where the format carries checksums (MCAP chunks, shards)."""

from __future__ import annotations

import shutil
import signal
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from pipeline.recordings.formats import Recording, RecordingError
from pipeline.recordings.ingest import IngestConfig, ingest_recording
from pipeline.recordings.writers import FORMATS, SUFFIX
from pipeline.shards import DatasetWriter, Provenance, ShardError, open_dataset
from pipeline.shards.reader import verify_shard
from tests.recordings.helpers import write_stereo
from tests.recordings.test_salvage import FRAMES, MESSAGES, damaged_copy, storage_file
from tests.shards.helpers import DIMS, sample_rows

CUTS = (0.1, 0.25, 0.5, 0.75, 0.9)
FLIPS = tuple(round(0.05 + 0.1 * i, 2) for i in range(10))
#: Formats whose every payload byte is under a checksum the reader checks.
CHECKSUMMED = {"mcap"}
SECONDS_EACH = 60  # a variant that takes longer has hung


class HangError(Exception):
    """A variant ran past ``SECONDS_EACH``."""


@contextmanager
def deadline(seconds: int) -> Iterator[None]:
    def expire(*_: object) -> None:
        raise HangError

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def frames_of(recording: Path) -> dict[tuple[int, int], dict[str, Any]]:
    """The ingest's frame rows of ``recording`` (salvaging, keeping any share), by their two stamps."""
    rows: list[dict[str, Any]] = []
    config = IngestConfig(salvage_min_share=0.0)
    ingest_recording(Recording(recording, salvage=True), config, rows.append, "x")
    return {tuple(int(s) for s in row["stamp_ns"]): row for row in rows}  # type: ignore[misc]


def recording_variants(original: Path, root: Path) -> Iterator[tuple[str, Path, float | None]]:
    """(name, broken copy, share cut) of every way ``original`` is broken."""
    for cut in CUTS:
        yield f"cut{cut}", damaged_copy(original, root / f"cut{cut}", cut=cut), cut
    last = damaged_copy(original, root / "last100")
    storage_file(last).write_bytes(storage_file(last).read_bytes()[:-100])
    yield "last100", last, None
    empty = damaged_copy(original, root / "empty")
    storage_file(empty).write_bytes(b"")
    yield "empty", empty, None
    for flip in FLIPS:
        yield f"flip{flip}", damaged_copy(original, root / f"flip{flip}", flip=flip), None
    if original.is_dir():
        missing = damaged_copy(original, root / "no-metadata")
        (missing / "metadata.yaml").unlink()
        yield "no-metadata", missing, None
        garbled = damaged_copy(original, root / "bad-metadata")
        (garbled / "metadata.yaml").write_text("rosbag2_bagfile_information: [version: {")
        yield "bad-metadata", garbled, None


def _outcome(
    fmt: str,
    name: str,
    path: Path,
    cut: float | None,
    original: dict[tuple[int, int], dict[str, Any]],
    problems: list[str],
) -> str:
    try:
        with deadline(SECONDS_EACH):
            kept = sum(1 for _ in Recording(path, salvage=True).messages()) if cut else 0
            frames = frames_of(path)
    except RecordingError as error:
        if path.name not in str(error):
            problems.append(f"{fmt} {name}: the refusal does not name {path.name}: {error}")
        return "refused"
    except HangError:
        problems.append(f"{fmt} {name}: no answer in {SECONDS_EACH} s")
        return "hang"
    except Exception as error:  # every other exception is the failure counted
        problems.append(f"{fmt} {name}: {type(error).__name__}: {error}")
        return "crash"
    if cut and kept < 0.9 * cut * MESSAGES:
        problems.append(f"{fmt} {name}: kept {kept} messages of the {cut * MESSAGES:.0f} before the cut")
    changed = [
        stamps
        for stamps, row in frames.items()
        if stamps not in original
        or not all(np.array_equal(row[key], original[stamps][key]) for key in ("rgb", "depth"))
    ]
    if changed and fmt in CHECKSUMMED:
        problems.append(f"{fmt} {name}: {len(changed)} frames changed without a word")
    return "changed" if changed else "read"


def test_broken_recordings_are_salvaged_or_refused_never_crash_or_change_silently(tmp_path: Path) -> None:
    tally: Counter[str] = Counter()
    problems: list[str] = []
    variants = 0
    for fmt in FORMATS:
        source = tmp_path / "originals" / f"demo_{fmt}{SUFFIX[fmt]}"
        write_stereo(source, fmt, FRAMES, [0] * FRAMES)
        original = frames_of(source)
        for name, path, cut in recording_variants(source, tmp_path / fmt):
            variants += 1
            tally[f"{fmt} {_outcome(fmt, name, path, cut, original, problems)}"] += 1
            shutil.rmtree(path.parent)
    print(f"{variants} recording variants: {dict(sorted(tally.items()))}")
    assert variants >= 70
    assert problems == []


def _shard(root: Path) -> Path:
    provenance = Provenance(inputs={}, params={}, git_commit="fuzz")
    with DatasetWriter(root, "sequence", DIMS, provenance, row_group_rows=8) as writer:
        writer.write_rows("train", sample_rows(32, seed=0))
    return open_dataset(root, "train").files[0]


def _read_all(root: Path) -> list[dict[str, Any]]:
    dataset = open_dataset(root, "train")
    for shard in dataset.files:
        verify_shard(shard)
    return list(dataset.iter_arrays())


@pytest.mark.parametrize("damage", ["flip0.3", "flip0.6", "flip0.9", "flip-footer", "cut0.5", "cut-last100"])
def test_a_broken_shard_is_refused_naming_it_or_reads_unchanged(damage: str, tmp_path: Path) -> None:
    shard = _shard(tmp_path / "ds")
    expected = _read_all(tmp_path / "ds")
    data = bytearray(shard.read_bytes())
    if damage.startswith("flip"):
        at = len(data) - 20 if damage == "flip-footer" else int(len(data) * float(damage[4:]))
        data[at] ^= 0x10
    else:
        data = data[: len(data) // 2] if damage == "cut0.5" else data[:-100]
    shard.write_bytes(bytes(data))
    try:
        with deadline(SECONDS_EACH):
            got = _read_all(tmp_path / "ds")
    except (ShardError, OSError) as error:  # every Arrow/Parquet error names the file
        assert shard.name in str(error)
        return
    # Only a flip in the footer's free text (created_by, key-value pairs) reads back, and harms no value.
    assert damage == "flip-footer"
    for batch, original in zip(got, expected, strict=True):
        assert all(np.array_equal(np.asarray(batch[k]), np.asarray(original[k])) for k in original)
