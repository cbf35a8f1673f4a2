"""What moves during a demonstration, seen by a camera that stands still."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from pipeline.clouds.pinhole import backproject

Array = NDArray[np.float64]

#: Depth change (m) between two frames that counts as motion (several times the noise at 2 m).
MOTION_M = 0.03


def moved_points(first: NDArray[np.float32], last: NDArray[np.float32], K: Array) -> tuple[Array, Array]:
    """Camera points of the ``first`` and of the ``last`` depth image (metres) where depth
    changed by more than ``MOTION_M``: where the moving parts were, and where they went."""
    changed = (first > 0) & (last > 0) & (np.abs(first - last) > MOTION_M)
    return backproject(np.where(changed, first, 0), K), backproject(np.where(changed, last, 0), K)
