"""The ``evaluate`` params block, typed: the only home of its defaults."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated

from pydantic import ConfigDict, Field, model_validator

from pipeline.refinement.frame_axes import SNAP_DEG
from pipeline.refinement.refine import Refinement

#: Predictors that are not checkpoints: joint fitting on the true segmentation, and the true
#: axes turned onto the object frame's (the floor under a model exact along them).
REFERENCES = ("analytic", "frame_axes")


@dataclass(frozen=True)
class EvaluateParams:
    """Every model scored on every test set, with the paired comparison of the featured one."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    models: Annotated[dict[str, str], Field(min_length=1)]
    """Name -> checkpoint, or a reference of ``REFERENCES``."""
    sim: str
    """Simulated shards: partnet_test, partnet_unseen, sim_test and held_out from its test split."""
    real: str
    """Recordings' shards: the recordings set from its test split."""
    metrics: str
    """Folder of ``<model>.json`` and ``paired_<featured>.json``."""
    table: str
    """Markdown table of the results."""
    plots: str
    """Folder of the error, paired and sample pictures."""
    featured: str
    """The model set against each other one and drawn in the sample pictures."""
    held_out: tuple[str, ...] = ("furniture",)
    """Procedural categories of the held-out set."""
    points: Annotated[int, Field(gt=0)] | None = None
    """Points per frame; null: as many as each model was trained on (analytic: 256)."""
    draws: Annotated[int, Field(gt=0)] = 2
    """Point subsets of each frame a model sees, its predictions combined."""
    mirror: bool = True
    """Each subset also seen mirrored left to right, the prediction turned back and combined."""
    unshrunk: tuple[str, ...] = field(default=("pokenet", "gru"))
    """Models also scored with the direction shrink and the refinement off (``<model>_unshrunk``)."""
    snap_deg: Annotated[float, Field(ge=0.0, le=90.0)] = SNAP_DEG
    """Predicted directions within this angle (degrees) of an object-frame axis put on it
    (``refinement.frame_axes``), every model but the ``_unshrunk`` ones; 0: none."""
    turn_check: bool = True
    """Each predicted hinge put on the object frame's axis its part turns about in the clouds
    (``refinement.turn_axes``), every model but the ``_unshrunk`` ones."""
    hinge_fit: bool = True
    """Each predicted hinge line moved through the centre the clouds turn about in its frames
    (``refinement.hinge_position``), every model but the ``_unshrunk`` ones."""
    workers: Annotated[int, Field(gt=0)] = 2
    """Processes refining the predictions side by side (the metrics do not depend on it)."""

    def refinement(self) -> Refinement:
        """What is done to every model's predictions after the network."""
        return Refinement(self.snap_deg, self.turn_check, self.hinge_fit)

    @model_validator(mode="after")
    def _named_models(self) -> EvaluateParams:
        missing = sorted({self.featured, *self.unshrunk} - set(self.models))
        if missing:
            raise ValueError(f"featured and unshrunk name models not in evaluate.models: {missing}")
        return self
