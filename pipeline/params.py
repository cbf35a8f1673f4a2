"""Reading a stage's block of ``params.yaml``: raw, or checked against its typed definition.

A block's definition is a dataclass (its fields' defaults are the only defaults there are);
``read_block`` validates the block with pydantic before any work and refuses a wrong type, a
negative count, an unknown name or an unknown key in one line that names the file and the key.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, TypeVar

import pydantic
import yaml

T = TypeVar("T")


def load_params(path: str | Path, block: str) -> dict[str, Any]:
    """The ``block`` section of a params file."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except FileNotFoundError:
        raise SystemExit(f"{path}: params file not found") from None
    except yaml.YAMLError as error:
        raise SystemExit(f"{path}: not valid YAML: {error}") from None
    if block not in data or not isinstance(data[block], dict):
        raise SystemExit(f"{path}: no params block {block!r}")
    return dict(data[block])


def realdata_root(path: str | Path = "params.yaml") -> Path:
    """The real-data folder a params file names (its top-level ``realdata``): every path into
    the real data in the other blocks is relative to it."""
    path = Path(path)
    try:
        value = (yaml.safe_load(path.read_text()) or {}).get("realdata")
    except FileNotFoundError:
        raise SystemExit(f"{path}: params file not found") from None
    if not isinstance(value, str) or not value:
        raise SystemExit(f"{path}: realdata: missing (the folder of the real data)")
    return Path(value)


def _key(block: str, location: tuple[str | int, ...]) -> str:
    key = block
    for part in location:
        key += f"[{part}]" if isinstance(part, int) else f".{part}"
    return key


def validate_block(
    raw: dict[str, Any], definition: type[T], block: str, path: str | Path = "params.yaml"
) -> T:
    """``raw`` as a ``definition``; a bad value: SystemExit naming ``path``, the key and what is wrong."""
    try:
        return pydantic.TypeAdapter(definition).validate_python(raw)
    except pydantic.ValidationError as error:
        problems = [
            f"{_key(block, tuple(e['loc']))}: missing"
            if e["type"] == "missing"
            else f"{_key(block, tuple(e['loc']))}: {e['msg']}"
            + (f" (got {e['input']!r})" if e["loc"] else "")
            for e in error.errors()
        ]
        raise SystemExit(f"{path}: " + "; ".join(problems)) from None


def read_block(path: str | Path, block: str, definition: type[T]) -> T:
    """The ``block`` section of a params file, validated as ``definition``."""
    return validate_block(load_params(path, block), definition, block, path)


def default_of(definition: type, name: str) -> Any:
    """The default of field ``name`` of a typed block ``definition`` (for a command's options)."""
    found = {f.name: f for f in dataclasses.fields(definition)}
    if name not in found or found[name].default is dataclasses.MISSING:
        raise KeyError(f"{definition.__name__}.{name} has no plain default")
    return found[name].default
