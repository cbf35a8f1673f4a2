"""Data flows one way: each room of ``pipeline/`` imports only rooms below it in ``LAYERS``
(raw logs -> frames -> ground truth and renders -> shards -> models -> metrics)."""

from __future__ import annotations

import ast
from pathlib import Path

from tests.conftest import REPO

#: Lowest first; the top-level modules (io, params, splits, ...) sit under every room.
LAYERS = (
    "workers",
    "shards",
    "oksm",
    "geometry",
    "clouds",
    "scoring",
    "fitting",
    "recordings",
    "calibration",
    "groundtruth",
    "sim",
    "simrig",
    "networks",
    "refinement",
    "training",
    "evaluation",
    "planning",
)
BASE = ("io", "kernels", "params", "splits", "stage", "vulkan")


def room_imports(root: Path) -> dict[str, set[str]]:
    """Room -> the other rooms and top-level modules of ``pipeline`` its modules import."""
    found: dict[str, set[str]] = {}
    for path in root.rglob("*.py"):
        if len(path.relative_to(root).parts) < 2:
            continue
        room = path.relative_to(root).parts[0]
        for node in ast.walk(ast.parse(path.read_text())):
            names = [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            names += [a.name for a in node.names] if isinstance(node, ast.Import) else []
            for name in names:
                parts = name.split(".")
                if parts[0] == "pipeline" and len(parts) > 1 and parts[1] != room:
                    found.setdefault(room, set()).add(parts[1])
    return found


def upward(imports: dict[str, set[str]]) -> list[str]:
    """Imports of a room above the importer (or of one LAYERS does not place)."""
    rank = {room: i for i, room in enumerate(LAYERS)}
    wrong = []
    for room, used in sorted(imports.items()):
        for other in sorted(used):
            if other in BASE:
                continue
            if room not in rank or other not in rank or rank[other] > rank[room]:
                wrong.append(f"{room} imports {other}")
    return wrong


def test_no_room_imports_one_above_it() -> None:
    imports = room_imports(REPO / "pipeline")
    assert set(imports) <= set(LAYERS)
    assert upward(imports) == []


def test_an_upward_import_is_found() -> None:
    assert upward({"shards": {"networks", "io"}, "training": {"networks"}}) == ["shards imports networks"]
    assert upward({"newroom": {"io"}, "sim": {"newroom"}}) == ["sim imports newroom"]
