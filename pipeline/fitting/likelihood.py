"""Mixture likelihood of residuals: Gaussian inliers plus uniform outliers (Sturm et al.)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.special import logsumexp

Array = NDArray[np.float64]


def robust_sigma(residuals: Array, floor: float) -> float:
    """Noise scale from the median residual norm (3-D Gaussian), never below ``floor``."""
    # For a 3-D isotropic Gaussian the median of the norm is about 1.538 sigma.
    return max(float(np.median(residuals)) / 1.538, floor)


def mixture_log_likelihood(
    residuals: Array, sigma: float, outlier_ratio: float, volume: float, dims: int = 3
) -> float:
    """Sum over frames of log((1-g) N(r; sigma) + g / volume), r the residual norm in ``dims``-D."""
    gaussian = -0.5 * (residuals / sigma) ** 2 - dims * np.log(np.sqrt(2.0 * np.pi) * sigma)
    outlier = np.full_like(residuals, -np.log(volume))
    terms = np.stack([gaussian + np.log1p(-outlier_ratio), outlier + np.log(outlier_ratio)])
    return float(np.sum(logsumexp(terms, axis=0)))


def extent_volume(points: Array, floor: float) -> float:
    """Volume of the track's bounding box, each side at least ``floor`` (outlier density)."""
    sides = np.maximum(points.max(axis=0) - points.min(axis=0), floor)
    return float(np.prod(sides))
