"""How far each sample's estimated front (``front_yaw``, the object frame's x) is from the true one.

The truth is the face of an operated part: the way the hand pulls it at the closed pose
(``Contact.normal``: across a door, along a drawer), made horizontal and put on the nearest
of the world's four horizontal axes (procedural and PartNet-Mobility objects stand square to
them). A part pulled mostly upward (a lid) has no face; a sample whose parts have none
(boxes, laptops: their frame follows the lid, ``geometry.front``) is not scored, nor are the
recordings (no world model). Where the parts are on two faces (a table with drawers on both
sides), the nearer one counts. ``frame_axes`` cannot show a quarter turn of the front (the
true axes still lie along the turned frame's axes); this can.
"""

from __future__ import annotations

import math
import tempfile
from collections import defaultdict
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pipeline.evaluation.test_objects import rebuilt_object
from pipeline.geometry.transforms import gravity_frame
from pipeline.scoring.summary import mean_ci, proportion_ci
from pipeline.sim.objects import SimObject

Array = NDArray[np.float64]

#: Least horizontal share of a pull for its part to be on a face (a lid is pulled upward).
MIN_HORIZONTAL = 0.5
#: A front further off than this (degrees) counts as wrong; at 45-135° it is a quarter turn off.
OFF_DEG = 20.0
#: What a row needs to be scored (with ``folder``, a PartNet-Mobility object's).
FRONT_COLUMNS = ("sample_id", "category", "source", "seed", "camera_pose", "front_yaw")


@dataclass(frozen=True)
class FrontError:
    """One sample's estimated front against the true one."""

    sample_id: str
    category: str
    error_deg: float
    """Angle in [0, 180] to the nearest true face; NaN where the clouds told no front."""


def object_faces(obj: SimObject) -> list[Array]:
    """World unit normals (horizontal, on a world axis) of the faces ``obj``'s operated parts are on."""
    poses = obj.articulation.link_poses(obj.closed_qpos())
    faces: list[Array] = []
    for operation in obj.operations:
        pull = poses[operation.contact.link][:3, :3] @ operation.contact.normal
        if np.linalg.norm(pull[:2]) < MIN_HORIZONTAL * np.linalg.norm(pull):
            continue
        axis = int(np.argmax(np.abs(pull[:2])))
        face = np.zeros(3)
        face[axis] = math.copysign(1.0, float(pull[axis]))
        if not any(np.array_equal(face, f) for f in faces):
            faces.append(face)
    return faces


def face_yaw(face: ArrayLike, world_from_camera: ArrayLike) -> float:
    """Yaw (radians) of world direction ``face`` in the sample's gravity frame, the frame
    ``front_yaw`` is measured in."""
    pose = np.asarray(world_from_camera, np.float64).reshape(4, 4)
    local = gravity_frame(pose) @ (pose[:3, :3].T @ np.asarray(face, np.float64))
    return math.atan2(float(local[1]), float(local[0]))


def front_error(sample_id: str, category: str, yaw: float | None, faces: list[float]) -> FrontError | None:
    """``yaw`` (the stored front) against the nearest of the ``faces`` yaws; None with no face."""
    if not faces:
        return None
    told = math.nan if yaw is None else float(yaw)
    error = min(abs(math.remainder(told - face, 2 * math.pi)) for face in faces)  # NaN: none told
    return FrontError(sample_id, category, math.degrees(error))


def front_errors(
    rows: Iterable[dict[str, Any]], max_joints: int = 3, real_size: bool = True
) -> Iterator[FrontError]:
    """``front_error`` of each row (``FRONT_COLUMNS``, and ``folder`` for a PartNet-Mobility
    one) whose object, rebuilt as it was rendered (``max_joints`` operated at most,
    ``real_size``: PartNet objects at real sizes), has a face; other sources are passed over."""
    with tempfile.TemporaryDirectory(prefix="oksm-front-") as workdir:
        for row in rows:
            if row["source"] not in ("procedural", "partnet"):
                continue
            obj = rebuilt_object(row, Path(workdir), max_joints, real_size)
            faces = [face_yaw(face, row["camera_pose"]) for face in object_faces(obj)]
            found = front_error(str(row["sample_id"]), str(row["category"]), row["front_yaw"], faces)
            if found is not None:
                yield found


def _block(errors: list[FrontError]) -> dict[str, Any]:
    told = [e.error_deg for e in errors if not math.isnan(e.error_deg)]
    return {
        "samples": len(errors),
        "error_deg": mean_ci(told),
        "median_deg": float(np.median(told)) if told else None,
        "off_share": proportion_ci([not e.error_deg <= OFF_DEG for e in errors]),  # NaN counts as off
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
