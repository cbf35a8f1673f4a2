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
    named = {role: _named(folder, rig, role) for role in ("demo", "calibration")}
    recordings = [p for p in find_recordings(folder) if p.name != "rig.json"]
    found = {role: [p for p in recordings if p.name.startswith(role)] for role in ("demo", "calibration")}
    demo = named["demo"] or (found["demo"][0] if len(found["demo"]) == 1 else None)
    if demo is None:
        raise RecordingError(
            folder,
            f"expected one recording named demo*, found {[p.name for p in found['demo']]} (or rig.json demo)",
        )
    calibration = named["calibration"] or (found["calibration"][0] if found["calibration"] else None)
    return Session(folder.name, folder, demo, calibration, rig)


def _named(folder: Path, rig: dict[str, Any], role: str) -> Path | None:
    """The recording ``rig.json`` names for ``role`` (relative to its folder; symlinks followed)."""
    if role not in rig:
        return None
    path = (folder / Path(rig[role]).expanduser()).resolve()
    if not path.exists():
        raise RecordingError(folder / "rig.json", f"{role}: {rig[role]!r} not found ({path})")
    return path
