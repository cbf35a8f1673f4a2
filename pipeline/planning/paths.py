"""Cartesian paths from an OKSM: per joint, in the OKSM's order, the gripper poses that open it.

A revolute joint gives an arc about its axis in ``step_deg`` steps, a prismatic joint a
straight line along it in ``step_m`` steps; the gripper's orientation turns with the link
(every waypoint is the grasp pose moved by the joint's own motion), so a held handle never
twists in the hand. Poses are 4x4 matrices in whatever frame the OKSM is given in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pipeline.geometry import invert, make_transform, rotation_about_axis, transform_points, unit
from pipeline.oksm import OKSM, Joint, JointType

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PathConfig:
    """How finely a joint's path is cut and how far it goes."""

    step_deg: float = 1.0
    """Arc step of a revolute joint, degrees."""
    step_m: float = 0.01
    """Line step of a prismatic joint, metres."""
    target_deg: float | None = None
    """Opening of every revolute joint, degrees; None: the demonstrated limit (largest |state|)."""
    target_m: float | None = None
    """Opening of every prismatic joint, metres; None: the demonstrated limit."""


@dataclass(frozen=True)
class JointPath:
    """The waypoints that open one joint."""

    index: int
    """Position of the joint in the OKSM's order (0 = operated first)."""
    joint: Joint
    """The joint as planned (its axis is what the path follows)."""
    states: Array
    """(M,) joint state of each waypoint, from 0 to the target (rad or m, the OKSM's sign)."""
    poses: Array
    """(M, 4, 4) gripper pose of each waypoint; ``poses[0]`` is the grasp."""

    @property
    def target(self) -> float:
        """The state the path ends at."""
        return float(self.states[-1])

    @property
    def positions(self) -> Array:
        """(M, 3) gripper positions along the path."""
        return self.poses[:, :3, 3]


def demonstrated_limit(joint: Joint) -> float:
    """The state of largest magnitude in the demonstration (its sign kept): how far it was opened."""
    states = np.asarray(joint.states, np.float64)
    return float(states[int(np.argmax(np.abs(states)))])


def target_state(joint: Joint, config: PathConfig) -> float:
    """The state ``joint`` is opened to: the configured opening in the joint's opening sense,
    or its demonstrated limit."""
    limit = demonstrated_limit(joint)
    sense = 1.0 if limit >= 0 else -1.0
    if joint.type is JointType.REVOLUTE and config.target_deg is not None:
        return sense * math.radians(config.target_deg)
    if joint.type is JointType.PRISMATIC and config.target_m is not None:
        return sense * config.target_m
    return limit


def joint_motion(joint: Joint, states: Array) -> Array:
    """(M, 4, 4) rigid motions of the link at ``states`` (relative to state 0), the OKSM's frame."""
    states = np.atleast_1d(np.asarray(states, np.float64))
    if joint.type is JointType.REVOLUTE:
        return rotation_about_axis(joint.direction, joint.position, states)
    return make_transform(np.eye(3), states[:, None] * unit(joint.direction)[None, :])


def joint_path(joint: Joint, grasp: Array, target: float, config: PathConfig, index: int = 0) -> JointPath:
    """Waypoints from state 0 to ``target``, starting at the gripper pose ``grasp`` (4x4)."""
    step = math.radians(config.step_deg) if joint.type is JointType.REVOLUTE else config.step_m
    if step <= 0:
        raise ValueError(f"path step must be positive, got {step}")
    count = max(1, math.ceil(abs(target) / step))
    states = np.linspace(0.0, target, count + 1)
    poses = joint_motion(joint, states) @ np.asarray(grasp, np.float64)
    return JointPath(index, joint, states, poses)


def plan(oksm: OKSM, grasps: list[Array], config: PathConfig) -> list[JointPath]:
    """One path per joint of ``oksm``, in its manipulation order; ``grasps[k]`` is the gripper's
    pose on joint k's handle (4x4, the OKSM's frame)."""
    if len(grasps) != oksm.dof:
        raise ValueError(f"{oksm.object_id}: {oksm.dof} joints but {len(grasps)} grasp poses")
    return [
        joint_path(joint, grasp, target_state(joint, config), config, k)
        for k, (joint, grasp) in enumerate(zip(oksm.joints, grasps, strict=True))
    ]


def transform_oksm(oksm: OKSM, transform: Array) -> OKSM:
    """``oksm`` expressed in another frame: ``transform`` maps its frame to the new one (4x4)."""
    rotation = np.asarray(transform, np.float64)[:3, :3]
    joints = tuple(
        Joint(
            type=joint.type,
            direction=rotation @ joint.direction,
            position=transform_points(transform, joint.position),
            states=joint.states,
            limits=joint.limits,
            contact_pose=np.asarray(transform, np.float64) @ joint.contact_pose,
            link=joint.link,
        )
        for joint in oksm.joints
    )
    return OKSM(oksm.object_id, oksm.category, oksm.source, oksm.frames, joints)


def distance_to_true_path(points: Array, joint: Joint, start: Array) -> Array:
    """(M,) distance of each point to the path a point at ``start`` really takes under ``joint``:
    a circle about a revolute axis, a line along a prismatic one (how far a plan leaves what
    the mechanism allows)."""
    points = np.atleast_2d(np.asarray(points, np.float64))
    direction = unit(joint.direction)
    if joint.type is JointType.PRISMATIC:
        offset = points - start
        return np.linalg.norm(offset - (offset @ direction)[:, None] * direction, axis=1)
    frame = invert(make_transform(np.eye(3), joint.position))
    local, origin = transform_points(frame, points), transform_points(frame, start)
    height = local @ direction
    radial = local - height[:, None] * direction
    radius = float(np.linalg.norm(origin - (origin @ direction) * direction))
    along = height - float(origin @ direction)
    return np.hypot(np.linalg.norm(radial, axis=1) - radius, along)
