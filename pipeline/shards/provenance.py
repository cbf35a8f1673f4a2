"""Where a dataset came from: content hashes of its inputs, params, package version, git commit."""

from __future__ import annotations

import hashlib
import json
import subprocess
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import pipeline


def hash_path(path: str | Path) -> str:
    """sha256 of a file, or of a folder's files (relative names and contents, sorted)."""
    path = Path(path)
    digest = hashlib.sha256()
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    if not files:
        raise FileNotFoundError(f"{path}: no such file, or an empty folder")
    for file in files:
        if file != path:
            digest.update(file.relative_to(path).as_posix().encode() + b"\0")
        with file.open("rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                digest.update(block)
    return digest.hexdigest()


def git_commit(cwd: str | Path | None = None) -> str:
    """The current commit (``+dirty`` when the tree has changes), or ``unknown`` outside git."""
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=cwd, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=cwd,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return commit + ("+dirty" if dirty else "")


@dataclass(frozen=True)
class Provenance:
    """What a shard was made from; stored as JSON in each shard's Parquet metadata."""

    inputs: Mapping[str, str] = field(default_factory=dict)
    """Input path -> sha256 of its content."""
    params: Mapping[str, Any] = field(default_factory=dict)
    """The params the producing stage used."""
    package_version: str = pipeline.__version__
    """Version of this package."""
    git_commit: str = "unknown"
    """Commit of the code that wrote the data."""

    @classmethod
    def collect(
        cls, inputs: Iterable[str | Path] = (), params: Mapping[str, Any] | None = None
    ) -> Provenance:
        """Hash ``inputs`` and record the current commit."""
        return cls(
            inputs={str(p): hash_path(p) for p in inputs},
            params=dict(params or {}),
            git_commit=git_commit(),
        )

    def to_json(self) -> str:
        """Canonical JSON (sorted keys) so that equal provenance gives equal bytes."""
        return json.dumps(asdict(self), sort_keys=True, default=str)

    @classmethod
    def from_json(cls, text: str | bytes) -> Provenance:
        """Inverse of ``to_json``."""
        return cls(**json.loads(text))
