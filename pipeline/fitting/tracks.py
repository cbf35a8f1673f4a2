"""Plain-text articulation tracks as recorded by Sturm's ``articulation`` ROS stack (TUM).

Each line is ``x y z`` (a point, metres), ``x y z qx qy qz qw`` (a pose) or
``x y z qx qy qz qw w h`` (a pose with the tracked plane's size). Folders named after a
mechanism carry its joint class; ``LABELLED_FOLDERS`` lists those.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from pipeline.fitting.result import ModelName
from pipeline.geometry import make_transform

Array = NDArray[np.float64]

#: Folder (relative to the dataset root) -> the joint class its name states.
LABELLED_FOLDERS: dict[str, ModelName] = {
    "mechanisms_iros_2010/left_door": "revolute",
    "mechanisms_iros_2010/right_door": "revolute",
    "mechanisms_iros_2010/dishwasher": "revolute",
    "mechanisms_iros_2010/drawer": "prismatic",
    "second_set/dishwasher": "revolute",
    "second_set/sliding_cabinet": "prismatic",
    "drawer_one": "prismatic",
    "microwave": "revolute",
}

#: Single files whose name states the class.
LABELLED_FILES: dict[str, ModelName] = {
    "articulation_models_data/door.txt": "revolute",
    "articulation_models_data/drawer.txt": "prismatic",
}


class TrackFileError(ValueError):
    """A track file cannot be read; the message names the file and line."""


def read_track(path: str | Path) -> Array:
    """A track file as points (N, 3) or poses (N, 4, 4), whichever its columns hold."""
    path = Path(path)
    rows: list[list[float]] = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            rows.append([float(v) for v in line.split()])
        except ValueError:
            raise TrackFileError(f"{path}:{number}: not a row of numbers: {line[:60]!r}") from None
        if len(rows[-1]) != len(rows[0]):
            raise TrackFileError(f"{path}:{number}: {len(rows[-1])} columns, expected {len(rows[0])}")
    if not rows:
        raise TrackFileError(f"{path}: no data rows")
    data = np.asarray(rows)
    if data.shape[1] == 3:
        return data
    if data.shape[1] in (7, 9):
        return make_transform(Rotation.from_quat(data[:, 3:7]), data[:, :3])
    raise TrackFileError(f"{path}: {data.shape[1]} columns; expected 3 (x y z), 7 or 9 (pose)")


def labelled_tracks(root: str | Path) -> list[tuple[Path, ModelName]]:
    """Every labelled track under the dataset ``root`` with its joint class, sorted by path."""
    root = Path(root)
    found: list[tuple[Path, ModelName]] = []
    for folder, label in LABELLED_FOLDERS.items():
        found += [(path, label) for path in sorted((root / folder).glob("*.log"))]
    found += [(root / name, label) for name, label in LABELLED_FILES.items() if (root / name).exists()]
    return found
