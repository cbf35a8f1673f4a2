from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import torch
from torch.utils.data import DataLoader

from pipeline.oksm import oksms_from_arrow
from pipeline.shards import (
    DatasetInfo,
    DatasetWriter,
    Provenance,
    RowError,
    SchemaError,
    ShardError,
    check_shard,
    load_schema,
    open_dataset,
)
from pipeline.shards.schema import META_PROVENANCE, META_SCHEMA_VERSION
from pipeline.shards.table import fixed_array, rows_to_table
from pipeline.shards.torch_dataset import ShardStream
from tests.shards.helpers import DIMS, sample_rows


def _write(root: Path, rows: int = 90, **options: int) -> Path:
    provenance = Provenance(inputs={"raw/a.bag": "abc"}, params={"points": 64}, git_commit="deadbeef")
    with DatasetWriter(root, "sequence", DIMS, provenance, **options) as writer:
        for start in range(0, rows, 10):
            writer.write_rows("train", sample_rows(10, seed=start, start=start))
        writer.write_rows("val", sample_rows(6, seed=999, start=rows))
    return root


@pytest.fixture
def dataset_root(tmp_path: Path) -> Path:
    return _write(tmp_path / "sim", target_shard_bytes=100_000, row_group_rows=16)


def test_schema_files_document_every_field() -> None:
    for table in ("sequence", "frame", "oksm"):
        schema = load_schema(table)
        assert schema.version >= 1
        for spec in schema.fields:
            assert spec.get("description"), f"{table}.{spec['name']} has no description"
    arrow = load_schema("sequence").arrow(DIMS)
    points = arrow.field("points")
    assert points.type == pa.list_(pa.float32(), 12 * 64 * 3)
    assert json.loads(points.metadata[b"shape"]) == [12, 64, 3]
    assert points.metadata[b"unit"] == b"m"
    with pytest.raises(SchemaError, match="dimensions"):
        load_schema("sequence").arrow({"frames": 12})


def test_round_trip_rolls_shards_and_keeps_rows(dataset_root: Path) -> None:
    dataset = open_dataset(dataset_root, "train")
    assert len(dataset.files) > 1, "target size should roll several shards"
    table = dataset.to_pyarrow().to_table()
    assert table.num_rows == 90
    expected = sample_rows(10, seed=0, start=0)
    first = table.slice(0, 10)
    points = first.column("points").combine_chunks().flatten().to_numpy().reshape(10, 12, 64, 3)
    np.testing.assert_array_equal(points, np.stack([r["points"] for r in expected]))
    assert oksms_from_arrow(first.column("oksm"))[0].dof == expected[0]["dof"]
    for path in dataset.files:
        metadata = pq.ParquetFile(path).metadata
        assert metadata.row_group(0).column(0).compression == "ZSTD"
        assert all(metadata.row_group(i).num_rows <= 16 for i in range(metadata.num_row_groups))


def test_metadata_carries_schema_and_provenance(dataset_root: Path) -> None:
    dataset = open_dataset(dataset_root)
    metadata = dataset.schema.metadata
    assert metadata[META_SCHEMA_VERSION] == str(load_schema("sequence").version).encode()
    provenance = Provenance.from_json(metadata[META_PROVENANCE])
    assert provenance.inputs == {"raw/a.bag": "abc"}
    assert provenance.params == {"points": 64}
    assert provenance.git_commit == "deadbeef"
    assert provenance.package_version


def test_info_and_stats_beside_the_data(dataset_root: Path) -> None:
    info = DatasetInfo.read(dataset_root)
    assert info.splits["train"].samples == 90 and info.splits["val"].samples == 6
    assert info.splits["train"].per_category == {"drawer": 30, "fridge": 30, "microwave": 30}
    assert info.shapes["points"] == [12, 64, 3]
    assert info.schema_version == load_schema("sequence").version
    stats = json.loads((dataset_root / "meta" / "stats.json").read_text())
    points = stats["train"]["points"]
    assert points["count"] == 90 * 12 * 64
    assert np.allclose(points["mean"], 0.0, atol=0.02) and np.allclose(points["std"], 1.0, atol=0.02)
    assert stats["train"]["category"]["value_counts"]["fridge"] == 30


def test_pandas_and_numpy_views(dataset_root: Path) -> None:
    dataset = open_dataset(dataset_root, "val")
    frame = dataset.to_pandas(["sample_id", "category", "points"])
    assert list(frame.columns) == ["sample_id", "category", "points"] and len(frame) == 6
    arrays = next(dataset.iter_arrays(["points", "dof"]))
    assert arrays["points"].shape[1:] == (12, 64, 3) and arrays["points"].dtype == np.float32
    assert arrays["dof"].dtype == np.int8


