"""Arrow schemas built from the versioned schema files in ``pipeline/schemas/`` (package data).

A schema file (``schemas/<name>.v<version>.json``) lists each field with its type, unit,
shape and meaning. Types are a primitive name (``"float32"``), a fixed-size array
(``{"fixed": "float32", "shape": ["frames", "points", 3]}``, stored flat so that NumPy sees
it without per-row Python; with ``"storage": "bytes"`` stored as one fixed-size binary value
per row, which Parquet writes and reads several times faster for images), a variable list
(``{"list": T}``), a struct (``{"struct": [fields]}``) or another table's row
(``{"table": "oksm"}``). Named dimensions (``frames``, ``points``) are bound when the schema
is built.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

#: Folder of the schema files; ``OKSM_SCHEMAS_DIR`` overrides it.
SCHEMAS_DIR = Path(os.environ.get("OKSM_SCHEMAS_DIR", Path(__file__).resolve().parents[1] / "schemas"))

#: Keys of the Parquet key-value metadata that the store writes.
META_SCHEMA_NAME = b"oksm.schema.name"
META_SCHEMA_VERSION = b"oksm.schema.version"
META_DIMENSIONS = b"oksm.schema.dimensions"
META_PROVENANCE = b"oksm.provenance"

_PRIMITIVES: dict[str, pa.DataType] = {
    "bool": pa.bool_(),
    "int8": pa.int8(),
    "int16": pa.int16(),
    "int32": pa.int32(),
    "int64": pa.int64(),
    "uint8": pa.uint8(),
    "uint16": pa.uint16(),
    "float32": pa.float32(),
    "float64": pa.float64(),
    "string": pa.string(),
    "binary": pa.binary(),
}


class SchemaError(ValueError):
    """A schema file is malformed, or a dimension it needs was not given."""


@dataclass(frozen=True)
class TableSchema:
    """One table's schema as read from its file, before dimensions are bound."""

    name: str
    """Table name, e.g. ``sequence``."""
    version: int
    """Schema version; bumped on any change readers must know about."""
    description: str
    """What one row is."""
    dimensions: Mapping[str, str]
    """Named dimensions this schema uses, with their meaning."""
    fields: tuple[Mapping[str, Any], ...]
    """Field descriptions exactly as in the file."""
    path: Path
    """The schema file."""

    def arrow(self, dims: Mapping[str, int] | None = None) -> pa.Schema:
        """The pyarrow schema with named dimensions bound to ``dims``."""
        dims = dict(dims or {})
        missing = sorted(set(self.dimensions) - set(dims))
        if missing:
            raise SchemaError(f"{self.path}: dimensions {missing} must be given to build {self.name!r}")
        fields = [_field(spec, dims, f"{self.path}:{spec.get('name', '?')}") for spec in self.fields]
        metadata = {
            META_SCHEMA_NAME: self.name.encode(),
            META_SCHEMA_VERSION: str(self.version).encode(),
            META_DIMENSIONS: json.dumps({k: dims[k] for k in sorted(self.dimensions)}).encode(),
        }
        return pa.schema(fields, metadata=metadata)

    @property
    def column_names(self) -> list[str]:
        """Top-level column names, in order."""
        return [str(spec["name"]) for spec in self.fields]


def _shape(spec: Mapping[str, Any], dims: Mapping[str, int], where: str) -> list[int]:
    shape: list[int] = []
    for dim in spec.get("shape", []):
        if isinstance(dim, int):
            shape.append(dim)
        elif isinstance(dim, str) and dim in dims:
            shape.append(int(dims[dim]))
        else:
            raise SchemaError(f"{where}: unknown dimension {dim!r}")
    return shape


def _type(spec: Any, dims: Mapping[str, int], where: str) -> pa.DataType:
    if isinstance(spec, str):
        if spec not in _PRIMITIVES:
            raise SchemaError(f"{where}: unknown type {spec!r} (known: {sorted(_PRIMITIVES)})")
        return _PRIMITIVES[spec]
    if isinstance(spec, Mapping):
        if "fixed" in spec:
            size = math.prod(_shape(spec, dims, where))
            element = _type(spec["fixed"], dims, where)
            if spec.get("storage") == "bytes":
                return pa.binary(size * element.bit_width // 8)
            return pa.list_(element, size)
        if "list" in spec:
            return pa.list_(_type(spec["list"], dims, where))
        if "struct" in spec:
            return pa.struct([_field(f, dims, f"{where}.{f.get('name', '?')}") for f in spec["struct"]])
        if "table" in spec:
            return pa.struct(list(load_schema(str(spec["table"])).arrow(dims)))
    raise SchemaError(f"{where}: cannot read type {spec!r}")


def _field(spec: Mapping[str, Any], dims: Mapping[str, int], where: str) -> pa.Field:
    if "name" not in spec or "type" not in spec:
        raise SchemaError(f"{where}: every field needs 'name' and 'type'")
    metadata = {"description": str(spec.get("description", ""))}
    if spec.get("unit"):
        metadata["unit"] = str(spec["unit"])
    type_spec = spec["type"]
    if isinstance(type_spec, Mapping) and "fixed" in type_spec:
        metadata["shape"] = json.dumps(_shape(type_spec, dims, where))
        metadata["dtype"] = str(type_spec["fixed"])
    return pa.field(
        str(spec["name"]),
        _type(type_spec, dims, where),
        nullable=bool(spec.get("nullable", False)),
        metadata=metadata,
    )


@cache
def load_schema(name: str, version: int | None = None) -> TableSchema:
    """Read ``schemas/<name>.v<version>.json`` (the newest version when none is named)."""
    if version is None:
        candidates = sorted(SCHEMAS_DIR.glob(f"{name}.v*.json"), key=lambda p: int(p.stem.rsplit(".v", 1)[1]))
        if not candidates:
            raise SchemaError(f"{SCHEMAS_DIR}: no schema file for table {name!r}")
        path = candidates[-1]
    else:
        path = SCHEMAS_DIR / f"{name}.v{version}.json"
        if not path.exists():
            raise SchemaError(f"{path}: no such schema file for table {name!r} version {version}")
    try:
        raw = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise SchemaError(f"{path}: not valid JSON: {error}") from error
    for key in ("name", "version", "fields"):
        if key not in raw:
            raise SchemaError(f"{path}: missing key {key!r}")
    if raw["name"] != name:
        raise SchemaError(f"{path}: declares table {raw['name']!r}, expected {name!r}")
    return TableSchema(
        name=str(raw["name"]),
        version=int(raw["version"]),
        description=str(raw.get("description", "")),
        dimensions=dict(raw.get("dimensions", {})),
        fields=tuple(raw["fields"]),
        path=path,
    )


def field_dtype(field: pa.Field) -> np.dtype[Any]:
    """NumPy dtype of a fixed-size array field's elements (list or bytes storage)."""
    if field.metadata and b"dtype" in field.metadata:
        return np.dtype(field.metadata[b"dtype"].decode())
    return np.dtype(field.type.value_type.to_pandas_dtype())


def field_shape(field: pa.Field) -> tuple[int, ...] | None:
    """The documented shape of a fixed-size array field, or None for other fields."""
    if field.metadata and b"shape" in field.metadata:
        return tuple(json.loads(field.metadata[b"shape"]))
    return None
