"""What an execution measured: per joint, and per object."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray


@dataclass
class JointOutcome:
    """How one joint's execution went."""

    index: int
    """Position in the planned order."""
    joint: str
    """The true URDF joint whose handle was held."""
    type: str
    """Planned joint type."""
    target: float
    """Planned opening, |state| at the path's end (rad or m; closed loop: of the last refit)."""
    reached: float = 0.0
    """Opening the true joint reached, |change| of its value (rad or m)."""
    waypoints: int = 0
    """Waypoints of the path."""
    ik_failures: int = 0
    """Waypoints with no IK solution (the arm held its last target there)."""
    deviation: float = 0.0
    """Largest distance (m) between a planned waypoint and the held point of the handle."""
    path_error: float = 0.0
    """Largest distance (m) between a planned waypoint and the true mechanism's path."""
    force: float = 0.0
    """Largest grasp-spring force (N): what the deviation cost."""
    base_moved: bool = False
    """Whether the base stood elsewhere for this joint (no one stand served every joint)."""
    regrasps: int = 0
    """Times the hand let go and took the handle again to change the arm's branch."""
    probed: bool = False
    """Whether the plan was resisted and the hand probed straight away from the handle (closed loop)."""
    refits: int = 0
    """Times the path ahead was replanned on the joint the held handle showed (closed loop)."""
    reason: str = ""
    """Why it failed; empty on success."""

    @property
    def share(self) -> float:
        """Reached opening as a share of the target."""
        return self.reached / self.target if self.target > 0 else 0.0

    @property
    def success(self) -> bool:
        """Whether this joint counts as opened."""
        return not self.reason


@dataclass
class ExecutionResult:
    """One object's execution of one plan."""

    object_id: str
    """Object."""
    category: str
    """Its category."""
    joints: list[JointOutcome] = field(default_factory=list)
    """Per planned joint."""
    reachable: bool = True
    """False where no base placement lets the arm reach every grasp."""
    frames: list[NDArray[np.uint8]] = field(default_factory=list)
    """Pictures of the execution (when asked for)."""

    @property
    def success(self) -> bool:
        """Every planned joint opened."""
        return self.reachable and bool(self.joints) and all(j.success for j in self.joints)
