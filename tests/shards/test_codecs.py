from __future__ import annotations

from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from pipeline.shards import DatasetWriter, Provenance, load_schema, open_dataset
from pipeline.shards.codecs import column_codecs, column_levels, describe, parse_compression
from tests.shards.helpers import DIMS, sample_rows


def _chunk_codecs(path: Path) -> dict[str, str]:
    group = pq.ParquetFile(path).metadata.row_group(0)
    return {group.column(i).path_in_schema: group.column(i).compression for i in range(group.num_columns)}


def test_a_mapping_sets_each_columns_codec_in_the_written_shards(tmp_path: Path) -> None:
    rows = sample_rows(6, seed=0)
    compression = {"default": "zstd", "points": "none", "category": "lz4"}
    with DatasetWriter(tmp_path / "d", "sequence", DIMS, Provenance(), compression=compression) as writer:
        writer.write_rows("train", rows)
    (shard,) = open_dataset(tmp_path / "d", "train").files
    written = _chunk_codecs(shard)
    assert written.pop("points.list.element") == "UNCOMPRESSED"
    assert written.pop("category").startswith("LZ4")
    nested = [path for path in written if "." in path]
    assert nested, "the sequence schema has nested columns whose leaves must be named"
    assert set(written.values()) == {"ZSTD"}
    # The planned codecs name exactly the leaves Parquet wrote.
    schema = load_schema("sequence").arrow(DIMS)
    assert set(column_codecs(compression, schema)) == set(_chunk_codecs(shard))
    table = open_dataset(tmp_path / "d", "train").to_pyarrow().to_table()
    assert table.num_rows == 6


def test_a_single_codec_covers_every_leaf_and_levels_go_only_where_taken() -> None:
    schema = pa.schema([("a", pa.string()), ("b", pa.list_(pa.float32(), 3)), ("c", pa.binary(4))])
    assert column_codecs("LZ4", schema) == {"a": "lz4", "b.list.element": "lz4", "c": "lz4"}
    codecs = column_codecs({"default": "zstd", "c": "none"}, schema)
    assert column_levels(codecs, 1) == {"a": 1, "b.list.element": 1}
    assert column_levels(column_codecs("none", schema), 1) is None
    assert column_levels(codecs, None) is None


@pytest.mark.parametrize(
    ("compression", "message"),
    [
        ("lz5", "unknown codec 'lz5'"),
        ({"default": "lz4", "rbg": "none"}, "no column rbg"),
        ({"c": "none"}, "no codec for column 'a'"),
        ({"default": "lz4", "c": 3}, "compression of 'c': unknown codec 3"),
    ],
)
def test_bad_compression_is_refused_with_what_is_wrong(compression: object, message: str) -> None:
    schema = pa.schema([("a", pa.string()), ("c", pa.binary(4))])
    with pytest.raises(ValueError, match=message):
        column_codecs(compression, schema)  # type: ignore[arg-type]


def test_command_line_form_round_trips() -> None:
    assert parse_compression("lz4") == "lz4"
    assert parse_compression("lz4,rgb=none") == {"default": "lz4", "rgb": "none"}
    assert describe(parse_compression("lz4, rgb=none")) == "lz4, rgb none"
    assert describe("zstd") == "zstd"
