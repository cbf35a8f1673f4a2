"""The paper's six-term loss (plus the type term), masked for absent joints.

Every λ is a param (default 1). All terms are means over present joints (mask = 1):

- direction: the angle between d̂ and ±d in radians (arccos |cos|: sign-invariant, and unlike
  1 - |cos| its gradient does not fade as the error grows), d̂ the predicted direction made unit;
  where the head's output is shrunk (Pokenet and the GRU), the mean of that angle for the
  shrunk and for the raw output: the shrink is flat near zero, so the raw output's small
  components would otherwise go almost untrained and land off the frame's axes by chance
  (raw off-axis share on sim_test's boxes 0.107 without, 0.026 with; reports/experiments.md);
- position: distance from the true reference point to the predicted axis line (point-to-line,
  normalised units);
- order: |predicted onset - true onset| (shares of the sequence);
- dof: cross-entropy of the joint count;
- state: mean over frames of |s x predicted state - true state|, s = the sign that aligns d̂
  with d (a flipped axis flips its states);
- unit: (|d_raw| - 1)^2, keeping the raw direction near unit length;
- type (not one of the paper's six, which fold it into DoF): cross-entropy per slot.

ScrewNet also gets its own constraints: the Plücker line's orthogonality (l̂·m)^2 and its
off-type configuration pulled to zero (no translation for a hinge, no turn for a slider).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Annotated

import torch
from pydantic import ConfigDict, Field
from torch.nn import functional

from pipeline.networks.architectures import Prediction
from pipeline.networks.targets import Batch

Weight = Annotated[float, Field(ge=0.0)]


@dataclass(frozen=True)
class LossWeights:
    """λ of each term (``train.loss``, ``finetune.loss``: unknown terms and negative λ refused)."""

    __pydantic_config__ = ConfigDict(extra="forbid")

    direction: Weight = 1.0
    """Sign-invariant direction term."""
    position: Weight = 1.0
    """Point-to-line position term."""
    order: Weight = 1.0
    """Onset (manipulation order) term."""
    dof: Weight = 1.0
    """Joint-count cross-entropy."""
    state: Weight = 1.0
    """Sign-aligned state term."""
    unit: Weight = 1.0
    """Unit-norm term on the raw directions."""
    type: Weight = 1.0
    """Per-slot type cross-entropy."""


def _angle(cosine: torch.Tensor) -> torch.Tensor:
    """Sign-free angle (radians) of a cosine; clamped below 1, where arccos' slope is infinite."""
    return torch.acos(cosine.abs().clamp(max=1.0 - 1e-6))


def _masked(values: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    return (values * mask).sum() / mask.sum().clamp_min(1.0)


def loss_terms(prediction: Prediction, batch: Batch) -> dict[str, torch.Tensor]:
    """Each term (unweighted), scalars."""
    mask = batch.mask
    norm = prediction.directions.norm(dim=-1)
    unit = prediction.directions / norm.unsqueeze(-1).clamp_min(1e-6)
    cosine = (unit * batch.directions).sum(dim=-1)
    offset = batch.positions - prediction.positions
    distance = torch.linalg.cross(offset, unit, dim=-1).norm(dim=-1)
    sign = torch.sign(cosine).detach()
    sign = torch.where(sign == 0, torch.ones_like(sign), sign)
    states = prediction.states
    terms: dict[str, torch.Tensor] = {}
    if prediction.rotations is not None and prediction.translations is not None:
        prismatic = (batch.types == 1).unsqueeze(-1)
        states = torch.where(prismatic, prediction.translations, prediction.rotations)
        off_type = torch.where(prismatic, prediction.rotations, prediction.translations).abs().mean(dim=-1)
        assert prediction.moments is not None
        orthogonality = (unit * prediction.moments).sum(dim=-1) ** 2
        terms["screw"] = _masked(off_type + orthogonality, mask)
    state_error = (sign.unsqueeze(-1) * states - batch.states).abs().mean(dim=-1)
    type_error = functional.cross_entropy(
        prediction.type_logits.reshape(-1, 2), batch.types.reshape(-1), reduction="none"
    ).reshape(mask.shape)
    direction = _angle(cosine)
    if prediction.raw_directions is not None:
        raw = prediction.raw_directions / prediction.raw_directions.norm(dim=-1, keepdim=True).clamp_min(1e-6)
        direction = 0.5 * (direction + _angle((raw * batch.directions).sum(dim=-1)))
    terms.update(
        direction=_masked(direction, mask),
        position=_masked(distance, mask),
        order=_masked((prediction.onsets - batch.onsets).abs(), mask),
        dof=functional.cross_entropy(prediction.dof_logits, batch.dof),
        state=_masked(state_error, mask),
        unit=_masked((norm - 1.0) ** 2, mask),
        type=_masked(type_error, mask),
    )
    return terms


def total_loss(terms: dict[str, torch.Tensor], weights: LossWeights) -> torch.Tensor:
    """Σ λ_term x term (ScrewNet's own constraints weigh 1)."""
    total = terms.get("screw", torch.zeros(()))
    for item in fields(weights):
        total = total + getattr(weights, item.name) * terms[item.name]
    return total
