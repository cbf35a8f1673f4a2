"""An Object Kinematic Sequence Machine: joints in manipulation order plus object metadata."""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.oksm.errors import OKSMValidationError
from pipeline.oksm.joint import Joint

#: Where a sample or an object comes from.
SOURCES = ("procedural", "partnet", "recording", "prediction")


@dataclass(frozen=True)
class OKSM:
    """A chain of joints; ``joints[0]`` is operated first, ``joints[1]`` once it is open, ..."""

    object_id: str
    """Identifier of the object instance (PartNet id, procedural seed, recording name)."""
    category: str
    """Object category (microwave, fridge, ...), lower case."""
    source: str
    """One of ``SOURCES``."""
    frames: int
    """Number of frames every joint's ``states`` covers."""
    joints: tuple[Joint, ...] = ()
    """Joints in manipulation order."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "joints", tuple(self.joints))
        if not self.object_id:
            raise OKSMValidationError("object_id", "empty")
        if not self.category:
            raise OKSMValidationError("category", "empty")
        if self.source not in SOURCES:
            raise OKSMValidationError("source", f"unknown source {self.source!r} (known: {SOURCES})")
        if self.frames < 1:
            raise OKSMValidationError("frames", f"must be at least 1, got {self.frames}")
        for index, joint in enumerate(self.joints):
            if not isinstance(joint, Joint):
                raise OKSMValidationError(f"joints[{index}]", f"not a Joint: {type(joint).__name__}")
            if joint.frames != self.frames:
                raise OKSMValidationError(
                    f"joints[{index}].states",
                    f"has {joint.frames} values, the OKSM has {self.frames} frames",
                )

    @property
    def dof(self) -> int:
        """Degrees of freedom: the number of joints."""
        return len(self.joints)
