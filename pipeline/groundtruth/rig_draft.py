"""A starting ``rig.json`` from a recording: the ArUco dictionary guessed, the marker ids each
camera sees, a placeholder part for each id (the person who stuck them on names the parts)."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pipeline.calibration.aruco import detect_markers
from pipeline.recordings.decode import colour_image
from pipeline.recordings.discovery import match_cameras, order_cameras, probe_topics
from pipeline.recordings.formats import Recording, RecordingError

#: The largest dictionary of each family: ids of every smaller one of the family come out the same.
FAMILIES = ("DICT_4X4_1000", "DICT_5X5_1000", "DICT_6X6_1000", "DICT_7X7_1000", "DICT_ARUCO_ORIGINAL")
SIZES = (50, 100, 250, 1000)


@dataclass(frozen=True)
class RigDraft:
    """What a recording shows of its markers."""

    rig: dict[str, Any]
    """The starting rig.json (it passes the schema; its part names are placeholders)."""
    seen: dict[str, Counter[int]]
    """Camera root -> marker id -> frames it was seen in."""
    frames: int
    """Frames looked at per camera."""


def _dictionary(family: str, largest_id: int) -> str:
    if family == "DICT_ARUCO_ORIGINAL":
        return family
    size = next(size for size in SIZES if largest_id < size)
    return family.removesuffix("1000") + str(size)


def draft_rig(path: str | Path, order: tuple[str, ...] | None = None, frames: int = 20) -> RigDraft:
    """Look at ``frames`` colour images of each camera (every third of the first ones) and
    draft the session's rig.json; a RecordingError when no camera or no marker is found."""
    with Recording(path) as recording:
        cameras = order_cameras(match_cameras(probe_topics(recording)), order, str(path))[:2]
        if not cameras:
            raise RecordingError(path, "no RGB-D camera found (oksm inspect lists the topics)")
        by_topic = {c.image: c.root for c in cameras}
        counts: dict[str, Counter[int]] = {family: Counter() for family in FAMILIES}
        seen: dict[str, dict[str, Counter[int]]] = {f: {c.root: Counter() for c in cameras} for f in FAMILIES}
        taken: Counter[str] = Counter()
        messages: Counter[str] = Counter()
        for message in recording.messages(set(by_topic)):
            messages[message.topic] += 1
            if (messages[message.topic] - 1) % 3 or taken[message.topic] >= frames:
                if all(taken[t] >= frames for t in by_topic):
                    break
                continue
            taken[message.topic] += 1
            image = colour_image(message.data)
            for family in FAMILIES:
                found = list(detect_markers(image, family, refine="none"))
                counts[family].update(found)
                seen[family][by_topic[message.topic]].update(found)
    family = max(FAMILIES, key=lambda f: sum(counts[f].values()))
    ids, looked = sorted(counts[family]), max(taken.values(), default=0)
    if not ids:
        raise RecordingError(path, f"no ArUco marker of {', '.join(FAMILIES)} in {looked} frames a camera")
    rig = {
        "version": 1,
        "dictionary": _dictionary(family, ids[-1]),
        "markers": {str(i): f"part_{i}" for i in ids},
        "base": f"part_{ids[0]}",
        "category": "unknown",
    }
    return RigDraft(rig, seen[family], looked)
