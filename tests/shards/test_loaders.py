"""The shards load where users load data, without our code: Hugging Face ``datasets``, DuckDB
and Ray Data read them as they are, and the points come back with the shapes ``meta/info.json``
gives."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pipeline.shards import DatasetWriter, Provenance
from tests.shards.helpers import DIMS, sample_rows


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("loaders") / "sim"
    with DatasetWriter(root, "sequence", DIMS, Provenance(git_commit="loaders"), row_group_rows=8) as writer:
        writer.write_rows("train", sample_rows(20, seed=1))
        writer.write_rows("val", sample_rows(6, seed=2, start=20))
    return root


def _expected(root: Path) -> dict[str, np.ndarray]:
    """The points written, by sample id."""
    return {row["sample_id"]: row["points"] for row in sample_rows(20, seed=1)}


def _shape(root: Path, column: str) -> list[int]:
    return json.loads((root / "meta" / "info.json").read_text())["shapes"][column]  # type: ignore[no-any-return]


def test_hugging_face_datasets_reads_the_shards(dataset: Path) -> None:
    from datasets import load_dataset

    files = {"train": str(dataset / "train" / "*.parquet"), "validation": str(dataset / "val" / "*.parquet")}
    loaded = load_dataset("parquet", data_files=files, cache_dir=str(dataset.parent / "hf-cache"))
    assert (loaded["train"].num_rows, loaded["validation"].num_rows) == (20, 6)
    expected = _expected(dataset)
    shape = _shape(dataset, "points")
    for row in loaded["train"].with_format("numpy"):
        points = np.asarray(row["points"], np.float32).reshape(shape)
        assert np.array_equal(points, expected[row["sample_id"]])


def test_duckdb_queries_the_shards(dataset: Path) -> None:
    import duckdb

    pattern = str(dataset / "train" / "*.parquet")
    counts = dict(duckdb.sql(f"SELECT category, count(*) FROM '{pattern}' GROUP BY category").fetchall())
    assert counts == {"fridge": 7, "microwave": 7, "drawer": 6}
    expected = _expected(dataset)
    shape = _shape(dataset, "points")
    for sample_id, points in duckdb.sql(f"SELECT sample_id, points FROM '{pattern}'").fetchall():
        assert np.array_equal(np.asarray(points, np.float32).reshape(shape), expected[sample_id])


def test_ray_data_reads_the_shards(dataset: Path) -> None:
    import ray

    expected = _expected(dataset)
    shape = _shape(dataset, "points")
    try:
        rows = ray.data.read_parquet(str(dataset / "train")).take_all()
    finally:
        ray.shutdown()
    assert sorted(row["sample_id"] for row in rows) == sorted(expected)
    for row in rows:
        assert np.array_equal(
            np.asarray(row["points"], np.float32).reshape(shape), expected[row["sample_id"]]
        )
