"""A test row's object rebuilt as it was rendered."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.evaluation.test_objects import rebuilt_object
from pipeline.sim import procedural
from pipeline.sim.sample import SampleTask, build_object
from tests.conftest import REALDATA, require


def test_a_row_rebuilds_the_object_its_seed_drew(tmp_path: Path) -> None:
    row = {"sample_id": "fridge-7", "category": "fridge", "source": "procedural", "seed": 7}
    assert rebuilt_object(row, tmp_path).order == procedural.generate("fridge", 7, tmp_path).order
    folder = str(require(REALDATA / "partnet_mobility" / "45780"))
    task = SampleTask("partnet-45780-2", "storage_furniture", "partnet", 11, "test", folder)
    fields = ("sample_id", "category", "source", "seed", "folder")
    rebuilt = rebuilt_object({k: getattr(task, k) for k in fields}, tmp_path, max_joints=2)
    rendered = build_object(task, tmp_path, 2)
    assert rebuilt.order == rendered.order and len(rebuilt.order) <= 2
    np.testing.assert_allclose(rebuilt.bounds()[0], rendered.bounds()[0])
