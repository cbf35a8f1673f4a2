"""The pinhole camera: camera-frame points to pixels and depth images back to points."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def project(K: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Pixel coordinates (N, 2) of camera-frame points (N, 3) through pinhole ``K``."""
    z = np.maximum(points[:, 2], 1e-6)
    return np.stack([K[0, 0] * points[:, 0] / z + K[0, 2], K[1, 1] * points[:, 1] / z + K[1, 2]], axis=1)


def backproject(depth: NDArray[np.float32], K: Array) -> Array:
    """Camera-frame points (N, 3) of the valid pixels of a depth image (metres)."""
    v, u = np.nonzero(depth > 0)
    z = depth[v, u].astype(np.float64)
    return np.stack([(u - K[0, 2]) * z / K[0, 0], (v - K[1, 2]) * z / K[1, 1], z], axis=1)
