"""What is done to a model's OKSM after the network, in the sample's object frame and clouds."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pipeline.oksm import OKSM
from pipeline.refinement.frame_axes import SNAP_DEG, snapped_to_frame
from pipeline.refinement.hinge_position import fitted_hinge_position
from pipeline.refinement.registration import follow
from pipeline.refinement.turn_axes import checked_turn_axis

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Refinement:
    """The steps applied to a prediction, in order: snap, turn check, hinge fit."""

    snap_deg: float = SNAP_DEG
    """Directions within this angle (degrees) of an object-frame axis are put on it; 0: none."""
    turn_check: bool = True
    """Hinges moved onto the frame axis their parts turn about in the clouds (``checked_turn_axis``)."""
    hinge_fit: bool = True
    """Each hinge line moved through the centre the clouds turn about (``fitted_hinge_position``)."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.snap_deg <= 90.0:
            raise ValueError(f"snap_deg must be in [0, 90] degrees, not {self.snap_deg}")

    def apply(self, oksm: OKSM, points: Array, frame: Array) -> OKSM:
        """``oksm`` (camera frame) refined on ``points`` ((T, N, 3), camera frame) and
        ``frame`` ((3, 3), camera to object)."""
        refined = snapped_to_frame(oksm, frame, self.snap_deg)
        if not (self.turn_check or self.hinge_fit) or len(points) < 2:
            return refined
        followed = follow(refined, points)  # the snap and the turn check keep the states it reads
        if self.turn_check:
            refined = checked_turn_axis(refined, points, frame, followed=followed)
        return fitted_hinge_position(refined, points, followed) if self.hinge_fit else refined


def refined_item(item: tuple[Refinement, OKSM, Array, Array]) -> OKSM:
    """``refinement.apply(oksm, points, frame)`` of one ``(refinement, oksm, points, frame)``:
    what a worker process is handed."""
    refinement, oksm, points, frame = item
    return refinement.apply(oksm, points, frame)