def test_torch_stream_covers_every_row_once_across_workers(dataset_root: Path) -> None:
    stream = ShardStream(dataset_root, "train", columns=["sample_id", "points"], shuffle=True, seed=3)
    loader = DataLoader(stream, batch_size=8, num_workers=2, collate_fn=lambda b: b)
    seen = [s["sample_id"] for batch in loader for s in batch]
    assert sorted(seen) == [f"s{i:05d}" for i in range(90)]
    sample = next(iter(stream))
    assert isinstance(sample["points"], torch.Tensor) and sample["points"].shape == (12, 64, 3)
    sample["points"] += 1.0  # writable: transforms may work in place


def test_torch_stream_batches_and_epochs(dataset_root: Path) -> None:
    stream = ShardStream(dataset_root, "train", columns=["sample_id", "points"], batch_size=8, shuffle=True)
    first = [b["sample_id"] for b in stream]
    assert all(len(ids) <= 8 for ids in first) and sum(len(ids) for ids in first) == 90
    again = [b["sample_id"] for b in stream]
    stream.set_epoch(1)
    other = [b["sample_id"] for b in stream]
    assert first == again and first != other


@pytest.mark.parametrize("shuffle", [True, False])
def test_torch_stream_cache_gives_the_same_passes_and_stays_intact(dataset_root: Path, shuffle: bool) -> None:
    """A cached stream yields what an uncached one does, epoch after epoch, skips the decode
    once cached, and in-place edits of what it yields do not reach its cache."""
    columns = ["sample_id", "points"]
    options = {"columns": columns, "batch_size": 8, "shuffle": shuffle}
    plain = ShardStream(dataset_root, "train", **options)  # type: ignore[arg-type]
    cached = ShardStream(dataset_root, "train", cache_bytes=10**8, **options)  # type: ignore[arg-type]
    for epoch in (0, 1):
        plain.set_epoch(epoch)
        cached.set_epoch(epoch)
        for a, b in zip(plain, cached, strict=True):
            assert a["sample_id"] == b["sample_id"] and torch.equal(a["points"], b["points"])
            b["points"] += 1.0  # must not reach the cache: the next epoch compares again
    assert len(cached._cache) == len(cached._units) and not plain._cache
    for path, index, _ in cached._units:  # the cache answers: the files are no longer read
        assert cached._read({}, path, index)[1]
    one_by_one = ShardStream(dataset_root, "train", columns=columns, cache_bytes=10**8)
    first = [s["points"].clone() for s in one_by_one]
    for sample in one_by_one:
        sample["points"] += 1.0
    assert all(torch.equal(a, s["points"]) for a, s in zip(first, one_by_one, strict=True))
    small = ShardStream(dataset_root, "train", columns=columns, cache_bytes=1000)
    assert len(list(small)) == 90 and not small._cache  # a budget below one row group: streamed


def test_derived_columns_are_computed_once_per_row_group_and_cached(dataset_root: Path) -> None:
    calls: list[int] = []

    def derive(rows: dict[str, Any]) -> dict[str, Any]:
        calls.append(len(rows["points"]))
        return {**rows, "extent": rows["points"].flatten(1).abs().amax(dim=1)}

    stream = ShardStream(
        dataset_root, "train", columns=["points"], batch_size=8, derive=derive, cache_bytes=10**8
    )
    for epoch in (0, 1, 2):
        stream.set_epoch(epoch)
        for batch in stream:
            assert torch.equal(batch["extent"], batch["points"].flatten(1).abs().amax(dim=1))
    assert sum(calls) == 90 and len(calls) == len(stream._units)  # the first pass only
    uncached = ShardStream(dataset_root, "train", columns=["points"], derive=derive)
    calls.clear()
    assert len(list(uncached)) == 90 and sum(calls) == 90


