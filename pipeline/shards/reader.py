"""Reading shards back: schema checks with clear errors, pyarrow.dataset and pandas access."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from pipeline.shards.info import DatasetInfo
from pipeline.shards.provenance import Provenance
from pipeline.shards.schema import (
    META_DIMENSIONS,
    META_PROVENANCE,
    META_SCHEMA_NAME,
    META_SCHEMA_VERSION,
    field_dtype,
    field_shape,
    load_schema,
)
from pipeline.shards.table import fixed_array


class ShardError(ValueError):
    """A shard cannot be used: unreadable, wrong schema, missing column. Names file and field."""


#: Errors pyarrow raises on a damaged file: a page checksum that does not match, a bad thrift
#: header, a codec that cannot decompress.
READ_ERRORS = (pa.ArrowInvalid, pa.ArrowIOError, OSError)


def parquet_file(path: str | Path) -> pq.ParquetFile:
    """A shard opened for reading with every page's checksum verified (ShardError naming it)."""
    try:
        return pq.ParquetFile(path, page_checksum_verification=True)
    except READ_ERRORS as error:
        raise ShardError(f"{path}: not a readable Parquet file (truncated or corrupt?): {error}") from None


def read_group(
    file: pq.ParquetFile, path: Path, index: int, columns: Sequence[str] | None = None
) -> pa.Table:
    """Row group ``index`` of an open shard; a damaged page is a ShardError naming the file."""
    try:
        return file.read_row_group(index, columns=list(columns) if columns else None)
    except READ_ERRORS as error:
        raise ShardError(
            f"{path}: row group {index} is damaged (page checksum or decoding): {error}"
        ) from None


def verify_shard(path: str | Path) -> int:
    """Read every page of a shard, checking each checksum; its rows (ShardError when damaged)."""
    path = Path(path)
    file = parquet_file(path)
    return sum(read_group(file, path, i).num_rows for i in range(file.metadata.num_row_groups))


def read_shard_schema(path: str | Path) -> pa.Schema:
    """The Arrow schema of a Parquet shard, or a ShardError when the file is not readable."""
    path = Path(path)
    try:
        return pq.read_schema(path)
    except FileNotFoundError:
        raise ShardError(f"{path}: no such shard") from None
    except (pa.ArrowInvalid, pa.ArrowIOError, OSError) as error:
        raise ShardError(f"{path}: not a readable Parquet file (truncated or corrupt?): {error}") from None


def check_shard(path: str | Path, table: str, version: int | None = None) -> pa.Schema:
    """Check that a shard holds ``table`` at ``version`` (newest by default) with every column
    and type its schema file names; returns the shard's schema."""
    path = Path(path)
    schema = read_shard_schema(path)
    metadata = schema.metadata or {}
    expected = load_schema(table, version)
    name = metadata.get(META_SCHEMA_NAME, b"").decode()
    if name != table:
        raise ShardError(f"{path}: holds table {name or '(none)'!r}, expected {table!r}")
    found_version = int(metadata.get(META_SCHEMA_VERSION, b"0"))
    if found_version != expected.version:
        raise ShardError(
            f"{path}: schema {table!r} version {found_version}, this reader needs version {expected.version}"
        )
    dims = json.loads(metadata.get(META_DIMENSIONS, b"{}"))
    reference = expected.arrow(dims)
    for field in reference:
        if field.name not in schema.names:
            raise ShardError(f"{path}: missing column {field.name!r}")
        actual = schema.field(field.name)
        if not actual.type.equals(field.type):
            raise ShardError(f"{path}: column {field.name!r} has type {actual.type}, expected {field.type}")
    return schema


