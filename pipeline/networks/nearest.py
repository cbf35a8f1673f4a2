"""Nearest points between a sequence's frames: what the motion cues are measured against.

A motion cue (``architectures.with_motion``) is a point's offset from the nearest point of
frame 0 (``first``) or of the frame before (``before``). Searched among every point of those
frames rather than the few a model sees, a still point's offset is the cloud's spacing, not
the subset's. Training finds those neighbours once per sample (``nearest_indices``, cached
with the decoded shards: the search would otherwise cost a fifth of each step), inference
per call (``nearest_points``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from scipy.spatial import cKDTree

#: Motion cues a point may carry: its offset from the nearest point of frame 0 (how far its
#: part has come) and from the nearest point of the frame before (what moves now).
MOTION_CUES = ("first", "before")


def reference_frames(cue: str, frames: int) -> list[int]:
    """The frame each frame's points are measured against under ``cue``."""
    if cue not in MOTION_CUES:
        raise ValueError(f"motion cues are {MOTION_CUES}, not {cue!r}")
    return [0] * frames if cue == "first" else [max(t - 1, 0) for t in range(frames)]


def _nearest_in(query: np.ndarray, cloud: np.ndarray, frames: list[int]) -> np.ndarray:
    """(T, N) int: for each point of ``query``'s frame t (T, N, 3), where the nearest point of
    ``cloud``'s frame ``frames[t]`` (T, M, 3) lies, as frames[t] * M + its index: a k-d tree
    per reference frame (scipy), several times faster on the CPU than distance matrices."""
    T, N, _ = query.shape
    found = np.empty((T, N), np.int64)
    for f in sorted(set(frames)):
        ts = [t for t, g in enumerate(frames) if g == f]
        found[ts] = f * cloud.shape[1] + cKDTree(cloud[f]).query(query[ts].reshape(-1, 3))[1].reshape(
            len(ts), N
        )
    return found


def nearest_indices(clouds: np.ndarray, cues: Sequence[str]) -> np.ndarray:
    """(T, N, C) int32: for each point of frame t of ``clouds`` (T, N, 3) and cue c, where the
    nearest point of its reference frame f (``reference_frames``) lies, as f * N + its index."""
    T, N, _ = clouds.shape
    found = [_nearest_in(clouds, clouds, reference_frames(cue, T)) for cue in cues]
    return np.stack(found, axis=-1).astype(np.int32) if found else np.zeros((T, N, 0), np.int32)


def gather_nearest(clouds: torch.Tensor, indices: torch.Tensor) -> torch.Tensor:
    """(B, T, N, C, 3): the points of ``clouds`` (B, T, M, 3) that ``indices`` (B, T, N, C, as
    ``nearest_indices`` gives them) name."""
    B, T, N, C = indices.shape
    flat = indices.long().reshape(B, T * N * C, 1).expand(-1, -1, 3)
    return torch.gather(clouds.reshape(B, -1, 3), 1, flat).reshape(B, T, N, C, 3)


def nearest_points(points: torch.Tensor, reference: torch.Tensor, cues: Sequence[str]) -> torch.Tensor:
    """(B, T, N, C, 3): for each point of ``points`` (B, T, N, 3) and cue c, the nearest point of
    its reference frame in ``reference`` (B, T, M, 3): by k-d trees on the CPU, elsewhere by
    distance matrices."""
    B, T, N, _ = points.shape
    if points.device.type == "cpu":
        query, cloud = points.detach().numpy(), reference.detach().numpy()
        indices = np.zeros((B, T, N, len(cues)), np.int64)
        for c, cue in enumerate(cues):
            for b in range(B):
                indices[b, :, :, c] = _nearest_in(query[b], cloud[b], reference_frames(cue, T))
        return gather_nearest(reference, torch.from_numpy(indices))
    columns = []
    for cue in cues:
        nearest = []
        for t, f in enumerate(reference_frames(cue, T)):
            index = torch.cdist(points[:, t], reference[:, f]).argmin(dim=-1, keepdim=True)
            nearest.append(reference[:, f].gather(1, index.expand(-1, -1, 3)))
        columns.append(torch.stack(nearest, dim=1))
    return torch.stack(columns, dim=3) if columns else points.new_zeros((B, T, N, 0, 3))
