"""Closed-loop execution: the planned joint refitted to where the held handle has gone.

A held handle can only move as its mechanism lets it, so the points the hand has held trace
the true joint: an arc about a hinge, a line along a slide (Jain and Kemp's equilibrium-point
door opening estimates the mechanism from the end effector's path the same way). Every few
waypoints the path ahead is replanned from the joint those points show; the predicted OKSM
still gives the order, the handles' joints, the sense and how far each is opened. Where the
plan is resisted before any refit, the hand goes back and pulls straight away from the handle,
the way a closed door or drawer first gives; ``straight_pulls`` makes that the whole plan (the
control that says what the predicted axes add).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from pipeline.geometry import make_transform, unit
from pipeline.oksm import OKSM, Joint, JointType
from pipeline.planning.outcome import JointOutcome
from pipeline.planning.paths import JointPath, PathConfig, joint_motion

Array = NDArray[np.float64]
#: What ``_hinge`` says of held points that curve but do not yet tell a hinge.
ARC_TOO_SHORT = "arc too short"
#: The closed loop stops after this many times a path's planned waypoints (and 100 more):
#: refits that keep the target ahead of the handle do not pull on forever.
MAX_STRETCH = 4
#: Largest turn (rad) a planned slide refitted as a hinge is opened to: a quarter turn.
MAX_CROSS_TURN = math.pi / 2


@dataclass(frozen=True)
class AdaptConfig:
    """When and how far a planned joint is refitted to the held handle's path."""

    refit_every: int = 2
    """Waypoints between two refits."""
    min_travel: float = 0.005
    """Distance (m) the held point must have gone from the grasp before the first refit."""
    min_arc_deg: float = 3.0
    """Arc (deg) a fitted circle must span to be taken as a hinge."""
    min_radius: float = 0.05
    """Smallest hinge radius (m) taken."""
    max_radius: float = 2.0
    """Largest hinge radius (m); a flatter path is a slide."""
    max_residual: float = 0.003
    """RMS distance (m) of the held points from a fitted circle or line that is accepted."""
    give: float = 0.015
    """Deviation (m) before any refit at which the plan counts as resisted: the hand goes back
    to the grasp and probes straight away from the handle."""
    stall_waypoints: int = 10
    """Waypoints over which a held point that moved less than ``stall_travel`` has stopped."""
    stall_travel: float = 0.002
    """Travel (m) under which the mechanism counts as at its end, and the hand stops."""


def stalled(held: Array, config: AdaptConfig) -> bool:
    """Whether the held point has stopped: it moved less than ``stall_travel`` over the last
    ``stall_waypoints`` waypoints (the mechanism's end, where a refit would pull on forever)."""
    if len(held) <= config.stall_waypoints:
        return False
    recent = np.asarray(held[-config.stall_waypoints - 1 :], np.float64)
    return float(np.linalg.norm(recent - recent[0], axis=1).max()) < config.stall_travel


@dataclass(frozen=True)
class Refit:
    """A joint fitted to the held points, with where the handle stands on it now."""

    joint: Joint
    """The fitted joint (direction, and for a hinge the centre of the held points' circle)."""
    state: float
    """The handle's state on it now (rad or m, from the grasp)."""
    target: float
    """The state to open it to (same sense as the motion so far)."""


def _circle(points: Array) -> tuple[Array, float, float] | None:
    """Least-squares circle (Kåsa) through 2-D ``points``: centre, radius, RMS residual;
    None where the points lie on a line."""
    design = np.column_stack([2 * points, np.ones(len(points))])
    solution, _, rank, _ = np.linalg.lstsq(design, (points**2).sum(axis=1), rcond=None)
    if rank < 3:
        return None
    centre = solution[:2]
    squared = float(solution[2] + centre @ centre)
    if squared <= 0:
        return None
    radius = math.sqrt(squared)
    residual = float(np.sqrt(np.mean((np.linalg.norm(points - centre, axis=1) - radius) ** 2)))
    return centre, radius, residual


def _hinge(held: Array, planned: Joint, config: AdaptConfig) -> tuple[Joint, float] | str | None:
    """The hinge the held points turn about, and the angle turned since the grasp;
    ``ARC_TOO_SHORT`` where they curve but do not yet tell a hinge, None where they do not curve."""
    mean = held.mean(axis=0)
    _, _, axes = np.linalg.svd(held - mean)
    normal = axes[2] if planned.direction @ axes[2] >= 0 else -axes[2]
    plane = axes[:2]
    fitted = _circle((held - mean) @ plane.T)
    if fitted is None or fitted[1] > config.max_radius:
        return None
    centre, radius, residual = fitted
    if radius < config.min_radius or residual > config.max_residual:
        return ARC_TOO_SHORT
    start, now = held[0] - mean, held[-1] - mean
    first, last = start @ plane.T - centre, now @ plane.T - centre
    turned = math.atan2(float(first[0] * last[1] - first[1] * last[0]), float(first @ last))
    third = float(np.cross(plane[0], plane[1]) @ normal)  # the 2-D turn's sense about ``normal``
    angle = turned * (1.0 if third > 0 else -1.0)
    if abs(math.degrees(angle)) < config.min_arc_deg:
        return ARC_TOO_SHORT
    position = mean + centre @ plane
    return replace(planned, type=JointType.REVOLUTE, direction=unit(normal), position=position), angle


