"""Sequence rows to model inputs and targets, in a frame normalised per sample.

Input normalisation (documented choice): every sequence is centred on the centroid of its
frame-0 points and scaled by their largest distance from it, so that objects from a laptop
to a fridge fill the same unit ball. Directions and revolute states do not change; positions
and prismatic states are scaled with the points, and predictions are mapped back.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

#: Joint slots per sample: joints beyond these are not predicted.
SLOTS = 3
#: Share of a joint's range it must pass for its motion to have started (onset target).
ONSET_SHARE = 0.05
TYPES = ("revolute", "prismatic")


@dataclass
class Batch:
    """A batch of normalised inputs and targets (B samples, T frames, N points, K slots)."""

    points: torch.Tensor
    """(B, T, N, 3) points, normalised."""
    center: torch.Tensor
    """(B, 3) centroid of frame 0 (camera frame, metres)."""
    scale: torch.Tensor
    """(B,) radius of frame 0 about the centroid, metres."""
    mask: torch.Tensor
    """(B, K) 1 where the slot holds a joint."""
    dof: torch.Tensor
    """(B,) joint count minus one (class index)."""
    types: torch.Tensor
    """(B, K) 0 revolute, 1 prismatic (0 where absent)."""
    directions: torch.Tensor
    """(B, K, 3) unit directions."""
    positions: torch.Tensor
    """(B, K, 3) reference points, normalised."""
    states: torch.Tensor
    """(B, K, T) states: radians, or normalised lengths for prismatic joints."""
    onsets: torch.Tensor
    """(B, K) frame where each joint starts to move, divided by T - 1."""
    point_link: torch.Tensor | None = None
    """(B, T, N) segmentation labels when the shards carry them (the analytic reference)."""

    def to(self, device: torch.device | str) -> Batch:
        """The batch on ``device``."""
        moved = {k: v.to(device) if isinstance(v, torch.Tensor) else v for k, v in vars(self).items()}
        return Batch(**moved)


def onset(states: np.ndarray) -> float:
    """The first frame (share of the sequence) where ``states`` passes ONSET_SHARE of its range."""
    span = float(np.abs(states).max())
    if span == 0:
        return 0.0
    moving = np.flatnonzero(np.abs(states) > ONSET_SHARE * span)
    return float(moving[0]) / max(len(states) - 1, 1) if moving.size else 1.0


def make_batch(rows: dict[str, Any]) -> Batch:
    """A ``Batch`` from a ShardStream batch (``points`` tensor and ``oksm`` dicts)."""
    points = rows["points"].to(torch.float32)
    B, T = points.shape[:2]
    center = points[:, 0].mean(dim=1)
    scale = (points[:, 0] - center[:, None]).norm(dim=-1).amax(dim=1).clamp_min(1e-3)
    normalised = (points - center[:, None, None]) / scale[:, None, None, None]
    mask = torch.zeros(B, SLOTS)
    types = torch.zeros(B, SLOTS, dtype=torch.long)
    directions = torch.zeros(B, SLOTS, 3)
    directions[..., 2] = 1.0
    positions = torch.zeros(B, SLOTS, 3)
    states = torch.zeros(B, SLOTS, T)
    onsets = torch.zeros(B, SLOTS)
    dof = torch.zeros(B, dtype=torch.long)
    for b, oksm in enumerate(rows["oksm"]):
        joints = list(oksm["joints"])[:SLOTS]
        dof[b] = max(len(joints), 1) - 1
        for k, joint in enumerate(joints):
            value = np.asarray(joint["states"], np.float64)
            prismatic = joint["type"] == "prismatic"
            mask[b, k] = 1.0
            types[b, k] = int(prismatic)
            directions[b, k] = torch.as_tensor(np.asarray(joint["direction"], np.float64))
            positions[b, k] = (
                torch.as_tensor(np.asarray(joint["position"], np.float64)) - center[b]
            ) / scale[b]
            states[b, k] = torch.as_tensor(value / float(scale[b]) if prismatic else value)
            onsets[b, k] = onset(value)
    link = rows.get("point_link")
    return Batch(normalised, center, scale, mask, dof, types, directions, positions, states, onsets, link)


def take_points(batch: Batch, count: int, generator: torch.Generator) -> Batch:
    """The batch with ``count`` points per frame, a random subset drawn from ``generator``
    (the shards' clouds are already farthest-point sampled, so any subset stays spread out)."""
    B, T, N, _ = batch.points.shape
    if count >= N:
        return batch
    index = torch.argsort(torch.rand(B, T, N, generator=generator), dim=-1)[..., :count]
    points = torch.gather(batch.points, 2, index.unsqueeze(-1).expand(B, T, count, 3))
    link = None if batch.point_link is None else torch.gather(batch.point_link, 2, index)
    return Batch(**{**vars(batch), "points": points, "point_link": link})
