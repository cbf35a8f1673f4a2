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


def nearest_indices(clouds: np.ndarray, cues: Sequence[str]) -> np.ndarray:
    """(T, N, C) int32: for each point of frame t of ``clouds`` (T, N, 3) and cue c, where the
    nearest point of its reference frame f (``reference_frames``) lies, as f * N + its index."""
    T, N, _ = clouds.shape
    found = np.empty((T, N, len(cues)), np.int32)
    for c, cue in enumerate(cues):
        frames = reference_frames(cue, T)
        for f in sorted(set(frames)):
            ts = [t for t, g in enumerate(frames) if g == f]
            index = cKDTree(clouds[f]).query(clouds[ts].reshape(-1, 3))[1]
            found[ts, :, c] = f * N + index.reshape(len(ts), N)
    return found


def gather_nearest(clouds: torch.Tensor, indices: torch.Tensor) -> torch.Tensor:
    """(B, T, N, C, 3): the points of ``clouds`` (B, T, N, 3) that ``indices`` (B, T, N, C,
    from ``nearest_indices``) name."""
    B, T, N, C = indices.shape
    flat = indices.long().reshape(B, T * N * C, 1).expand(-1, -1, 3)
    return torch.gather(clouds.reshape(B, -1, 3), 1, flat).reshape(B, T, N, C, 3)


def nearest_points(points: torch.Tensor, reference: torch.Tensor, cues: Sequence[str]) -> torch.Tensor:
    """(B, T, N, C, 3): for each point of ``points`` (B, T, N, 3) and cue c, the nearest point of
    its reference frame in ``reference`` (B, T, M, 3). On the CPU by a k-d tree per reference
    cloud (scipy), several times faster there than distance matrices; elsewhere by those."""
    T = points.shape[1]
    columns = []
    for cue in cues:
        frames = reference_frames(cue, T)
        if points.device.type != "cpu":
            nearest = []
            for t, f in enumerate(frames):
                index = torch.cdist(points[:, t], reference[:, f]).argmin(dim=-1, keepdim=True)
                nearest.append(reference[:, f].gather(1, index.expand(-1, -1, 3)))
            columns.append(torch.stack(nearest, dim=1))
            continue
        query, cloud = points.detach().numpy(), reference.detach().numpy()
        found = np.empty_like(query)
        for b in range(len(query)):
            for f in sorted(set(frames)):
                ts = [t for t, g in enumerate(frames) if g == f]
                index = cKDTree(cloud[b, f]).query(query[b, ts].reshape(-1, 3))[1]
                found[b, ts] = cloud[b, f][index].reshape(len(ts), -1, 3)
        columns.append(torch.from_numpy(found))
    if not columns:
        return points.new_zeros((*points.shape[:3], 0, 3))
    return torch.stack(columns, dim=3)
