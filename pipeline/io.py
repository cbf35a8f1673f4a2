"""Atomic writing: a file or a whole folder built under a temporary name beside it, then renamed."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only if the block succeeds."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(handle)
    temporary = Path(name)
    try:
        yield temporary
        temporary.replace(path)
    finally:
        temporary.unlink(missing_ok=True)


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` so that readers see the old file or the whole new one."""
    with atomic_path(path) as temporary:
        temporary.write_text(text)


def _recover(path: Path) -> None:
    """Undo what a killed ``staged_folder`` left: a staging folder, or the old folder set aside."""
    for left in sorted(path.parent.glob(f".{path.name}.staging-*")):
        if left.name.startswith(f".{path.name}.staging-old") and not path.exists():
            left.rename(path)  # killed between the two renames: the previous output comes back
        else:
            shutil.rmtree(left, ignore_errors=True)


@contextlib.contextmanager
def staged_folder(path: str | Path) -> Iterator[Path]:
    """Yield an empty staging folder beside ``path``; when the block succeeds it replaces
    ``path`` whole, else it is removed and ``path`` stays as it was. A staging folder a killed
    run left behind is removed (or, if the swap itself was cut short, the old folder restored)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _recover(path)
    staging = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.staging-new-"))
    try:
        yield staging
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    old = path.parent / f".{path.name}.staging-old-{os.getpid()}"
    if path.exists():
        path.rename(old)
    staging.rename(path)
    shutil.rmtree(old, ignore_errors=True)
