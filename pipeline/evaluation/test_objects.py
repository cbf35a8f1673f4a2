"""A test sample's object rebuilt as it was rendered: the same seed, joints and size."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pipeline.sim.objects import SimObject
from pipeline.sim.sample import SampleTask, build_object


def rebuilt_object(
    row: dict[str, Any], workdir: Path, max_joints: int = 3, real_size: bool = True
) -> SimObject:
    """The object of test ``row`` (``sample_id``, ``category``, ``source``, ``seed``, and
    ``folder`` for a PartNet-Mobility one), URDFs written under ``workdir``, with at most
    ``max_joints`` operated and PartNet objects at real sizes when ``real_size`` (as
    ``render_sim.max_joints`` and ``render_sim.partnet_real_size`` rendered it)."""
    task = SampleTask(
        str(row["sample_id"]),
        str(row["category"]),
        str(row["source"]),
        int(row["seed"]),
        "test",
        str(row.get("folder", "")),
    )
    return build_object(task, workdir, max_joints, real_size)
