"""A PyTorch ``IterableDataset`` that streams shards one row group at a time.

Memory stays bounded by one row group per worker whatever the dataset's size, plus what
``cache_bytes`` allows to be kept: decoded row groups held after their first read, so that
later passes (epochs) skip the Parquet decode, most of a small split's loading time. Row
groups are dealt round-robin to training ranks (``rank`` of ``world``), then to DataLoader
workers; with ``shuffle`` their order (and the rows within each) is permuted per epoch from
``seed``, the same with or without the cache. ``derive`` turns each row group, once it is
decoded, into the columns batches are taken from (work a transform would redo on every
pass), and the cache keeps those.
Ranks stop at the same batch count, the fewest any rank has (``common_batches``); ``rank``
None streams all ranks' batches side by side.
Fixed-size columns arrive as tensors shaped by the schema (``points``: frames x points x 3),
other columns as Python values.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq
import torch
from torch.utils.data import IterableDataset, get_worker_info

from pipeline.shards.reader import ShardDataset, columns_to_numpy, open_dataset, parquet_file, read_group

Sample = dict[str, Any]


class ShardStream(IterableDataset[Sample]):
    """Samples (or ready-made batches, with ``batch_size``) streamed from a dataset folder."""

    def __init__(
        self,
        root: str | Path | ShardDataset,
        split: str | Sequence[str] | None = None,
        *,
        columns: Sequence[str] | None = None,
        batch_size: int | None = None,
        shuffle: bool = False,
        seed: int = 0,
        transform: Callable[[Sample], Sample] | None = None,
        derive: Callable[[Sample], Sample] | None = None,
        cache_bytes: int = 0,
        rank: int | None = 0,
        world: int = 1,
    ) -> None:
        super().__init__()
        self.dataset = root if isinstance(root, ShardDataset) else open_dataset(root, split)
        self.columns = list(columns) if columns else self.dataset.schema.names
        self.batch_size = batch_size
        self.shuffle = shuffle
        self.seed = seed
        self.transform = transform
        self.derive = derive  # applied to each row group as decoded: what the cache keeps
        self.epoch = 0
        self.cache_bytes = cache_bytes
        self.rank, self.world = rank, world
        self._units = self.dataset.row_groups()
        # Decoded row groups by (file, index), kept in the process that iterates (with workers:
        # persistent ones). Their tensors are copied out, never handed over, so they stay intact;
        # Python values (the OKSM dicts) are shared, and transforms must not change them.
        self._cache: dict[tuple[Path, int], dict[str, Any]] = {}
        self._cached = 0

    def __len__(self) -> int:
        if self.world > 1:
            return self.common_batches()
        rows = sum(rows for _, _, rows in self._units)
        return rows if self.batch_size is None else -(-rows // self.batch_size)

    def common_batches(self) -> int:
        """Batches (samples without ``batch_size``) every rank has this epoch: the fewest of any."""
        size = self.batch_size or 1
        return min(sum(-(-rows // size) for *_, rows in self._units_of(rank)) for rank in range(self.world))

    def set_epoch(self, epoch: int) -> None:
        """Change the shuffle of the next pass."""
        self.epoch = epoch

    def _units_of(self, rank: int) -> list[tuple[Path, int, int]]:
        """Rank ``rank``'s row groups this epoch, in reading order."""
        units = list(self._units)
        rng = np.random.default_rng((self.seed, self.epoch))
        if self.shuffle:
            units = [units[i] for i in rng.permutation(len(units))]
        return units[rank :: self.world]

    def _my_units(self, rank: int) -> list[tuple[Path, int, int]]:
        units = self._units_of(rank)
        worker = get_worker_info()
        if worker is not None:
            units = units[worker.id :: worker.num_workers]
        return units

    def _read(self, files: dict[Path, pq.ParquetFile], path: Path, index: int) -> tuple[dict[str, Any], bool]:
        """Row group ``index`` of ``path`` as tensors and lists, and whether it is the cache's."""
        cached = self._cache.get((path, index))
        if cached is not None:
            return cached, True
        if path not in files:
            files.clear()  # keep one file open at a time
            files[path] = parquet_file(path)
        group = read_group(files[path], path, index, self.columns)
        arrays = columns_to_numpy(group, self.dataset.schema)
        # Arrow's buffers are read-only; one copy per row group lets transforms work in place.
        tensors = {
            k: torch.from_numpy(np.array(v)) if isinstance(v, np.ndarray) else v for k, v in arrays.items()
        }
        if self.derive is not None:
            tensors = self.derive(tensors)
        size = sum(v.nbytes for v in tensors.values() if isinstance(v, torch.Tensor))
        if self._cached + size > self.cache_bytes:
            return tensors, False
        self._cache[(path, index)], self._cached = tensors, self._cached + size
        return tensors, True

    def __iter__(self) -> Iterator[Sample]:
        if self.world == 1:
            yield from self._rank_stream(0)
            return
        if self.rank is not None:
            found: Iterator[Any] = self._rank_stream(self.rank)
        else:  # every rank's batch of a step, side by side
            found = map(_side_by_side, zip(*(self._rank_stream(r) for r in range(self.world)), strict=False))
        yield from itertools.islice(found, self.common_batches())

    def _rank_stream(self, rank: int) -> Iterator[Sample]:
        files: dict[Path, pq.ParquetFile] = {}
        rng = np.random.default_rng((self.seed, self.epoch, 1))
        for path, index, rows_in_group in self._my_units(rank):
            tensors, shared = self._read(files, path, index)
            order = rng.permutation(rows_in_group) if self.shuffle else np.arange(rows_in_group)
            if self.batch_size is None:
                for row in order:
                    sample = {
                        k: v[row].clone() if shared and isinstance(v, torch.Tensor) else v[row]
                        for k, v in tensors.items()
                    }
                    yield self.transform(sample) if self.transform else sample
            else:
                for start in range(0, len(order), self.batch_size):
                    rows = order[start : start + self.batch_size]
                    contiguous = not shared and bool(np.all(np.diff(rows) == 1))
                    batch = {k: _take(v, rows, contiguous) for k, v in tensors.items()}
                    yield self.transform(batch) if self.transform else batch


def _take(values: torch.Tensor | list[Any], rows: np.ndarray, contiguous: bool) -> torch.Tensor | list[Any]:
    if isinstance(values, torch.Tensor):
        return values[int(rows[0]) : int(rows[-1]) + 1] if contiguous else values[torch.from_numpy(rows)]
    return [values[i] for i in rows]


def _side_by_side(parts: Sequence[Any]) -> Any:
    """The ranks' batches of one step as one: tensors concatenated, lists joined, in rank order."""
    first = parts[0]
    if isinstance(first, torch.Tensor):
        return torch.cat(list(parts))
    if isinstance(first, list):
        return [value for part in parts for value in part]
    if isinstance(first, dict):
        return {key: _side_by_side([part[key] for part in parts]) for key in first}
    if dataclasses.is_dataclass(first) and not isinstance(first, type):
        fields = {
            f.name: _side_by_side([getattr(part, f.name) for part in parts])
            for f in dataclasses.fields(first)
        }
        return type(first)(**fields)
    if first is None:
        return None
    raise TypeError(f"cannot put batches of {type(first).__name__} side by side")
