"""Procedurally generated articulated objects of the paper's seven categories."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.io import atomic_write_text
from pipeline.sim.articulation import Articulation
from pipeline.sim.objects import Operation, SimObject
from pipeline.sim.procedural.builder import UrdfBuilder
from pipeline.sim.procedural.categories import CATEGORIES
from pipeline.sim.sim_error import SimError

__all__ = ["CATEGORIES", "generate"]


def generate(category: str, seed: int, folder: str | Path) -> SimObject:
    """Object ``seed`` of ``category``: its URDF is written to ``folder``, then loaded."""
    if category not in CATEGORIES:
        raise SimError(f"{category}-{seed}", f"unknown category (known: {', '.join(CATEGORIES)})")
    object_id = f"{category}-{seed}"
    rng = np.random.default_rng([seed, sorted(CATEGORIES).index(category)])
    builder = UrdfBuilder(object_id)
    parts = CATEGORIES[category](builder, rng)
    path = Path(folder) / f"{object_id}.urdf"
    atomic_write_text(path, builder.to_xml())
    articulation = Articulation(path, object_id)
    operations = tuple(Operation(part.name, 0.0, part.open_limit, part.contact) for part in parts)
    return SimObject(object_id, category, "procedural", path, articulation, operations)
