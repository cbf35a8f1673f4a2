"""The ``groundtruth`` params block, typed: the only home of its defaults."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

from pydantic import ConfigDict, Field

from pipeline.fitting import FitConfig
from pipeline.groundtruth.fit import JointEvidence

Positive = Annotated[float, Field(gt=0.0)]


@dataclass(frozen=True)
class GroundtruthParams:
    """Each ingested session's ground-truth OKSM from its ArUco markers."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    frames: str
    """Folder of the ingested frame tables (one session folder each)."""
    output: str
    """Folder of one ground-truth JSON per session."""
    pictures: str
    """Folder of one picture per session (markers and axes on camera 1, states over time)."""
    sigma_position: Positive = 0.003
    """Noise floor of the joint fits on marker poses, metres."""
    sigma_rotation_deg: Positive = 1.5
    """Orientation noise floor of those fits, degrees."""
    min_type_margin: Annotated[float, Field(ge=0.0)] = 10.0
    """BIC lead a joint's type needs over the other type; less: the joint is uncertain."""
    min_inlier_share: Annotated[float, Field(ge=0.0, le=1.0)] = 0.6
    """Share of a part's frames its joint model must explain; less: uncertain."""
    max_travel_m: Positive = 1.0
    """Longest slider travel believed, metres; past it the "slider" is uncertain (pose errors)."""
    corner_scale_m: Positive | None = 0.002
    """Robust scale of each joint's axis refined on its marker corners, metres; null: the pose fit's axis."""
    workers: Annotated[int, Field(gt=0)] = 2
    """Sessions worked on at once (the results do not depend on it)."""

    def evidence(self) -> JointEvidence:
        """What a fitted joint must show to enter the ground truth."""
        return JointEvidence(self.min_type_margin, self.min_inlier_share, self.max_travel_m)

    def fit_config(self) -> FitConfig:
        """How each part's marker track is fitted."""
        return FitConfig(
            sigma_position=self.sigma_position, sigma_rotation=math.radians(self.sigma_rotation_deg)
        )
