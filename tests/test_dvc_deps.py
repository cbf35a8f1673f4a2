"""Every project file a stage imports is covered by that stage's ``deps`` in ``dvc.yaml``.

A stage whose code changes without DVC knowing leaves stale outputs behind in silence; this
follows each stage script's imports inside the project (``pipeline`` and its packages'
``__init__``) and fails on any file that no dep (a file or a folder above it) covers.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path
from typing import Any

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
PACKAGE = "pipeline"


def _module_files(module: str, root: Path) -> list[Path]:
    """The files importing ``module`` runs: each package's ``__init__.py`` on the way, then the module."""
    parts = module.split(".")
    files = []
    for depth in range(1, len(parts) + 1):
        base = root.joinpath(*parts[:depth])
        if (base / "__init__.py").is_file():
            files.append(base / "__init__.py")
        elif base.with_suffix(".py").is_file():
            files.append(base.with_suffix(".py"))
    return files


def _imported_modules(path: Path) -> set[str]:
    """Modules of the project that ``path`` imports (``from a import b``: ``a.b`` when ``b`` is a module)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
    return {name for name in found if name == PACKAGE or name.startswith(PACKAGE + ".")}


def import_closure(script: Path, root: Path = REPO) -> set[Path]:
    """Every project file that running ``script`` imports, ``script`` included (relative to ``root``)."""
    seen: set[Path] = set()
    todo = [script]
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for module in _imported_modules(path):
            todo.extend(file for file in _module_files(module, root) if file not in seen)
    return {path.relative_to(root) for path in seen}


def _interpolate(value: str, params: dict[str, Any]) -> str:
    """``${block.key}`` and ``${block.list[0]}`` replaced from params, as DVC's templating does."""

    def lookup(match: re.Match[str]) -> str:
        current: Any = params
        for key, index in re.findall(r"([^.\[\]]+)|\[(\d+)\]", match.group(1)):
            current = current[int(index)] if index else current[key]
        return str(current)

    return re.sub(r"\$\{([^}]+)\}", lookup, value)


def stage_deps(dvc_yaml: dict[str, Any], params: dict[str, Any]) -> dict[str, tuple[Path, list[Path]]]:
    """Per stage: the script its command runs and its deps, as paths relative to the repository."""
    found = {}
    for name, stage in dvc_yaml["stages"].items():
        script = re.search(r"python\s+(\S+\.py)", stage["cmd"])
        assert script, f"dvc.yaml: stage {name}: command {stage['cmd']!r} runs no Python script"
        deps = [Path(_interpolate(str(dep), params)) for dep in stage.get("deps", [])]
        found[name] = (Path(script.group(1)), deps)
    return found


def uncovered(files: set[Path], deps: list[Path]) -> list[Path]:
    """The files that no dep names, itself or through a folder above it."""
    return sorted(file for file in files if not any(file == dep or dep in file.parents for dep in deps))


def _load() -> dict[str, tuple[Path, list[Path]]]:
    dvc_yaml = yaml.safe_load((REPO / "dvc.yaml").read_text())
    params = yaml.safe_load((REPO / "params.yaml").read_text())
    return stage_deps(dvc_yaml, params)


STAGES = _load()


#: Data files the code reads at run time: a stage that imports the key reads the folder.
READ_BY = {
    Path("pipeline/shards/schema.py"): Path("pipeline/schemas"),
    Path("pipeline/recordings/rig_file.py"): Path("pipeline/schemas"),
}


def used_files(script: Path) -> set[Path]:
    """What running ``script`` reads of the project: its import closure and the data files it loads."""
    closure = import_closure(script)
    return closure | {folder for module, folder in READ_BY.items() if module in closure}


@pytest.mark.parametrize("stage", sorted(STAGES))
def test_every_imported_file_is_a_dep(stage: str) -> None:
    script, deps = STAGES[stage]
    missing = uncovered(used_files(REPO / script), deps)
    assert not missing, f"dvc.yaml: stage {stage} uses files its deps do not cover: {missing}"


def test_a_planted_missing_dep_is_found() -> None:
    script, deps = STAGES["evaluate"]
    closure = import_closure(REPO / script)
    assert Path("pipeline/scoring/comparison.py") in closure
    assert Path("pipeline/__init__.py") in closure  # packages' __init__ run on every import
    trimmed = [dep for dep in deps if dep != Path("pipeline/scoring")]
    assert Path("pipeline/scoring/comparison.py") in uncovered(closure, trimmed)
    assert not uncovered(closure, deps)


def test_interpolation_reads_lists_and_blocks() -> None:
    params = {"a": {"dirs": ["x/y", "z"], "out": "o"}}
    assert _interpolate("${a.dirs[0]}/k", params) == "x/y/k"
    assert _interpolate("${a.out}", params) == "o"
