"""Reading a stage's block of ``params.yaml``: raw, or checked against its typed definition.

A block's definition is a dataclass (its fields' defaults are the only defaults there are);
``read_block`` validates the block with pydantic before any work and refuses a wrong type, a
negative count, an unknown name or an unknown key in one line that names the file and the key.
"""

from __future__ import annotations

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
            f"{_key(block, tuple(e['loc']))}: {e['msg']} (got {e['input']!r})"
            if e["type"] != "missing"
            else f"{_key(block, tuple(e['loc']))}: missing"
            for e in error.errors()
        ]
        raise SystemExit(f"{path}: " + "; ".join(problems)) from None


def read_block(path: str | Path, block: str, definition: type[T]) -> T:
    """The ``block`` section of a params file, validated as ``definition``."""
    return validate_block(load_params(path, block), definition, block, path)
