"""The recorder's supersampling: block means of colour, depth only where every sample hit."""

from __future__ import annotations

import numpy as np

from pipeline.simrig.scene import _downsample


def test_downsample_averages_blocks_and_drops_depth_blocks_with_a_miss() -> None:
    rng = np.random.default_rng(0)
    colour = rng.random((6, 8, 4), dtype=np.float32)
    depth = rng.uniform(0.5, 2.0, (6, 8)).astype(np.float32)
    depth[0, 1] = 0.0  # one sample of block (0, 0) hit nothing
    rgb, averaged = _downsample(colour, depth, 2)
    assert rgb.shape == (3, 4, 3) and averaged.shape == (3, 4)
    expected = colour[..., :3].reshape(3, 2, 4, 2, 3).mean(axis=(1, 3))
    assert np.abs(rgb.astype(int) - np.round(expected * 255)).max() <= 1
    assert averaged[0, 0] == 0.0
    assert np.allclose(averaged[1:], depth.reshape(3, 2, 4, 2).mean(axis=(1, 3))[1:], atol=1e-6)
    assert np.allclose(averaged[0, 1:], depth.reshape(3, 2, 4, 2).mean(axis=(1, 3))[0, 1:], atol=1e-6)
