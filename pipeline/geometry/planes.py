"""The dominant plane of a cloud by RANSAC, the same on every run whatever the thread count.

open3d's ``segment_plane`` draws its samples from threads that share one generator, so even
seeded it returns a different plane from call to call on a multi-core machine (open3d
issue 7270, still so in 0.20); ``dvc repro`` would then write different shards from the
same frames. Here the candidate triples come from one seeded numpy generator, drawn before
any counting, and the winner is refined by least squares on its inliers.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: Candidate planes scored per matrix product: (points x this) distances at a time.
_CHUNK = 32


def dominant_plane(
    points: Array, threshold: float, iterations: int, seed: int = 0
) -> tuple[Array, NDArray[np.bool_]]:
    """(a, b, c, d) with unit (a, b, c), of the plane with most points within ``threshold``
    (metres) among ``iterations`` random triples, refined on its inliers; and the inlier mask.

    Raises ValueError for fewer than three points or when every triple is degenerate.
    """
    points = np.asarray(points, np.float64)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 3:
        raise ValueError(f"need an (N >= 3, 3) cloud for a plane, got shape {points.shape}")
    triples = np.random.default_rng(seed).integers(0, len(points), (iterations, 3))
    first, second, third = (points[triples[:, i]] for i in range(3))
    normals = np.cross(second - first, third - first)
    lengths = np.linalg.norm(normals, axis=1)
    keep = lengths > 1e-12
    if not keep.any():
        raise ValueError("every sampled triple of the cloud is degenerate (collinear points)")
    normals = normals[keep] / lengths[keep, None]
    offsets = -np.sum(normals * first[keep], axis=1)
    counts = np.empty(len(normals), np.int64)
    for start in range(0, len(normals), _CHUNK):
        block = slice(start, start + _CHUNK)
        distances = np.abs(points @ normals[block].T + offsets[block])
        counts[block] = np.count_nonzero(distances <= threshold, axis=0)
    best = int(np.argmax(counts))  # the first of equal counts: no dependence on scheduling
    inliers = np.abs(points @ normals[best] + offsets[best]) <= threshold
    centroid = points[inliers].mean(axis=0)
    normal = np.linalg.svd(points[inliers] - centroid, full_matrices=False)[2][-1]
    if normal @ normals[best] < 0:
        normal = -normal
    plane = np.append(normal, -normal @ centroid)
    return plane, np.abs(points @ plane[:3] + plane[3]) <= threshold
