"""One joint of an OKSM: type, axis, per-frame states, limits and contact pose."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pipeline.oksm.errors import OKSMValidationError

#: How far from 1 a direction's norm may be before it is refused (float32 storage is ~1e-7).
UNIT_TOLERANCE = 1e-5


class JointType(enum.StrEnum):
    """Kinds of joint an OKSM holds (rigid links are not joints)."""

    REVOLUTE = "revolute"
    PRISMATIC = "prismatic"

    @classmethod
    def parse(cls, value: object, field_name: str = "type") -> JointType:
        """The joint type named by ``value``, or a clear error."""
        try:
            return cls(str(value))
        except ValueError:
            known = ", ".join(t.value for t in cls)
            raise OKSMValidationError(field_name, f"unknown joint type {value!r} (known: {known})") from None


def _vector(value: ArrayLike, length: int, name: str) -> NDArray[np.float64]:
    array = np.asarray(value, dtype=np.float64)
    if array.shape != (length,):
        raise OKSMValidationError(name, f"expected {length} numbers, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise OKSMValidationError(name, f"contains NaN or inf: {array.tolist()}")
    return array


def _rigid_transform(value: ArrayLike, name: str) -> NDArray[np.float64]:
    matrix = np.asarray(value, dtype=np.float64)
    if matrix.shape != (4, 4):
        raise OKSMValidationError(name, f"expected a 4x4 matrix, got shape {matrix.shape}")
    if not np.all(np.isfinite(matrix)):
        raise OKSMValidationError(name, "contains NaN or inf")
    if not np.allclose(matrix[3], [0.0, 0.0, 0.0, 1.0], atol=1e-6):
        raise OKSMValidationError(name, f"last row must be 0 0 0 1, got {matrix[3].tolist()}")
    rotation = matrix[:3, :3]
    if not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-4) or np.linalg.det(rotation) < 0:
        raise OKSMValidationError(name, "upper-left 3x3 block is not a rotation")
    return matrix


@dataclass(frozen=True, eq=False)
class Joint:
    """A revolute or prismatic joint, in the camera frame (OpenCV axes), metres and radians."""

    type: JointType
    """Revolute (states in radians) or prismatic (states in metres)."""
    direction: NDArray[np.float64]
    """Unit axis direction, shape (3,); the sign sets the positive sense of the states."""
    position: NDArray[np.float64]
    """Point on the axis nearest the moving link's centroid in frame 0, metres, shape (3,)."""
    states: NDArray[np.float64]
    """State per frame relative to frame 0 (so ``states[0] == 0``), radians or metres."""
    limits: tuple[float, float]
    """Lowest and highest state seen in the demonstration, same unit as ``states``."""
    contact_pose: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))
    """Where the hand held the link in frame 0: a 4x4 rigid transform, camera frame."""
    link: str = ""
    """Name of the moving link in its source (URDF link, marker group); may be empty."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "type", JointType.parse(self.type))
        direction = _vector(self.direction, 3, "direction")
        norm = float(np.linalg.norm(direction))
        if norm == 0.0:
            raise OKSMValidationError("direction", "zero vector")
        if abs(norm - 1.0) > UNIT_TOLERANCE:
            raise OKSMValidationError("direction", f"not a unit vector (norm {norm:.6g})")
        object.__setattr__(self, "direction", direction)
        object.__setattr__(self, "position", _vector(self.position, 3, "position"))
        states = np.asarray(self.states, dtype=np.float64)
        if states.ndim != 1 or states.size == 0:
            raise OKSMValidationError("states", f"expected a non-empty 1-D array, got {states.shape}")
        if not np.all(np.isfinite(states)):
            raise OKSMValidationError("states", "contains NaN or inf")
        object.__setattr__(self, "states", states)
        lower, upper = _vector(self.limits, 2, "limits")
        if lower > upper:
            raise OKSMValidationError("limits", f"reversed: lower {lower:.6g} > upper {upper:.6g}")
        object.__setattr__(self, "limits", (float(lower), float(upper)))
        object.__setattr__(self, "contact_pose", _rigid_transform(self.contact_pose, "contact_pose"))

    @classmethod
    def with_unit_direction(cls, *, direction: ArrayLike, **fields: object) -> Joint:
        """A joint whose ``direction`` is first scaled to unit length (zero stays an error)."""
        vector = _vector(direction, 3, "direction")
        norm = float(np.linalg.norm(vector))
        if norm == 0.0:
            raise OKSMValidationError("direction", "zero vector")
        return cls(direction=vector / norm, **fields)  # type: ignore[arg-type]

    @property
    def frames(self) -> int:
        """Number of frames the states cover."""
        return int(self.states.size)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Joint):
            return NotImplemented
        return (
            self.type == other.type
            and self.link == other.link
            and self.limits == other.limits
            and np.array_equal(self.direction, other.direction)
            and np.array_equal(self.position, other.position)
            and np.array_equal(self.states, other.states)
            and np.array_equal(self.contact_pose, other.contact_pose)
        )

    __hash__ = None  # type: ignore[assignment]
