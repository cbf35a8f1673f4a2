"""Augmentations that keep the labels true: jitter, point dropout, a turn about the vertical
(z of the object frame the inputs are in, see ``targets``) and a mirror image left to right,
each applied to the points and to the axes alike.

The mirror (y to -y in the object frame, whose x is the front's normal) turns a door hinged
on the left into one hinged on the right. A reflection M maps a turn by θ about d to a turn by
-θ about M d, so mirrored revolute states change sign; prismatic ones keep theirs."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Annotated

import torch
from pydantic import ConfigDict, Field

from pipeline.networks.targets import Batch

#: The mirror image: y to -y in the object frame (left to right); ``predict`` shows models it too.
MIRROR = torch.tensor([1.0, -1.0, 1.0])


@dataclass(frozen=True)
class AugmentConfig:
    """How much each augmentation changes a batch (``train.augment``, ``finetune.augment``)."""

    __pydantic_config__ = ConfigDict(extra="forbid")

    jitter: Annotated[float, Field(ge=0.0)] = 0.005
    """Gaussian noise on every point, in normalised units (object radius = 1)."""
    dropout: Annotated[float, Field(ge=0.0, le=1.0)] = 0.1
    """Largest share of points per frame replaced by copies of kept ones."""
    rotate_deg: Annotated[float, Field(ge=0.0, le=180.0)] = 5.0
    """Largest turn about the vertical (the input frame's z), degrees: the input frame's x is
    the estimated front, so a few degrees cover the estimate's own error."""
    mirror: Annotated[float, Field(ge=0.0, le=1.0)] = 0.5
    """Probability that a sample is mirrored left to right (y to -y), revolute states negated."""


def augment(batch: Batch, config: AugmentConfig, generator: torch.Generator) -> Batch:
    """A copy of ``batch`` with its augmentations drawn from ``generator``."""
    points = batch.points
    B, T, N, _ = points.shape
    angle = (torch.rand(B, generator=generator) * 2 - 1) * math.radians(config.rotate_deg)
    cos, sin = torch.cos(angle), torch.sin(angle)
    rotation = torch.zeros(B, 3, 3)
    rotation[:, 0, 0], rotation[:, 0, 1] = cos, -sin
    rotation[:, 1, 0], rotation[:, 1, 1] = sin, cos
    rotation[:, 2, 2] = 1.0
    mirrored = torch.rand(B, generator=generator) < config.mirror
    side = torch.where(mirrored, -1.0, 1.0)
    rotation = rotation * torch.where(mirrored[:, None], MIRROR, 1.0)[:, None, :]  # mirror first, then turn
    turned = torch.einsum("bij,btnj->btni", rotation, points)
    turned = turned + torch.randn(turned.shape, generator=generator) * config.jitter
    # The whole frames' nearest points turn with the points, and follow them where dropped.
    anchors = None if batch.anchors is None else torch.einsum("bij,btncj->btnci", rotation, batch.anchors)
    if config.dropout > 0:
        share = torch.rand(B, T, 1, generator=generator) * config.dropout
        dropped = torch.rand(B, T, N, generator=generator) < share
        source = torch.randint(0, N, (B, T, N), generator=generator)
        index = torch.where(dropped, source, torch.arange(N).expand(B, T, N))
        turned = torch.gather(turned, 2, index.unsqueeze(-1).expand(B, T, N, 3))
        if anchors is not None:
            anchors = torch.gather(anchors, 2, index[..., None, None].expand(*anchors.shape))
    revolute = (batch.types == 0) & (batch.mask > 0)
    states = torch.where(revolute.unsqueeze(-1), batch.states * side[:, None, None], batch.states)
    return replace(
        batch,
        points=turned,
        anchors=anchors,
        states=states,
        directions=torch.einsum("bij,bkj->bki", rotation, batch.directions),
        positions=torch.einsum("bij,bkj->bki", rotation, batch.positions),
    )