def _slide(held: Array, planned: Joint, config: AdaptConfig) -> tuple[Joint, float] | None:
    """The line the held points slide along, and the distance slid since the grasp."""
    mean = held.mean(axis=0)
    _, _, axes = np.linalg.svd(held - mean)
    direction = axes[0] if axes[0] @ (held[-1] - held[0]) >= 0 else -axes[0]
    offsets = held - mean
    across = offsets - (offsets @ direction)[:, None] * direction
    if float(np.sqrt(np.mean((across**2).sum(axis=1)))) > config.max_residual:
        return None
    slid = float((held[-1] - held[0]) @ direction)
    return replace(planned, type=JointType.PRISMATIC, direction=unit(direction), position=held[0]), slid


def reach(planned: Joint, grasp: Array) -> float:
    """Distance of the grasp point from a planned hinge's line."""
    offset = np.asarray(grasp, np.float64) - planned.position
    direction = unit(planned.direction)
    return float(np.linalg.norm(offset - (offset @ direction) * direction))


def refit(planned: Joint, target: float, held: Array, config: AdaptConfig) -> Refit | None:
    """The joint the held points ``held`` ((K, 3), world frame, ``held[0]`` at the grasp) show,
    or None where they do not yet tell one: a hinge where they turn on a circle of at most
    ``max_radius`` (once the arc is ``min_arc_deg``), else a slide where they lie on a line.
    The target keeps the planned opening (a hinge's angle, a slide's length; across types, the
    arc the planned hinge's grasp point would travel, or that length on the fitted circle)."""
    held = np.asarray(held, np.float64)
    if len(held) < 3 or float(np.linalg.norm(held[-1] - held[0])) < config.min_travel:
        return None
    found = _hinge(held, planned, config)
    if found is None:  # no curve: a slide, if the points lie on a line
        found = _slide(held, planned, config)
    if found is None or isinstance(found, str):
        return None
    joint, state = found
    magnitude = abs(target)
    if joint.type is not planned.type:
        if joint.type is JointType.PRISMATIC:
            magnitude *= reach(planned, held[0])
        else:
            magnitude = min(magnitude / reach(joint, held[0]), MAX_CROSS_TURN)
    return Refit(joint, state, math.copysign(magnitude, state))


def straight_pulls(plan: OKSM, grasps: list[Array]) -> OKSM:
    """``plan`` (world frame) with joint k made a slide straight away from grasp k (4x4: the
    gripper's approach axis reversed), as far as the planned opening takes the grasp point (a
    hinge's angle times its reach): the closed loop's control, which keeps the plan's joint
    count, order and openings but none of its axes."""
    joints = []
    for joint, grasp in zip(plan.joints, grasps, strict=False):
        grasp = np.asarray(grasp, np.float64)
        scale = reach(joint, grasp[:3, 3]) if joint.type is JointType.REVOLUTE else 1.0
        states = np.abs(joint.states) * scale
        joints.append(
            replace(
                joint,
                type=JointType.PRISMATIC,
                direction=unit(-grasp[:3, 2]),
                position=grasp[:3, 3],
                states=states,
                limits=(0.0, float(states.max())),
            )
        )
    kept = plan.joints[len(joints) :]
    return OKSM(plan.object_id, plan.category, plan.source, plan.frames, tuple(joints) + kept)


def adapted(
    poses: Array,
    k: int,
    path: JointPath,
    grasp: Array,
    held: Array,
    outcome: JointOutcome,
    gap: float,
    config: AdaptConfig,
    steps: PathConfig,
) -> Array:
    """The closed loop's waypoints once the first ``k`` of ``poses`` have been run (``gap``: the
    last one's deviation; ``grasp``: the gripper's pose at the grasp): a probe straight away
    from the handle where ``path`` is resisted before any refit, the path ahead refitted every
    ``refit_every`` waypoints, or none once the handle has stopped. Counts probes and refits
    in ``outcome`` and keeps its target that of the last refit."""
    if not outcome.refits and not outcome.probed and gap > config.give:
        outcome.probed = True
        return np.concatenate([poses[:k], _probe(path, grasp, steps)])
    if k % config.refit_every:
        return poses
    if outcome.refits and stalled(held, config):
        return poses[:k]  # at the mechanism's end: the hand stops pulling
    if k >= MAX_STRETCH * len(path.poses) + 100:
        return poses[:k]
    fitted = refit(path.joint, path.target, held, config)
    if fitted is None:
        return poses
    outcome.refits += 1
    outcome.target = abs(fitted.target)  # a slide refitted as a hinge is opened in radians
    return np.concatenate([poses[:k], _ahead(fitted, grasp, steps)])


def _probe(path: JointPath, grasp: Array, steps: PathConfig) -> Array:
    """Waypoints back to the grasp pose ``grasp`` and on straight away from the handle (the
    gripper's approach axis, reversed: where a closed door or drawer first gives), as far as
    the planned opening would have taken the grasp point."""
    length = abs(path.target)
    if path.joint.type is JointType.REVOLUTE:
        length *= reach(path.joint, grasp[:3, 3])
    count = max(1, math.ceil(length / steps.step_m))
    away = -grasp[:3, 2]
    return np.array(
        [make_transform(np.eye(3), s * away) @ grasp for s in np.linspace(0.0, length, count + 1)]
    )


def _ahead(fitted: Refit, grasp: Array, steps: PathConfig) -> Array:
    """The waypoints from where the handle stands on the refitted joint to its target, from
    the grasp pose ``grasp``."""
    revolute = fitted.joint.type is JointType.REVOLUTE
    step = math.radians(steps.step_deg) if revolute else steps.step_m
    remaining = fitted.target - fitted.state
    if remaining * fitted.target <= 0:  # opened as far as planned already
        return np.zeros((0, 4, 4))
    count = max(1, math.ceil(abs(remaining) / step))
    states = fitted.state + np.linspace(0.0, remaining, count + 1)[1:]
    return joint_motion(fitted.joint, states) @ grasp
