"""The ``fit_tracks`` params block, typed: the only home of its defaults."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

from pydantic import ConfigDict, Field

from pipeline.fitting import FitConfig

Positive = Annotated[float, Field(gt=0.0)]


@dataclass(frozen=True)
class FitTracksParams:
    """Classify and fit every labelled real articulation track (Sturm's)."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    tracks_dir: str
    """Folder of the labelled tracks (their folder names give the joint class)."""
    metrics: str
    """Metrics file (accuracy with its 95% CI, confusion)."""
    plot: str
    """Picture of the tracks with their fitted axes."""
    sigma_position: Positive = 0.005
    """Position noise floor of the likelihood, metres."""
    sigma_rotation_deg: Positive = 2.0
    """Orientation noise floor of pose tracks, degrees."""
    outlier_ratio: Annotated[float, Field(ge=0.0, lt=1.0)] = 0.05
    """Prior share of outlier frames (uniform mixture component)."""
    min_revolute_sweep_deg: Annotated[float, Field(ge=0.0)] = 20.0
    """Point tracks: a shorter arc is not evidence of a hinge."""
    seed: int = 0
    """RANSAC draws."""

    def fit_config(self) -> FitConfig:
        """How each track is fitted."""
        return FitConfig(
            sigma_position=self.sigma_position,
            sigma_rotation=math.radians(self.sigma_rotation_deg),
            outlier_ratio=self.outlier_ratio,
            min_revolute_sweep_deg=self.min_revolute_sweep_deg,
            seed=self.seed,
        )
