"""From frames to clouds: noise follows its model, sampling keeps labels and covers the object."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from pipeline.clouds.sampling import farthest_point_sample
from pipeline.sim.render.base import BACKGROUND, HAND, RenderedFrame
from pipeline.sim.sampling import NoiseConfig, object_points


def _frame(depth: float, size: int = 200) -> RenderedFrame:
    v, u = np.mgrid[0:size, 0:size]
    xyz = np.stack([(u - size / 2) * depth / 300, (v - size / 2) * depth / 300, np.full(u.shape, depth)], -1)
    link = np.zeros(u.shape, dtype=np.int32)
    link[:, : size // 2] = 1
    link[:10] = BACKGROUND
    link[-10:] = HAND
    return RenderedFrame(xyz.astype(np.float32), link)


def test_only_object_pixels_are_kept_and_labels_map_through_links() -> None:
    frame = _frame(1.0)
    points, labels, pixels = object_points(
        frame, np.array([0, 3], np.int16), NoiseConfig(0, 0, 0), np.random.default_rng(0)
    )
    assert len(points) == 180 * 200
    assert set(np.unique(labels)) == {0, 3}
    assert (frame.link.reshape(-1)[pixels] >= 0).all()
    assert np.allclose(points, frame.xyz.reshape(-1, 3)[pixels], atol=1e-6)


def test_the_hand_is_kept_labelled_minus_one_when_asked() -> None:
    frame = _frame(1.0)
    points, labels, pixels = object_points(
        frame, np.array([0, 3], np.int16), NoiseConfig(0, 0, 0), np.random.default_rng(0), hand=True
    )
    assert len(points) == 190 * 200
    assert set(np.unique(labels)) == {-1, 0, 3}
    assert (labels[frame.link.reshape(-1)[pixels] == HAND] == -1).all()
    assert (frame.link.reshape(-1)[pixels] != BACKGROUND).all()


def test_depth_noise_grows_with_depth_as_modelled_and_stays_on_the_ray() -> None:
    noise = NoiseConfig(base=0.001, quadratic=0.002, dropout=0.0)
    spreads = []
    for depth in (0.5, 2.0, 4.0):
        frame = _frame(depth)
        points, _, pixels = object_points(frame, np.array([0, 1], np.int16), noise, np.random.default_rng(1))
        clean = frame.xyz.reshape(-1, 3)[pixels].astype(np.float64)
        spreads.append(np.std(points[:, 2] - clean[:, 2]))
        rays = clean / np.linalg.norm(clean, axis=1, keepdims=True)
        assert np.allclose(np.cross(points, rays), 0.0, atol=1e-5)  # moved along the pixel ray only
        expected = 0.001 + 0.002 * (depth - 0.4) ** 2
        assert abs(spreads[-1] - expected) < 0.05 * expected
    assert spreads[0] < spreads[1] < spreads[2]


def test_dropout_removes_its_share() -> None:
    points, _, _ = object_points(
        _frame(1.0), np.array([0, 1], np.int16), NoiseConfig(0, 0, 0.2), np.random.default_rng(2)
    )
    assert abs(len(points) / (180 * 200) - 0.8) < 0.01


def test_fps_keeps_each_points_label_and_covers_as_well_as_fps_on_every_point() -> None:
    rng = np.random.default_rng(3)
    points = rng.uniform(-0.5, 0.5, size=(30_000, 3)) * [1.0, 0.6, 0.02]
    labels = (points[:, 0] > 0.1).astype(np.int16) + 1
    sampled, sampled_labels = farthest_point_sample(
        points, labels, 1024, np.random.default_rng(4), presample=4096
    )
    assert sampled.shape == (1024, 3) and sampled.dtype == np.float32
    assert np.array_equal(sampled_labels, (sampled[:, 0] > 0.1).astype(np.int16) + 1)
    full, _ = farthest_point_sample(points, labels, 1024, np.random.default_rng(4), presample=len(points))
    radius = cKDTree(sampled).query(points)[0].max()
    reference = cKDTree(full).query(points)[0].max()
    assert radius < 1.5 * reference, (radius, reference)
    assert len(np.unique(sampled, axis=0)) == 1024


def test_fps_fills_up_from_too_few_points() -> None:
    points = np.random.default_rng(5).normal(size=(100, 3))
    sampled, labels = farthest_point_sample(
        points, np.arange(100, dtype=np.int16), 256, np.random.default_rng(6)
    )
    assert sampled.shape == (256, 3)
    assert set(labels.tolist()) == set(range(100))
