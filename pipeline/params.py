"""Reading one stage's block of ``params.yaml`` with a clear error when it is missing."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml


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