@dataclass(frozen=True)
class ShardDataset:
    """Checked shards of one table: their files, schema, dimensions and dataset info."""

    files: tuple[Path, ...]
    """Shard files, in order."""
    schema: pa.Schema
    """Their common Arrow schema."""
    table: str
    """Schema name."""
    info: DatasetInfo | None
    """The dataset's ``meta/info.json`` when the files come from a dataset folder."""

    @property
    def dimensions(self) -> dict[str, int]:
        """Bound named dimensions (frames, points, ...)."""
        return dict(json.loads((self.schema.metadata or {}).get(META_DIMENSIONS, b"{}")))

    @property
    def provenance(self) -> Provenance:
        """Provenance stored in the first shard."""
        return Provenance.from_json((self.schema.metadata or {}).get(META_PROVENANCE, b"{}"))

    def shape(self, column: str) -> tuple[int, ...]:
        """Per-row shape of a fixed-size array column."""
        shape = field_shape(self.schema.field(column))
        if shape is None:
            raise KeyError(f"column {column!r} is not a fixed-size array")
        return shape

    def to_pyarrow(self) -> ds.Dataset:
        """A ``pyarrow.dataset`` over the shards (filters, projections, scanners)."""
        scan = ds.ParquetFragmentScanOptions(page_checksum_verification=True)
        parquet = ds.ParquetFileFormat(default_fragment_scan_options=scan)
        return ds.dataset([str(f) for f in self.files], schema=self.schema, format=parquet)

    def to_pandas(self, columns: Sequence[str] | None = None) -> pd.DataFrame:
        """All rows as a DataFrame (fixed-size arrays as flat NumPy arrays per cell)."""
        try:
            table = self.to_pyarrow().to_table(columns=list(columns) if columns else None)
        except READ_ERRORS as error:
            raise self._damaged(error) from None
        return table.to_pandas()

    def _damaged(self, error: Exception) -> ShardError:
        """The shard a dataset-wide read failed on, found by verifying each (pyarrow's scanner
        does not say which file)."""
        for path in self.files:
            try:
                verify_shard(path)
            except ShardError as found:
                return found
        return ShardError(f"{', '.join(map(str, self.files))}: {error}")

    def row_groups(self) -> list[tuple[Path, int, int]]:
        """Every (file, row group index, rows) in order: the units a streaming reader takes."""
        units = []
        for path in self.files:
            metadata = parquet_file(path).metadata
            units += [(path, i, metadata.row_group(i).num_rows) for i in range(metadata.num_row_groups)]
        return units

    def content_hash(self) -> str:
        """sha256 of the rows alone (values and order, not file layout or provenance metadata).

        Two runs with the same inputs and params must give the same hash.
        """
        digest = hashlib.sha256()
        for path in self.files:
            file = parquet_file(path)
            groups = [read_group(file, path, i) for i in range(file.metadata.num_row_groups)]
            table = pa.concat_tables(groups).replace_schema_metadata(None)
            sink = pa.BufferOutputStream()
            with pa.ipc.new_stream(sink, table.schema) as stream:
                for batch in table.combine_chunks().to_batches():
                    stream.write_batch(batch)
            digest.update(sink.getvalue().to_pybytes())
        return digest.hexdigest()

    def iter_arrays(
        self, columns: Sequence[str] | None = None
    ) -> Iterator[dict[str, np.ndarray | list[Any]]]:
        """One dict per row group: fixed-size columns as (rows, *shape) NumPy views, others as lists."""
        names = list(columns) if columns else self.schema.names
        for path in self.files:
            file = parquet_file(path)  # one footer read a shard, not one a row group
            for index in range(file.metadata.num_row_groups):
                yield columns_to_numpy(read_group(file, path, index, names), self.schema)


def columns_to_numpy(table: pa.Table, schema: pa.Schema) -> dict[str, np.ndarray | list[Any]]:
    """Fixed-size array columns as NumPy (rows, *shape); primitive columns as NumPy; others as lists."""
    out: dict[str, np.ndarray | list[Any]] = {}
    for name in table.column_names:
        field = schema.field(name)
        column = table.column(name)
        shape = field_shape(field)
        if shape is not None:
            out[name] = fixed_array(column, shape, field_dtype(field))
        elif (
            pa.types.is_integer(field.type)
            or pa.types.is_floating(field.type)
            or pa.types.is_boolean(field.type)
        ):
            out[name] = column.to_numpy()
        else:
            out[name] = column.to_pylist()
    return out


def open_shards(files: Sequence[str | Path], table: str, version: int | None = None) -> ShardDataset:
    """Check every file and return them as one dataset; all must share one schema."""
    if not files:
        raise ShardError(f"no shard files given for table {table!r}")
    paths = tuple(Path(f) for f in files)
    schemas = [check_shard(p, table, version) for p in paths]
    for path, schema in zip(paths[1:], schemas[1:], strict=True):
        if not schema.equals(schemas[0], check_metadata=False):
            raise ShardError(f"{path}: schema differs from {paths[0]}'s")
    return ShardDataset(files=paths, schema=schemas[0], table=table, info=None)


def open_dataset(
    root: str | Path, split: str | Sequence[str] | None = None, version: int | None = None
) -> ShardDataset:
    """Open a dataset folder (``meta/info.json`` + split folders), one split, several, or all."""
    root = Path(root)
    info = DatasetInfo.read(root)
    names = list(info.splits) if split is None else [split] if isinstance(split, str) else list(split)
    unknown = [s for s in names if s not in info.splits]
    if unknown:
        raise ShardError(f"{root}: no split(s) {unknown}; the dataset has {sorted(info.splits)}")
    files = [root / rel for s in names for rel in info.splits[s].shards]
    missing = [f for f in files if not f.exists()]
    if missing:
        raise ShardError(f"{missing[0]}: listed in {root}/meta/info.json but missing")
    if not files:
        raise ShardError(f"{root}: split(s) {names} hold no shards")
    dataset = open_shards(files, info.table, version)
    return ShardDataset(files=dataset.files, schema=dataset.schema, table=dataset.table, info=info)
