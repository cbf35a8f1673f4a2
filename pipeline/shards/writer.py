"""Writing Parquet shards: zstd, row groups sized for streaming, rolled at a target size.

Row groups are encoded and written behind the caller (one in flight, so memory stays bounded):
Parquet's encoding and compression drop the GIL, so producing the next rows overlaps them.

Every shard is written under a temporary name and renamed when complete, so a crash never
leaves a file that reads as a valid shard. A dataset is written into a staging folder beside
its destination and swapped in only when every split is closed: a failed run leaves the
previous dataset as it was, and the shards it finished in the staging folder.
"""

from __future__ import annotations

import json
import logging
import shutil
from collections import Counter
from collections.abc import Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from functools import partial
from pathlib import Path
from types import TracebackType
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from pipeline.shards.codecs import Compression, column_codecs, column_levels
from pipeline.shards.dataset_card import dataset_card
from pipeline.shards.info import CARD_PATH, SHARD_TEMPLATE, STATS_PATH, DatasetInfo, SplitInfo
from pipeline.shards.provenance import Provenance
from pipeline.shards.schema import META_PROVENANCE, field_shape, load_schema
from pipeline.shards.stats import ColumnStats
from pipeline.shards.table import rows_to_table

log = logging.getLogger(__name__)

#: Default compression of shards (one codec, or per column: ``pipeline.shards.codecs``); the
#: benchmark compares against bare pyarrow with the same.
COMPRESSION: Compression = "zstd"
#: Scalar columns whose min/max statistics are written, so that filters can skip row groups.
INDEXED_COLUMNS = ("sample_id", "object_id", "category", "split", "recording_id", "frame_index")


class ShardWriter:
    """Appends rows to numbered shards in one folder, rolling past ``target_shard_bytes``."""

    def __init__(
        self,
        root: str | Path,
        split: str,
        schema: pa.Schema,
        provenance: Provenance,
        *,
        target_shard_bytes: int = 256 << 20,
        row_group_rows: int = 64,
        compression: Compression = COMPRESSION,
        compression_level: int | None = 3,
    ) -> None:
        self.root = Path(root)
        self.split = split
        self.schema = schema.with_metadata(
            {**(schema.metadata or {}), META_PROVENANCE: provenance.to_json().encode()}
        )
        self.target_shard_bytes = target_shard_bytes
        self.row_group_rows = row_group_rows
        self.codecs = column_codecs(compression, schema)  # checked here, before any row
        self.levels = column_levels(self.codecs, compression_level)
        self.shards: list[Path] = []
        self.rows = 0
        self._queued = 0  # rows handed to the write thread (``rows`` counts those written)
        self.per_category: Counter[str] = Counter()
        self.stats = ColumnStats(schema)
        self._buffer: list[pa.Table] = []
        self._buffered = 0
        self._writer: pq.ParquetWriter | None = None
        self._temporary: Path | None = None
        self._stats_pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="shard-stats")
        self._write_pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="shard-write")
        self._in_flight: Future[None] | None = None

    def write_rows(self, rows: Sequence[Mapping[str, Any]], *, borrow: bool = False) -> None:
        """Append rows given as dicts (NumPy arrays for the fixed-size fields); ``borrow``: see
        ``rows_to_table``."""
        if rows:
            first = self._queued + self._buffered
            self.write_table(rows_to_table(rows, self.schema, first_row=first, borrow=borrow))

    def write_table(self, table: pa.Table) -> None:
        """Append an Arrow table that has this writer's schema."""
        table = table.replace_schema_metadata(self.schema.metadata)
        if not table.schema.equals(self.schema, check_metadata=False):
            raise ValueError(f"table schema differs from the {self.split!r} writer's schema")
        self._buffer.append(table)
        self._buffered += table.num_rows
        while self._buffered >= self.row_group_rows:
            self._flush(self.row_group_rows)

    def _flush(self, rows: int) -> None:
        table = pa.concat_tables(self._buffer)  # zero-copy: slices share the buffers
        group, rest = table.slice(0, rows), table.slice(rows)
        self._buffer, self._buffered = ([rest] if rest.num_rows else []), rest.num_rows
        self._wait()
        self._queued += group.num_rows
        self._in_flight = self._write_pool.submit(self._write_group, group)

    def _wait(self) -> None:
        """Finish the row group in flight (raising what writing it raised)."""
        if self._in_flight is not None:
            in_flight, self._in_flight = self._in_flight, None
            in_flight.result()

    def _write_group(self, group: pa.Table) -> None:
        if self._writer is None:
            self._open()
        assert self._writer is not None and self._temporary is not None
        # Statistics of this row group in a thread while Parquet encodes it (both drop the GIL).
        pending = self._stats_pool.submit(self.stats.add, group)
        self._writer.write_table(group, row_group_size=group.num_rows)
        pending.result()
        self.rows += group.num_rows
        if "category" in group.column_names:
            self.per_category.update(group.column("category").to_pylist())
        if self._temporary.stat().st_size >= self.target_shard_bytes:
            self._finish_shard()

    def _open(self) -> None:
        final = self.root / SHARD_TEMPLATE.format(split=self.split, index=len(self.shards))
        final.parent.mkdir(parents=True, exist_ok=True)
        self._temporary = final.with_name(f".{final.name}.tmp")
        indexed = [name for name in INDEXED_COLUMNS if name in self.schema.names]
        self._writer = pq.ParquetWriter(
            self._temporary,
            self.schema,
            compression=self.codecs,
            compression_level=self.levels,
            write_statistics=indexed or False,
            write_page_checksum=True,  # a CRC per page, verified by every read (reader.parquet_file)
            # Dictionaries only where values repeat (strings); on arrays they cost time for nothing.
            use_dictionary=[f.name for f in self.schema if pa.types.is_string(f.type)] or False,
        )

    def _finish_shard(self) -> None:
        assert self._writer is not None and self._temporary is not None
        self._writer.close()
        final = self._temporary.with_name(self._temporary.name[1:].removesuffix(".tmp"))
        self._temporary.replace(final)
        self.shards.append(final)
        log.info("wrote %s", final)
        self._writer, self._temporary = None, None

    def close(self) -> list[Path]:
        """Write what is buffered and finish the last shard; returns every shard written."""
        if self._buffered:
            self._flush(self._buffered)
        self._wait()
        if self._writer is not None:
            self._finish_shard()
        self._shutdown()
        return self.shards

    def _shutdown(self) -> None:
        self._write_pool.shutdown()
        self._stats_pool.shutdown()

    def abort(self) -> None:
        """Drop the shard in progress (its temporary file); finished shards stay."""
        try:
            self._wait()
        except (OSError, ValueError, RuntimeError, pa.ArrowException) as error:
            # The caller's error is the one that propagates; this one is only its echo.
            log.warning("row group in flight failed while aborting: %s", error)
        if self._writer is not None:
            self._writer.close()
        if self._temporary is not None:
            self._temporary.unlink(missing_ok=True)
        self._writer, self._temporary, self._buffer, self._buffered = None, None, [], 0
        self._shutdown()

    def info(self) -> SplitInfo:
        """Counts and files of what was written."""
        return SplitInfo(
            samples=self.rows,
            shards=[p.relative_to(self.root).as_posix() for p in self.shards],
            bytes=sum(p.stat().st_size for p in self.shards),
            per_category=dict(sorted(self.per_category.items())),
        )


