"""JSON and Arrow forms of an OKSM, with the same field names as the dataclasses."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from pipeline.io import atomic_write_text
from pipeline.oksm.errors import OKSMValidationError
from pipeline.oksm.joint import Joint
from pipeline.oksm.model import OKSM
from pipeline.shards.schema import load_schema

_JOINT_FIELDS = ("type", "direction", "position", "states", "limits", "contact_pose", "link")
_OKSM_FIELDS = ("object_id", "category", "source", "frames", "joints")


def joint_to_dict(joint: Joint) -> dict[str, Any]:
    """Plain-Python form of a joint (``contact_pose`` as 16 row-major numbers)."""
    return {
        "type": joint.type.value,
        "direction": joint.direction.tolist(),
        "position": joint.position.tolist(),
        "states": joint.states.tolist(),
        "limits": list(joint.limits),
        "contact_pose": joint.contact_pose.reshape(-1).tolist(),
        "link": joint.link,
    }


def oksm_to_dict(oksm: OKSM) -> dict[str, Any]:
    """Plain-Python form of an OKSM, as written to JSON and Arrow."""
    return {
        "object_id": oksm.object_id,
        "category": oksm.category,
        "source": oksm.source,
        "frames": oksm.frames,
        "joints": [joint_to_dict(joint) for joint in oksm.joints],
    }


def _require(mapping: Mapping[str, Any], keys: Iterable[str], where: str) -> None:
    if not isinstance(mapping, Mapping):
        raise OKSMValidationError(where, f"expected an object, got {type(mapping).__name__}")
    missing = [key for key in keys if key not in mapping]
    if missing:
        raise OKSMValidationError(where, f"missing field(s) {missing}")


def joint_from_dict(data: Mapping[str, Any]) -> Joint:
    """A validated joint from its plain form (``contact_pose`` flat or 4x4)."""
    _require(data, [k for k in _JOINT_FIELDS if k not in ("contact_pose", "link")], "")
    pose = data.get("contact_pose")
    pose_matrix = np.eye(4) if pose is None else np.asarray(pose, dtype=np.float64)
    if pose_matrix.size == 16:
        pose_matrix = pose_matrix.reshape(4, 4)
    return Joint(
        type=data["type"],
        direction=np.asarray(data["direction"], dtype=np.float64),
        position=np.asarray(data["position"], dtype=np.float64),
        states=np.asarray(data["states"], dtype=np.float64),
        limits=(float(data["limits"][0]), float(data["limits"][-1]))
        if len(data["limits"]) == 2
        else data["limits"],
        contact_pose=pose_matrix,
        link=str(data.get("link") or ""),
    )


def oksm_from_dict(data: Mapping[str, Any]) -> OKSM:
    """A validated OKSM from its plain form; errors name the field (``joints[1].direction``)."""
    _require(data, _OKSM_FIELDS, "")
    joints = []
    if not isinstance(data["joints"], list):
        raise OKSMValidationError("joints", "expected a list")
    for index, joint in enumerate(data["joints"]):
        try:
            joints.append(joint_from_dict(joint))
        except OKSMValidationError as error:
            field = f"joints[{index}]" + (f".{error.field}" if error.field else "")
            raise OKSMValidationError(field, error.problem) from None
    return OKSM(
        object_id=str(data["object_id"]),
        category=str(data["category"]),
        source=str(data["source"]),
        frames=int(data["frames"]),
        joints=tuple(joints),
    )


def save_json(oksm: OKSM, path: str | Path) -> None:
    """Write an OKSM as JSON atomically (temporary file, then rename)."""
    atomic_write_text(path, json.dumps(oksm_to_dict(oksm), indent=2) + "\n")


def load_json(path: str | Path) -> OKSM:
    """Read and validate an OKSM JSON file; errors name the file and the field."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise OKSMValidationError("", f"not valid JSON: {error}", str(path)) from error
    try:
        return oksm_from_dict(data)
    except OKSMValidationError as error:
        raise error.in_source(str(path)) from None


def oksms_to_arrow(oksms: Iterable[OKSM]) -> pa.Table:
    """A table of OKSMs with the ``oksm`` schema (one row each)."""
    schema = load_schema("oksm").arrow()
    return pa.Table.from_pylist([oksm_to_dict(o) for o in oksms], schema=schema)


def oksms_from_arrow(data: pa.Table | pa.StructArray | pa.ChunkedArray, source: str = "") -> list[OKSM]:
    """Validated OKSMs from a table or a struct column of the ``oksm`` schema."""
    rows = data.to_pylist()
    result = []
    for index, row in enumerate(rows):
        try:
            result.append(oksm_from_dict(row))
        except OKSMValidationError as error:
            raise OKSMValidationError(f"row {index}: {error.field}", error.problem, source or None) from None
    return result
