"""Running statistics of a dataset's columns, stored beside the data (``meta/stats.json``).

Fixed-size float arrays (list storage) get per-component mean / std / min / max over their last axis (so
``points`` gives per-x/y/z figures, what a model's normaliser needs); integer and string
scalars get value counts.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np
import pyarrow as pa

from pipeline.shards.schema import field_dtype, field_shape
from pipeline.shards.table import fixed_array

#: Value counts are kept only for columns with at most this many distinct values.
MAX_DISTINCT = 64


class _Moments:
    def __init__(self, width: int) -> None:
        self.count = 0
        self.total = np.zeros(width)
        self.squares = np.zeros(width)
        self.low = np.full(width, np.inf)
        self.high = np.full(width, -np.inf)

    def add(self, values: np.ndarray) -> None:
        if not np.isfinite(values).all():
            values = values[np.isfinite(values).all(axis=1)]
            if not len(values):
                return
        self.count += len(values)
        self.low = np.minimum(self.low, values.min(axis=0))
        self.high = np.maximum(self.high, values.max(axis=0))
        wide = values.astype(np.float64)
        self.total += wide.sum(axis=0)
        wide *= wide
        self.squares += wide.sum(axis=0)

    def result(self) -> dict[str, Any]:
        if self.count == 0:
            return {"count": 0}
        mean = self.total / self.count
        std = np.sqrt(np.maximum(self.squares / self.count - mean**2, 0.0))
        return {
            "count": self.count,
            "mean": mean.tolist(),
            "std": std.tolist(),
            "min": self.low.tolist(),
            "max": self.high.tolist(),
        }


class ColumnStats:
    """Accumulates statistics of every suitable column of the tables it is given."""

    def __init__(self, schema: pa.Schema) -> None:
        self._moments: dict[str, _Moments] = {}
        self._shapes: dict[str, tuple[int, ...]] = {}
        self._dtypes: dict[str, np.dtype[Any]] = {}
        self._counts: dict[str, Counter[Any]] = {}
        for field in schema:
            shape = field_shape(field)
            # Images (bytes storage) get no per-column moments: per-pixel-column figures mean nothing.
            if (
                shape is not None
                and field_dtype(field).kind == "f"
                and pa.types.is_fixed_size_list(field.type)
            ):
                self._shapes[field.name] = shape
                self._dtypes[field.name] = field_dtype(field)
                self._moments[field.name] = _Moments(shape[-1])
            elif pa.types.is_integer(field.type) or pa.types.is_string(field.type):
                self._counts[field.name] = Counter()

    def add(self, table: pa.Table) -> None:
        """Fold a table's rows into the statistics."""
        for name, moments in self._moments.items():
            values = fixed_array(table.column(name), self._shapes[name], self._dtypes[name])
            moments.add(values.reshape(-1, self._shapes[name][-1]))
        for name, counter in self._counts.items():
            if len(counter) <= MAX_DISTINCT:  # past that, counts stop (ids, free text)
                counter.update(table.column(name).to_pylist())

    def result(self) -> dict[str, Any]:
        """The statistics as plain JSON-ready values."""
        out: dict[str, Any] = {name: m.result() for name, m in self._moments.items()}
        for name, counter in self._counts.items():
            if len(counter) <= MAX_DISTINCT:
                out[name] = {"value_counts": {str(k): v for k, v in sorted(counter.items(), key=str)}}
        return out