class DatasetWriter:
    """Writes a dataset folder (splits of shards + ``meta/``) atomically as a whole.

    Use as a context manager: on success the staged folder replaces ``root``; on an error
    ``root`` is untouched and the staged folder keeps the shards finished so far.
    """

    def __init__(
        self,
        root: str | Path,
        table: str,
        dimensions: Mapping[str, int],
        provenance: Provenance,
        *,
        target_shard_bytes: int = 256 << 20,
        row_group_rows: int = 64,
        compression: Compression = COMPRESSION,
        compression_level: int | None = 3,
    ) -> None:
        self.root = Path(root)
        self.table_schema = load_schema(table)
        self.schema = self.table_schema.arrow(dimensions)
        self.dimensions = dict(dimensions)
        self.provenance = provenance
        self.staging = self.root.with_name(f".{self.root.name}.staging")
        self._new_split = partial(
            ShardWriter,
            target_shard_bytes=target_shard_bytes,
            row_group_rows=row_group_rows,
            compression=compression,
            compression_level=compression_level,
        )
        self.splits: dict[str, ShardWriter] = {}
        self.objects: dict[str, dict[str, str]] = {}
        """Objects split by object, for ``meta/info.json`` and the card (``DatasetInfo.objects``)."""
        self.object_split_rule = ""
        """How they were split (``DatasetInfo.object_split_rule``)."""
        self.salvaged: dict[str, dict[str, Any]] = {}
        """Split -> what its damaged source kept and lost (``DatasetInfo.salvaged``)."""

    def __enter__(self) -> DatasetWriter:
        shutil.rmtree(self.staging, ignore_errors=True)
        self.staging.mkdir(parents=True)
        return self

    def split(self, name: str) -> ShardWriter:
        """The writer of split ``name`` (created on first use)."""
        if name not in self.splits:
            self.splits[name] = self._new_split(self.staging, name, self.schema, self.provenance)
        return self.splits[name]

    def write_rows(self, split: str, rows: Sequence[Mapping[str, Any]], *, borrow: bool = False) -> None:
        """Append rows to a split (``borrow``: see ``rows_to_table``)."""
        self.split(split).write_rows(rows, borrow=borrow)

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if error is not None:
            for writer in self.splits.values():
                writer.abort()
            log.error("dataset %s not written; finished shards kept in %s", self.root, self.staging)
            return
        for writer in self.splits.values():
            writer.close()
        shapes = {f.name: list(field_shape(f) or ()) for f in self.schema if field_shape(f) is not None}
        info = DatasetInfo(
            table=self.table_schema.name,
            schema_version=self.table_schema.version,
            dimensions=self.dimensions,
            shapes=shapes,
            splits={name: writer.info() for name, writer in sorted(self.splits.items())},
            provenance=json.loads(self.provenance.to_json()),
            objects=self.objects,
            object_split_rule=self.object_split_rule,
            salvaged=self.salvaged,
        )
        info.write(self.staging)
        (self.staging / CARD_PATH).write_text(dataset_card(info, self.table_schema))
        stats = {name: writer.stats.result() for name, writer in sorted(self.splits.items())}
        (self.staging / STATS_PATH).write_text(json.dumps(stats, indent=2) + "\n")
        old = self.root.with_name(f".{self.root.name}.old")
        shutil.rmtree(old, ignore_errors=True)
        if self.root.exists():
            self.root.replace(old)
        self.staging.replace(self.root)
        shutil.rmtree(old, ignore_errors=True)
