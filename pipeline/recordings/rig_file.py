"""A session's ``rig.json``, checked against its JSON Schema (``schemas/rig.v1.json``).

Every problem is named by its key (``board.squares_x``), with what is wrong; the checks the
schema cannot state follow: the base is a part some marker is on, a board's markers are
smaller than its squares.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import jsonschema

from pipeline.recordings.formats import RecordingError

SCHEMA = Path(__file__).resolve().parents[1] / "schemas" / "rig.v1.json"


def _key(path: Any) -> str:
    return ".".join(str(part) for part in path) or "(top level)"


def rig_problems(rig: Any) -> list[str]:
    """Every way ``rig`` breaks the rig schema, each naming its key."""
    validator = jsonschema.Draft202012Validator(json.loads(SCHEMA.read_text()))
    problems = [f"{_key(e.absolute_path)}: {e.message}" for e in sorted(validator.iter_errors(rig), key=str)]
    if problems or not isinstance(rig, dict):
        return problems
    parts = set(rig["markers"].values())
    if rig["base"] not in parts:
        problems.append(f"base: {rig['base']!r} carries no marker (markers are on {sorted(parts)})")
    board = rig.get("board")
    if board and board["marker_length"] >= board["square_length"]:
        problems.append("board.marker_length: a marker must be smaller than its square")
    return problems


def read_rig(path: str | Path) -> dict[str, Any]:
    """``rig.json`` at ``path``; a RecordingError naming the file and each bad key."""
    path = Path(path)
    try:
        rig = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise RecordingError(path, f"cannot read the rig description: {error}") from error
    problems = rig_problems(rig)
    if problems:
        raise RecordingError(path, "; ".join(problems) + f" (schema: {SCHEMA.name})")
    return dict(rig)
