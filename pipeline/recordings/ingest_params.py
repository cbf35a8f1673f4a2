"""The ``ingest`` params block, typed: the only home of its defaults, checked before any work."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from pydantic import AfterValidator, ConfigDict, Field

from pipeline.recordings.frames import check_frame_compression
from pipeline.recordings.ingest import CameraTopics, IngestConfig


def _codecs(compression: str | dict[str, str]) -> str | dict[str, str]:
    check_frame_compression(compression)  # ValueError naming the codec or the column
    return compression


@dataclass(frozen=True)
class IngestParams:
    """Streaming ingest of every session's recordings to frame tables."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    folders: Annotated[tuple[str, ...], Field(min_length=1)]
    """Folders searched for sessions (a folder holding ``rig.json``)."""
    output: str
    """Folder of the frame tables (``<session>/{demo,calibration}``, ``report.json``)."""
    metrics: str
    """Metrics file (sessions, refusals, frames, speed)."""
    cameras: tuple[CameraTopics, CameraTopics] | None = None
    """Topics of camera 1 (the output frame) and camera 2; null: found by structure."""
    camera_order: tuple[str, str] | None = None
    """The two found cameras by root or colour topic, camera 1 first; null: in order of root."""
    pair_tolerance_ms: Annotated[float, Field(gt=0.0)] = 10.0
    """Largest stamp gap between the two cameras' frames of a pair."""
    strict: bool = False
    """A refused session fails the stage (else it is reported and skipped), and a damaged
    recording is refused, not salvaged."""
    salvage_min_share: Annotated[float, Field(ge=0.0, le=1.0)] = 0.5
    """A damaged recording (cut, a chunk failing its CRC) is kept when at least this share of it
    could be read (``recordings.salvage``): of the messages or data its metadata or header
    says it held, else of the file's bytes (a plain MCAP file cut short cannot tell)."""
    compression: Annotated[str | dict[str, str], AfterValidator(_codecs)] = "lz4"
    """Parquet codec of the frame tables: one (lz4, zstd, snappy, none) or one per column."""
    workers: Annotated[int, Field(gt=0)] = 2
    """Sessions ingested at once (the frame tables do not depend on it)."""

    def config(self) -> IngestConfig:
        """How each recording is read."""
        return IngestConfig(
            cameras=self.cameras,
            camera_order=self.camera_order,
            pair_tolerance_ms=self.pair_tolerance_ms,
            salvage_min_share=None if self.strict else self.salvage_min_share,
        )
