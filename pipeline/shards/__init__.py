"""Versioned Parquet shard store: schemas from ``schemas/``, atomic writers, checked readers."""

from pipeline.shards.info import DatasetInfo, SplitInfo
from pipeline.shards.provenance import Provenance, hash_path
from pipeline.shards.reader import ShardDataset, ShardError, check_shard, open_dataset, open_shards
from pipeline.shards.schema import SchemaError, TableSchema, field_shape, load_schema
from pipeline.shards.table import RowError, fixed_array, rows_to_table
from pipeline.shards.writer import DatasetWriter, ShardWriter

__all__ = [
    "DatasetInfo",
    "DatasetWriter",
    "Provenance",
    "RowError",
    "SchemaError",
    "ShardDataset",
    "ShardError",
    "ShardWriter",
    "SplitInfo",
    "TableSchema",
    "check_shard",
    "field_shape",
    "fixed_array",
    "hash_path",
    "load_schema",
    "open_dataset",
    "open_shards",
    "rows_to_table",
]
