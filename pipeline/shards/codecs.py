"""Parquet codecs per column: one codec for a whole table, or a mapping column → codec.

A mapping names the codec of some top-level columns and gives the rest under ``default``,
e.g. ``{"default": "lz4", "rgb": "none"}``: camera images gain little from lz4 for most of
its cost (``benchmarks/ingest.py``), depth and the small columns gain more. Parquet takes
codecs per leaf column path (``intrinsics.list.element``), so a top-level name is expanded
to its leaves here.
"""

from __future__ import annotations

from collections.abc import Mapping

import pyarrow as pa

#: One codec name for every column, or top-level column names (and ``default``) to codecs.
Compression = str | Mapping[str, str]
#: Codecs Parquet offers under pyarrow's names (``none``: stored as they are).
CODECS = ("none", "snappy", "gzip", "brotli", "lz4", "zstd")
#: Codecs that take a compression level.
LEVELLED = ("gzip", "brotli", "zstd")
#: The mapping key of the columns it does not name.
DEFAULT_KEY = "default"


def _check_codec(codec: object, where: str) -> str:
    if not isinstance(codec, str) or codec.lower() not in CODECS:
        raise ValueError(f"{where}: unknown codec {codec!r} (known: {', '.join(CODECS)})")
    return codec.lower()


def _leaf_paths(name: str, data_type: pa.DataType) -> list[str]:
    """Parquet's column paths under a field: lists as ``<name>.list.element`` (pyarrow's
    compliant nested naming), structs by child name."""
    if pa.types.is_struct(data_type):
        return [p for child in data_type for p in _leaf_paths(f"{name}.{child.name}", child.type)]
    if (
        pa.types.is_list(data_type)
        or pa.types.is_large_list(data_type)
        or pa.types.is_fixed_size_list(data_type)
    ):
        return _leaf_paths(f"{name}.list.element", data_type.value_type)
    return [name]


def column_codecs(compression: Compression, schema: pa.Schema) -> dict[str, str]:
    """Each leaf column path of ``schema`` to its codec; ValueError for an unknown codec, a
    name the schema lacks, or a mapping without ``default`` that leaves columns out."""
    if isinstance(compression, str):
        codec = _check_codec(compression, "compression")
        return {path: codec for field in schema for path in _leaf_paths(field.name, field.type)}
    if not isinstance(compression, Mapping):
        raise ValueError(f"compression: expected a codec name or a mapping, got {compression!r}")
    unknown = sorted(set(compression) - {DEFAULT_KEY} - set(schema.names))
    if unknown:
        raise ValueError(f"compression: no column {', '.join(unknown)} (columns: {', '.join(schema.names)})")
    codecs: dict[str, str] = {}
    for field in schema:
        named = compression.get(field.name, compression.get(DEFAULT_KEY))
        if named is None:
            raise ValueError(f"compression: no codec for column {field.name!r} and no {DEFAULT_KEY!r}")
        codec = _check_codec(named, f"compression of {field.name!r}")
        codecs.update((path, codec) for path in _leaf_paths(field.name, field.type))
    return codecs


def column_levels(codecs: Mapping[str, str], level: int | None) -> dict[str, int] | None:
    """``level`` for the columns whose codec takes one (None: each codec's own default)."""
    if level is None:
        return None
    return {path: level for path, codec in codecs.items() if codec in LEVELLED} or None


def describe(compression: Compression) -> str:
    """A short label: ``lz4`` or ``lz4, rgb none``."""
    if isinstance(compression, str):
        return compression
    rest = ", ".join(f"{name} {codec}" for name, codec in compression.items() if name != DEFAULT_KEY)
    default = compression.get(DEFAULT_KEY)
    return ", ".join(part for part in (default, rest) if part)


def parse_compression(text: str) -> Compression:
    """A command line's ``lz4`` or ``lz4,rgb=none`` (a bare codec is the default)."""
    parts = [p.strip() for p in text.split(",") if p.strip()]
    if len(parts) == 1 and "=" not in parts[0]:
        return parts[0]
    mapping = {}
    for part in parts:
        name, _, codec = part.rpartition("=")
        mapping[name or DEFAULT_KEY] = codec
    return mapping
