"""The robot arm in SAPIEN: loading, placement in front of an object, and inverse kinematics
(SAPIEN's Pinocchio model), seeded from the previous waypoint so that paths stay continuous."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pipeline.geometry import invert, make_transform

Array = NDArray[np.float64]


@dataclass(frozen=True)
class RobotConfig:
    """Which arm, and how it is driven."""

    urdf: str
    """The arm's URDF (the paper's Sawyer; its SRDF next to it filters self-collisions)."""
    end_effector: str = "right_gripper_tip"
    """Link whose pose the paths give (the point between the finger tips, +z = approach)."""
    home: tuple[float, ...] = (0.0, -1.18, 0.0, 2.18, 0.0, 0.57, 3.3161, 0.0, 0.0)
    """Joint values the first IK of every object is seeded from."""
    stiffness: float = 1e4
    """Arm joint drive stiffness (N·m/rad)."""
    damping: float = 200.0
    """Arm joint drive damping (N·m·s/rad): a 20 ms time constant with the stiffness."""
    standoffs: tuple[float, ...] = (0.55, 0.7, 0.85, 0.4, 1.0, 0.25)
    """Distances (m) in front of the handles tried for the base, nearest reachable first."""
    heights: tuple[float, ...] = (-0.25, 0.0, -0.5, 0.25, 0.5, 0.75)
    """Base heights (m) relative to the handles' mean height tried (a pedestal of any height)."""
    lateral: tuple[float, ...] = (0.0, 0.25, -0.25, 0.5, -0.5)
    """Sideways offsets (m) of the base tried."""
    restarts: int = 12
    """Random IK seeds tried where the one from the previous waypoint fails."""
    ik_iterations: int = 200
    """Most CLIK iterations per solve (a seed a waypoint away converges in tens)."""
    ik_tolerance: float = 1e-3
    """Largest se(3) error norm (m and rad) an IK solution may keep."""


@dataclass
class IKSolver:
    """Inverse kinematics of the arm on its Pinocchio model, in the world frame."""

    robot: Any
    """The SAPIEN articulation."""
    config: RobotConfig
    """Its configuration."""
    world_from_base: Array = field(default_factory=lambda: np.eye(4))
    """Where the arm's base stands."""

    def __post_init__(self) -> None:
        self.model = self.robot.create_pinocchio_model()
        names = [link.get_name() for link in self.robot.get_links()]
        if self.config.end_effector not in names:
            raise ValueError(f"{self.config.urdf}: no link {self.config.end_effector!r}")
        self.link_index = names.index(self.config.end_effector)
        joints = self.robot.get_active_joints()
        self.arm_mask = np.array([0 if j.type == "prismatic" else 1 for j in joints], np.int32)

    def solve(self, world_pose: Array, seed: Array) -> Array | None:
        """Joint values putting the end effector at ``world_pose`` (4x4), or None where the IK
        does not converge within the tolerance."""
        import sapien

        base_pose = invert(self.world_from_base) @ world_pose
        target = sapien.Pose(base_pose.astype(np.float32))
        q, _, error = self.model.compute_inverse_kinematics(
            self.link_index,
            target,
            initial_qpos=np.asarray(seed, np.float64),
            active_qmask=self.arm_mask,
            max_iterations=self.config.ik_iterations,
        )
        if float(np.linalg.norm(error)) > self.config.ik_tolerance:
            return None
        limits = self.robot.get_qlimits()
        q = np.asarray(q, np.float64)
        if np.any(q < limits[:, 0] - 1e-4) or np.any(q > limits[:, 1] + 1e-4):
            return None
        return q

    def seeds(self) -> list[Array]:
        """The home pose, then ``restarts`` random arm configurations within the limits (seed 0)."""
        rng = np.random.default_rng(0)
        limits = np.clip(self.robot.get_qlimits(), -np.pi, np.pi)
        randoms = [
            rng.uniform(limits[:, 0], limits[:, 1]) * self.arm_mask for _ in range(self.config.restarts)
        ]
        return [np.asarray(self.config.home, np.float64), *randoms]

    def solve_near(self, world_pose: Array, previous: Array) -> Array | None:
        """IK seeded by ``previous``; where that fails, restarts from the home pose and from
        ``restarts`` random seeds (CLIK is local), keeping the solution nearest ``previous``."""
        q = self.solve(world_pose, previous)
        if q is not None or not self.config.restarts:
            return q
        seeds = self.seeds()
        found = [s for s in (self.solve(world_pose, seed) for seed in seeds) if s is not None]
        return min(found, key=lambda s: float(np.abs(s - previous).max())) if found else None

    def solve_path(
        self, poses: Array, seed: Array, give_up: int | None = None
    ) -> tuple[list[Array | None], int]:
        """IK of every pose in turn, each seeded by the last solution (no restarts: a path
        stays on one arm branch), and the failure count; with ``give_up``, it stops once that
        many poses have failed, the rest left unsolved."""
        solutions: list[Array | None] = []
        failures, current = 0, np.asarray(seed, np.float64)
        for pose in poses:
            if give_up is not None and failures >= give_up:
                break
            q = self.solve(pose, current)
            if q is None:
                failures += 1
            else:
                current = q
            solutions.append(q)
        return solutions, failures


def load_robot(scene: Any, config: RobotConfig) -> Any:
    """The arm in ``scene`` (fixed base), gravity off on its links (as on a real arm's
    gravity-compensated controller), its joints driven to targets."""
    path = Path(config.urdf)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: robot URDF not found (planning.robot.urdf)")
    loader = scene.create_urdf_loader()
    loader.fix_root_link = True
    robot = loader.load(str(path))
    if robot is None:
        raise ValueError(f"{path}: SAPIEN loaded no articulation")
    for link in robot.get_links():
        link.disable_gravity = True
    for joint in robot.get_active_joints():
        joint.set_drive_property(config.stiffness, config.damping)
    robot.set_qpos(np.asarray(config.home, np.float32))
    return robot


def base_pose(handles: Array, front: Array, standoff: float, height: float, lateral: float) -> Array:
    """world_from_base: ``standoff`` in front of the handles' centre (along the horizontal
    ``front``), ``height`` above their mean height, ``lateral`` to the side, facing them."""
    centre = handles.mean(axis=0)
    forward = np.array([front[0], front[1], 0.0]) / max(float(np.hypot(front[0], front[1])), 1e-9)
    side = np.array([-forward[1], forward[0], 0.0])
    origin = centre + standoff * forward + lateral * side
    origin[2] = centre[2] + height
    x = -forward  # the base's x axis points at the object
    y = np.cross([0.0, 0.0, 1.0], x)
    return make_transform(np.column_stack([x, y, [0.0, 0.0, 1.0]]), origin)
