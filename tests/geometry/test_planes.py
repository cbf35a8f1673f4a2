"""The dominant plane: the largest plane found, refined, the same on every call."""

from __future__ import annotations

import numpy as np
import open3d as o3d
import pytest

from pipeline.geometry import axis_angle_deg
from pipeline.geometry.planes import dominant_plane


def _two_walls(seed: int = 0) -> np.ndarray:
    """A large tilted plane (8000 points, 1 mm noise), a smaller one across it, and clutter."""
    rng = np.random.default_rng(seed)
    u, v = rng.uniform(-1, 1, (2, 8000))
    normal = np.array([0.2, -0.9, 0.3]) / np.linalg.norm([0.2, -0.9, 0.3])
    e1 = np.cross(normal, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    big = 0.5 * normal + u[:, None] * e1 + v[:, None] * e2 + rng.normal(0, 0.001, (8000, 1)) * normal
    small = np.c_[rng.uniform(-1, 1, 3000), rng.uniform(-1, 1, 3000), np.full(3000, 2.0)]
    clutter = rng.uniform(-1, 2, (1500, 3))
    return np.concatenate([big, small, clutter])


def test_the_largest_plane_is_found_with_its_points() -> None:
    cloud = _two_walls()
    plane, inliers = dominant_plane(cloud, 0.01, 200)
    truth = np.array([0.2, -0.9, 0.3]) / np.linalg.norm([0.2, -0.9, 0.3])
    assert np.isclose(np.linalg.norm(plane[:3]), 1.0)
    assert axis_angle_deg(plane[:3], truth) < 0.2  # least squares on 8000 points, 1 mm noise
    assert abs(abs(plane[3]) - 0.5) < 0.002
    assert inliers[:8000].mean() > 0.99  # the big plane's points
    assert inliers[8000:11000].mean() < 0.05  # not the smaller plane's


def test_it_agrees_with_open3d_and_repeats_exactly() -> None:
    cloud = _two_walls(1)
    runs = [dominant_plane(cloud, 0.01, 200) for _ in range(3)]
    for plane, inliers in runs[1:]:
        np.testing.assert_array_equal(plane, runs[0][0])
        np.testing.assert_array_equal(inliers, runs[0][1])
    open3d_cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud))
    theirs, their_inliers = open3d_cloud.segment_plane(0.01, 3, 200)
    assert axis_angle_deg(runs[0][0][:3], theirs[:3]) < 0.5
    assert abs(np.count_nonzero(runs[0][1]) - len(their_inliers)) < 0.02 * len(their_inliers)


def test_bad_clouds_are_refused() -> None:
    with pytest.raises(ValueError, match="shape"):
        dominant_plane(np.zeros((2, 3)), 0.01, 10)
    with pytest.raises(ValueError, match="degenerate"):
        dominant_plane(np.c_[np.arange(50.0), np.zeros(50), np.zeros(50)], 0.01, 10)
