"""What a demonstration needs to know about an object, whatever its source.

A ``SimObject`` is a URDF (procedural or PartNet-Mobility) plus the knowledge a person brings
to it: which joints to operate and in which order, where the hand holds each moving part,
which way is "open", and which side of the object faces the person.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from pipeline.sim.articulation import Articulation

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Contact:
    """Where the hand holds a moving part, in that part's link frame."""

    link: str
    """Link the hand holds (the joint's child or a link fixed to it)."""
    point: Array
    """Grasp point on the part's surface, metres, link frame."""
    normal: Array
    """Outward unit normal there, link frame: the hand approaches along ``-normal``."""


@dataclass(frozen=True)
class Operation:
    """How one joint is operated in a demonstration."""

    joint: str
    """URDF joint name."""
    closed: float
    """Joint value when the part is closed (rad or m)."""
    open_limit: float
    """Joint value when it is fully open; opening moves from ``closed`` toward it."""
    contact: Contact
    """Where the hand holds the part."""


@dataclass
class SimObject:
    """An articulated object ready to be demonstrated and rendered."""

    object_id: str
    """Unique id (procedural: category and seed; PartNet: its numeric id)."""
    category: str
    """Lower-case category, one of the paper's seven or a PartNet one."""
    source: str
    """``procedural`` or ``partnet``."""
    urdf: Path
    """The URDF both back-ends load."""
    articulation: Articulation
    """Its kinematic tree and meshes."""
    operations: tuple[Operation, ...]
    """Joints to operate, in an order a person could follow (access respected)."""
    front: Array = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    """Unit vector, world frame, horizontal: the side the person stands on."""

    @property
    def order(self) -> tuple[str, ...]:
        """Names of the operated joints in manipulation order."""
        return tuple(operation.joint for operation in self.operations)

    def closed_qpos(self) -> Array:
        """Configuration with every joint closed (operated ones at ``closed``, others at 0)."""
        return self.articulation.qpos({op.joint: op.closed for op in self.operations})

    def bounds(self) -> tuple[Array, float]:
        """Centre and radius of the bounding sphere of the closed object (world frame)."""
        meshes = self.articulation.world_meshes(self.closed_qpos())
        vertices = np.concatenate([mesh.vertices for mesh in meshes.values()])
        low, high = vertices.min(axis=0), vertices.max(axis=0)
        return (low + high) / 2, float(np.linalg.norm(high - low) / 2)

    def lowest_z(self) -> float:
        """Height of the closed object's lowest point (world z): where its floor goes."""
        meshes = self.articulation.world_meshes(self.closed_qpos())
        return min(float(mesh.vertices[:, 2].min()) for mesh in meshes.values())
