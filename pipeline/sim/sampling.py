"""From a rendered frame to the object's labelled points with sensor noise (then FPS: ``clouds``).

Depth noise follows the axial model of structured-light / ToF sensors (Nguyen et al. 2012):
sigma(z) = base + quadratic * (z - 0.4 m)^2, applied along each pixel's ray, plus a share of
pixels dropped at random.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pipeline.sim.render.base import HAND, RenderedFrame


@dataclass(frozen=True)
class NoiseConfig:
    """Depth-noise model of the simulated sensor."""

    base: float = 0.0012
    """Axial noise standard deviation at 0.4 m, metres."""
    quadratic: float = 0.0019
    """Growth of the standard deviation with (depth - 0.4 m)^2, metres per m^2."""
    dropout: float = 0.01
    """Share of valid pixels lost at random (no depth returned)."""


def object_points(
    frame: RenderedFrame,
    link_labels: NDArray[np.int16],
    noise: NoiseConfig,
    rng: np.random.Generator,
    hand: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.int16], NDArray[np.int64]]:
    """Points of the object's links (floor and background removed; the hand too unless
    ``hand``), with noise.

    ``link_labels[k]`` is the label of link ``k``; hand points are labelled -1. Returns points
    (M, 3), labels (M,) and their pixel indices (M,) into the flattened image.
    """
    link = frame.link.reshape(-1)
    keep = np.flatnonzero((link >= 0) | (hand & (link == HAND)))
    if noise.dropout > 0 and keep.size:
        keep = keep[rng.random(keep.size) >= noise.dropout]
    points = frame.xyz.reshape(-1, 3)[keep].astype(np.float64)
    depth = points[:, 2]
    sigma = noise.base + noise.quadratic * (depth - 0.4) ** 2
    noisy = depth + rng.normal(size=depth.size) * sigma
    points *= (np.maximum(noisy, 1e-3) / depth)[:, None]
    labels = np.where(link[keep] >= 0, link_labels[np.maximum(link[keep], 0)], -1).astype(np.int16)
    return points, labels, keep
