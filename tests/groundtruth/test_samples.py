"""The recordings' sample cut: floor found, and found the same on every run."""

from __future__ import annotations

import numpy as np

from pipeline.clouds.floor import floor_plane
from pipeline.geometry import axis_angle_deg
from pipeline.groundtruth.samples import object_cloud


def _scene(seed: int = 0) -> np.ndarray:
    """A floor 1 m below a camera looking level (OpenCV axes: y down), with a box on it."""
    rng = np.random.default_rng(seed)
    floor = np.c_[rng.uniform(-1, 1, 30000), 1.0 + rng.normal(0, 0.002, 30000), rng.uniform(1, 3, 30000)]
    box = rng.uniform([-0.3, 0.4, 1.6], [0.3, 1.0, 2.2], (6000, 3))
    return np.concatenate([floor, box])


def test_the_floor_is_found_facing_up_and_the_same_on_every_call() -> None:
    scene = _scene()
    planes = [floor_plane(scene) for _ in range(10)]
    assert all(p is not None for p in planes)
    first = planes[0]
    assert first is not None
    assert axis_angle_deg(first[:3], [0.0, -1.0, 0.0]) < 2.0  # the normal points up (-y)
    assert abs(first[3] / np.linalg.norm(first[:3]) - 1.0) < 0.01  # 1 m below the camera
    for plane in planes[1:]:
        np.testing.assert_array_equal(plane, first)  # a seeded RANSAC, thread-independent: dvc repro repeats


def test_the_object_cut_drops_the_floor_and_repeats() -> None:
    scene = _scene(1)
    low, high = np.array([-0.5, 0.0, 1.4]), np.array([0.5, 1.05, 2.4])
    cuts = [object_cloud(scene, low, high) for _ in range(2)]
    np.testing.assert_array_equal(cuts[0], cuts[1])
    assert np.mean(cuts[0][:, 1] > 0.99) < 0.05  # few floor points are left
    assert len(cuts[0]) > 5000  # the box is kept
