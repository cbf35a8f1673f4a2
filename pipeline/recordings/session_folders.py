"""Sessions: a folder with a demonstration recording, optionally a calibration recording, and
``rig.json``. The recorder writes them; users put their own beside them; both are read alike.

``rig.json`` holds what the person running the rig knows: the ArUco dictionary and marker
size, which marker is on which part (``markers``: id -> part name), which part is the base,
and the calibration board (``board``), if a calibration recording is present.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pipeline.recordings.formats import RecordingError, find_recordings
from pipeline.recordings.rig_file import read_rig


@dataclass(frozen=True)
class Session:
    """One session folder."""

    name: str
    """Folder name (the recording id)."""
    folder: Path
    """Where it is."""
    demo: Path
    """The demonstration recording."""
    calibration: Path | None
    """The ChArUco calibration recording, if any."""
    rig: dict[str, Any] = field(default_factory=dict)
    """Contents of ``rig.json``."""


def find_sessions(folders: list[str | Path]) -> list[Session]:
    """Every session (a folder holding ``rig.json``) under ``folders``, sorted by name."""
    sessions = []
    for folder in map(Path, folders):
        if not folder.exists():
            raise RecordingError(folder, "recordings folder not found (params ingest.folders)")
        for rig_file in sorted(folder.rglob("rig.json")):
            sessions.append(open_session(rig_file.parent))
    names = [s.name for s in sessions]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise RecordingError(folder, f"several sessions share the names {duplicates}")
    return sorted(sessions, key=lambda s: s.name)


def open_session(folder: Path) -> Session:
    """The session in ``folder``; a clear error if ``rig.json`` or the demonstration is missing."""
    rig = read_rig(folder / "rig.json")
    recordings = [p for p in find_recordings(folder) if p.name != "rig.json"]
    demo = [p for p in recordings if p.name.startswith("demo")]
    calibration = [p for p in recordings if p.name.startswith("calibration")]
    if len(demo) != 1:
        raise RecordingError(folder, f"expected one recording named demo*, found {[p.name for p in demo]}")
    return Session(folder.name, folder, demo[0], calibration[0] if calibration else None, rig)
