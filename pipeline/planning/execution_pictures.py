"""Picture sequences of executions: numbered PNG frames and one strip of them all."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from PIL import Image

from pipeline.io import atomic_path


def save_sequence(frames: list[NDArray[np.uint8]], folder: str | Path, strip_columns: int = 6) -> list[Path]:
    """``frame_00.png``... and ``strip.png`` (every frame, ``strip_columns`` per row) in ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for k, frame in enumerate(frames):
        path = folder / f"frame_{k:02d}.png"
        with atomic_path(path) as temporary:
            Image.fromarray(frame).save(temporary, format="PNG")
        written.append(path)
    if frames:
        height, width = frames[0].shape[:2]
        rows = -(-len(frames) // strip_columns)
        sheet = np.full((rows * height, min(len(frames), strip_columns) * width, 3), 255, np.uint8)
        for k, frame in enumerate(frames):
            r, c = divmod(k, strip_columns)
            sheet[r * height : (r + 1) * height, c * width : (c + 1) * width] = frame
        small = Image.fromarray(sheet).reduce(2)
        with atomic_path(folder / "strip.png") as temporary:
            small.save(temporary, format="PNG")
        written.append(folder / "strip.png")
    return written
