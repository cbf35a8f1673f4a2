"""Small generated sequence samples for shard tests and benchmarks."""

from __future__ import annotations

from typing import Any

import numpy as np

from pipeline.oksm import oksm_to_dict
from tests.conftest import make_oksm

DIMS = {"frames": 12, "points": 64}


def sample_rows(count: int, seed: int = 0, points: int = 64, start: int = 0) -> list[dict[str, Any]]:
    """``count`` valid ``sequence`` rows with random points."""
    rng = np.random.default_rng(seed)
    categories = ("fridge", "microwave", "drawer")
    rows = []
    for index in range(start, start + count):
        category = categories[index % 3]
        oksm = make_oksm(
            kinds=("revolute",) if category != "fridge" else ("revolute", "prismatic"),
            category=category,
        )
        rows.append(
            {
                "sample_id": f"s{index:05d}",
                "object_id": f"o{index % 7}",
                "category": category,
                "source": "procedural",
                "split": "train",
                "seed": index,
                "dof": oksm.dof,
                "points": rng.normal(size=(12, points, 3)).astype(np.float32),
                "point_link": rng.integers(0, 3, size=(12, points)).astype(np.int16),
                "camera_intrinsics": np.array([[300, 0, 160], [0, 300, 120], [0, 0, 1]], np.float32),
                "image_size": np.array([320, 240], np.int32),
                "camera_pose": np.eye(4, dtype=np.float32),
                "front_yaw": 0.0,
                "oksm": oksm_to_dict(oksm),
            }
        )
    return rows
