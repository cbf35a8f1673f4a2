"""Farthest-point sampling (open3d's) of a labelled cloud to a fixed size, on a random subset of
at most ``presample`` points (a large speed-up with no visible change in coverage)."""

from __future__ import annotations

import numpy as np
import open3d as o3d
from numpy.typing import NDArray


def farthest_point_sample(
    points: NDArray[np.float64],
    labels: NDArray[np.int16],
    count: int,
    rng: np.random.Generator,
    presample: int = 4096,
) -> tuple[NDArray[np.float32], NDArray[np.int16]]:
    """``count`` points by open3d's farthest-point sampling, labels carried along.

    With fewer than ``count`` points, all are kept and random ones repeated to fill up.
    """
    if len(points) == 0:
        raise ValueError("no points to sample from")
    if len(points) > presample:
        subset = np.sort(rng.choice(len(points), presample, replace=False))
        points, labels = points[subset], labels[subset]
    if len(points) <= count:
        fill = rng.choice(len(points), count - len(points), replace=True)
        index = np.concatenate([np.arange(len(points)), fill])
        return points[index].astype(np.float32), labels[index]
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    # Colours ride along through the selection: the first channel carries each point's index.
    carrier = np.zeros_like(points)
    carrier[:, 0] = np.arange(len(points))
    cloud.colors = o3d.utility.Vector3dVector(carrier)
    picked = np.asarray(cloud.farthest_point_down_sample(count).colors)[:, 0].round().astype(np.int64)
    return points[picked].astype(np.float32), labels[picked]
