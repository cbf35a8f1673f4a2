"""How far each sample's estimated front (``front_yaw``, the object frame's x) is from the true one.

The truth is the face the doors and drawers are on, a convention of each source: the
procedural builder's objects face world +X, PartNet-Mobility's face -X in SAPIEN's frame
(``sim.partnet``). The frame of a lid (boxes, laptops) follows the lid rather than a face
(``geometry.front``: a lid's hinge comes out along y), so those categories are left out;
recordings have no world front and are left out too. ``frame_axes`` cannot show a quarter
turn of the front (the true axes still lie along the turned frame's axes); this can.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pipeline.geometry.transforms import gravity_frame
from pipeline.scoring.summary import mean_ci, proportion_ci

#: World direction the front faces, per sample source.
WORLD_FRONT = {"procedural": (1.0, 0.0, 0.0), "partnet": (-1.0, 0.0, 0.0)}
#: Categories whose frame follows a lid, not a face: their front is not scored.
LID_CATEGORIES = frozenset({"box", "laptop"})
#: A front further off than this (degrees) counts as wrong; at 45-135° it is a quarter turn off.
OFF_DEG = 20.0


@dataclass(frozen=True)
class FrontError:
    """One sample's estimated front against the true one."""

    sample_id: str
    category: str
    error_deg: float
    """Angle in [0, 180] between the two yaws; NaN where the clouds told no front."""


def true_front_yaw(source: str, world_from_camera: ArrayLike) -> float | None:
    """Yaw (radians) of the source's world front in the sample's gravity frame (the frame
    ``front_yaw`` is measured in); None for a source without one."""
    if source not in WORLD_FRONT:
        return None
    pose = np.asarray(world_from_camera, np.float64).reshape(4, 4)
    front = gravity_frame(pose) @ (pose[:3, :3].T @ np.asarray(WORLD_FRONT[source]))
    return math.atan2(float(front[1]), float(front[0]))


def front_error(row: dict[str, Any]) -> FrontError | None:
    """``FrontError`` of a row (``sample_id``, ``category``, ``source``, ``camera_pose``,
    ``front_yaw``); None where it is not scored (a lid, a source without a front)."""
    truth = true_front_yaw(row["source"], row["camera_pose"])
    if truth is None or row["category"] in LID_CATEGORIES:
        return None
    yaw = math.nan if row["front_yaw"] is None else float(row["front_yaw"])
    error = abs(math.remainder(yaw - truth, 2 * math.pi))  # NaN where the clouds told no front
    return FrontError(str(row["sample_id"]), str(row["category"]), math.degrees(error))


def front_errors(rows: Iterable[dict[str, Any]]) -> Iterator[FrontError]:
    """``front_error`` of each row that is scored."""
    for row in rows:
        found = front_error(row)
        if found is not None:
            yield found


def _block(errors: list[FrontError]) -> dict[str, Any]:
    told = [e.error_deg for e in errors if not math.isnan(e.error_deg)]
    return {
        "samples": len(errors),
        "error_deg": mean_ci(told),
        "median_deg": float(np.median(told)) if told else None,
        "off_share": proportion_ci([math.isnan(e) or e > OFF_DEG for e in (x.error_deg for x in errors)]),
        "quarter_turns": sum(45.0 <= e <= 135.0 for e in told),
        "half_turns": sum(e > 135.0 for e in told),
        "untold": len(errors) - len(told),
    }


def summarize_fronts(errors: Iterable[FrontError]) -> dict[str, Any]:
    """``overall`` and ``per_category``: samples, mean error with its 95 % CI, median, the share
    off by more than ``OFF_DEG`` (Wilson CI; a front not told counts as off), quarter and half
    turns, fronts not told."""
    errors = list(errors)
    by_category: dict[str, list[FrontError]] = defaultdict(list)
    for error in errors:
        by_category[error.category].append(error)
    return {"overall": _block(errors), "per_category": {c: _block(e) for c, e in sorted(by_category.items())}}