def test_truncated_shard_is_refused_with_file_name(dataset_root: Path) -> None:
    shard = sorted((dataset_root / "train").glob("*.parquet"))[0]
    data = shard.read_bytes()
    shard.write_bytes(data[: len(data) // 2])
    with pytest.raises(ShardError, match=rf"{shard.name}: not a readable Parquet file"):
        open_dataset(dataset_root, "train")


def test_wrong_version_and_missing_column_are_refused(tmp_path: Path, dataset_root: Path) -> None:
    source = sorted((dataset_root / "train").glob("*.parquet"))[0]
    table = pq.read_table(source)
    old = table.replace_schema_metadata({**table.schema.metadata, META_SCHEMA_VERSION: b"0"})
    pq.write_table(old, tmp_path / "old.parquet")
    newest = load_schema("sequence").version
    with pytest.raises(
        ShardError, match=rf"old.parquet: schema 'sequence' version 0, this reader needs version {newest}"
    ):
        check_shard(tmp_path / "old.parquet", "sequence")
    dropped = table.drop_columns(["point_link"]).replace_schema_metadata(table.schema.metadata)
    pq.write_table(dropped, tmp_path / "dropped.parquet")
    with pytest.raises(ShardError, match=r"dropped.parquet: missing column 'point_link'"):
        check_shard(tmp_path / "dropped.parquet", "sequence")
    with pytest.raises(ShardError, match="holds table 'sequence', expected 'frame'"):
        check_shard(source, "frame")


def test_failing_writer_leaves_no_valid_partial_shard_and_keeps_old_dataset(tmp_path: Path) -> None:
    root = _write(tmp_path / "sim", rows=20, row_group_rows=8)
    before = {p.name: p.read_bytes() for p in (root / "train").iterdir()}
    provenance = Provenance()
    with (
        pytest.raises(RuntimeError, match="worker died"),
        DatasetWriter(
            root, "sequence", DIMS, provenance, row_group_rows=8, target_shard_bytes=1 << 30
        ) as writer,
    ):
        writer.write_rows("train", sample_rows(20))  # two row groups flushed into a shard in progress
        raise RuntimeError("worker died")
    assert {p.name: p.read_bytes() for p in (root / "train").iterdir()} == before
    staging = tmp_path / ".sim.staging"
    leftovers = [p for p in staging.rglob("*") if p.is_file()]
    for path in leftovers:  # nothing there reads as a shard
        with pytest.raises(ShardError):
            check_shard(path, "sequence")


def test_bad_row_names_row_and_field(tmp_path: Path) -> None:
    rows = sample_rows(3)
    rows[2]["points"] = np.zeros((12, 10, 3), np.float32)
    with (
        pytest.raises(RowError, match=r"row 2, field 'points': shape \(12, 10, 3\)"),
        DatasetWriter(tmp_path / "d", "sequence", DIMS, Provenance()) as writer,
    ):
        writer.write_rows("train", rows)
    assert not (tmp_path / "d").exists()


@pytest.mark.parametrize("borrow", [False, True])
def test_rows_are_copied_unless_borrowed(borrow: bool) -> None:
    """A borrowed row's arrays become the table's memory; otherwise changing them later does
    not reach the table."""
    row = sample_rows(1)[0]
    schema = load_schema("sequence").arrow(DIMS)
    table = rows_to_table([row], schema, borrow=borrow)
    before = fixed_array(table.column("points"), row["points"].shape).copy()
    row["points"] += 1.0
    after = fixed_array(table.column("points"), row["points"].shape)
    assert np.array_equal(after, row["points"][None]) == borrow
    assert np.array_equal(after, before) != borrow


def test_three_loaders_and_the_card(dataset_root: Path) -> None:
    """pandas, pyarrow.dataset and the package's PyTorch stream read the same rows; the card
    beside the data names every field with its unit, the splits' counts and the licence."""
    import pandas as pd
    import pyarrow.dataset as ds

    frame = pd.read_parquet(dataset_root / "train", columns=["sample_id", "points"])
    table = ds.dataset(dataset_root / "train", format="parquet").to_table(columns=["sample_id", "points"])
    stream = ShardStream(dataset_root, "train", columns=["sample_id", "points"])
    streamed = {s["sample_id"]: s["points"] for s in stream}
    assert sorted(frame["sample_id"]) == sorted(table.column("sample_id").to_pylist()) == sorted(streamed)
    first = frame.iloc[0]
    flat = np.asarray(first["points"], np.float32)
    assert np.allclose(flat.reshape(12, 64, 3), streamed[first["sample_id"]].numpy())
    card = (dataset_root / "README.md").read_text()
    schema = load_schema("sequence")
    for spec in schema.fields:
        assert f"`{spec['name']}`" in card
    assert "| points | float32[12, 64, 3] | m |" in card.replace("`", "")
    assert "| train | 90 |" in card and "| val | 6 |" in card
    assert "PartNet-Mobility" in card and "non-commercial" in card


def _flip_in_page(path: Path, column: str = "points") -> None:
    """Flip one byte in the middle of ``column``'s pages in the first row group."""
    chunk = pq.ParquetFile(path).metadata.row_group(0)
    names = [chunk.column(i).path_in_schema for i in range(chunk.num_columns)]
    meta = chunk.column(next(i for i, name in enumerate(names) if name.startswith(column)))
    offset = meta.data_page_offset + meta.total_compressed_size // 2
    data = bytearray(path.read_bytes())
    data[offset] ^= 0x10
    path.write_bytes(bytes(data))


def test_a_flipped_byte_in_a_data_page_is_caught_by_every_reader_naming_the_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from pipeline.cli import main

    root = _write(tmp_path / "ds")
    assert main(["shards", str(root), "--verify"]) == 0
    assert "0 damaged" in capsys.readouterr().out
    shard = open_dataset(root, "train").files[0]
    _flip_in_page(shard)
    dataset = open_dataset(root, "train")  # the footer is intact: the dataset opens
    readers = {
        "to_pandas": lambda: dataset.to_pandas(),
        "iter_arrays": lambda: list(dataset.iter_arrays()),
        "content_hash": dataset.content_hash,
        "torch": lambda: list(ShardStream(dataset, batch_size=8)),
    }
    for name, read in readers.items():
        with pytest.raises((ShardError, OSError), match=str(shard.name)) as caught:
            read()
        assert "checksum" in str(caught.value).lower() or "corrupt" in str(caught.value).lower(), name
    assert main(["shards", str(root), "--verify"]) == 1
    captured = capsys.readouterr()
    assert str(shard) in captured.err and "1 damaged" in captured.out
