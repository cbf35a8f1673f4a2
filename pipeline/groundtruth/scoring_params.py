"""The ``score_groundtruth`` and ``shard_real`` params blocks, typed: the only home of their defaults."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated, Literal

from pydantic import ConfigDict, Field

Share = Annotated[float, Field(ge=0.0, le=1.0)]


@dataclass(frozen=True)
class ScoreGroundtruthParams:
    """The marker ground truth scored against the recorder's truth."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    groundtruth: str
    """Folder of the ground truth scored."""
    truth: str
    """Folder of the recorder's truth (one JSON per session)."""
    metrics: str
    """Metrics file."""


@dataclass(frozen=True)
class ShardRealParams:
    """Recordings with their marker ground truth as ``sequence`` samples."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    frames: str
    """Folder of the ingested frame tables."""
    groundtruth: str
    """Folder of the ground truth of each session."""
    output: str
    """Dataset folder written."""
    frames_per_sample: Annotated[int, Field(ge=2)] = 12
    """Frames of each sample, spread over the demonstration."""
    points: Annotated[int, Field(gt=0)] = 1024
    """Points per frame after farthest-point sampling."""
    split_ratios: dict[Literal["train", "val", "test"], Share] = field(
        default_factory=lambda: {"train": 0.4, "val": 0.1, "test": 0.5}
    )
    """Share of the sessions in each split."""
    seed: int = 0
    """Seed of the sessions' shuffle."""
