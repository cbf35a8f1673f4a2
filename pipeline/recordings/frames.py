"""A session's recordings to ``frame`` tables: one dataset folder per session, one split per recording."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from types import MappingProxyType, TracebackType
from typing import Any

from pipeline.recordings.formats import Recording, RecordingError
from pipeline.recordings.ingest import IngestConfig, ingest_recording
from pipeline.recordings.session_folders import Session
from pipeline.shards.codecs import Compression, column_codecs
from pipeline.shards.provenance import Provenance
from pipeline.shards.schema import load_schema
from pipeline.shards.writer import DatasetWriter

#: Parquet codecs of frame tables (``pipeline.shards.codecs``): lz4 but for the colour images,
#: which lz4 shrinks by 5-6 % at most of its cost (the recorder's tables are written 1.5-1.8x
#: faster for 4 % more bytes: ``benchmarks/ingest.py``); depth shrinks by a third.
FRAME_COMPRESSION: Compression = MappingProxyType({"default": "lz4", "rgb": "none"})
#: Compression level of the columns whose codec takes one (zstd: its fastest useful level).
FRAME_COMPRESSION_LEVEL = 1
#: Frames per Parquet row group: eight stereo VGA frames are about 25 MB, decoded.
FRAME_ROW_GROUP_ROWS = 8


class FrameDatasetWriter:
    """Writes a session's ``frame`` rows; its DatasetWriter opens at the first row, when the size is known."""

    def __init__(
        self, root: Path, provenance: Provenance, compression: Compression = FRAME_COMPRESSION
    ) -> None:
        self.root, self.provenance, self.compression = root, provenance, compression
        self.writer: DatasetWriter | None = None

    def write(self, split: str, row: dict[str, Any]) -> None:
        """Append one frame row to ``split``; its arrays are handed over, not copied."""
        if self.writer is None:
            height, width = row["depth"].shape[1:]
            self.writer = DatasetWriter(
                self.root,
                "frame",
                {"height": height, "width": width},
                self.provenance,
                row_group_rows=FRAME_ROW_GROUP_ROWS,
                compression=self.compression,
                compression_level=FRAME_COMPRESSION_LEVEL,
            )
            self.writer.__enter__()
        self.writer.write_rows(split, [row], borrow=True)  # the ingest builds each row's arrays afresh

    def close(self, error: BaseException | None) -> None:
        if self.writer is not None:
            tb: TracebackType | None = error.__traceback__ if error else None
            self.writer.__exit__(type(error) if error else None, error, tb)


def check_frame_compression(compression: Compression) -> None:
    """ValueError if ``compression`` names an unknown codec or a column ``frame`` lacks."""
    column_codecs(compression, load_schema("frame").arrow({"height": 1, "width": 1}))


def _writer(dataset: FrameDatasetWriter, split: str) -> Callable[[dict[str, Any]], None]:
    return lambda row: dataset.write(split, row)


def ingest_session(
    session: Session,
    config: IngestConfig,
    root: Path,
    provenance: Provenance,
    compression: Compression = FRAME_COMPRESSION,
) -> dict[str, Any]:
    """Ingest ``session`` into ``root/<session name>``; returns its report (raises RecordingError)."""
    dataset = FrameDatasetWriter(root / session.name, provenance, compression)
    reports = {}
    start = time.perf_counter()
    size = 0
    error: BaseException | None = None
    try:
        for split, path in (("demo", session.demo), ("calibration", session.calibration)):
            if path is None:
                continue
            size += sum(
                p.stat().st_size for p in ([path] if path.is_file() else path.rglob("*")) if p.is_file()
            )
            with Recording(path, salvage=config.salvage_min_share is not None) as recording:
                report = ingest_recording(
                    recording, config, _writer(dataset, split), f"{session.name}/{split}"
                )
            reports[split] = asdict(report)
            if report.damage is not None and dataset.writer is not None:
                dataset.writer.salvaged[split] = report.damage
    except BaseException as caught:
        error = caught
        raise
    finally:
        dataset.close(error)
    seconds = time.perf_counter() - start
    return {"recordings": reports, "bytes": size, "seconds": seconds, "mb_per_s": size / 1e6 / seconds}


__all__ = ["RecordingError", "check_frame_compression", "ingest_session"]
