"""Closed-loop refits: the joint held points show, from circles, lines and stops."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.geometry import rotation_about_axis, transform_points, unit
from pipeline.oksm import OKSM, Joint, JointType
from pipeline.planning.adapt import AdaptConfig, reach, refit, stalled, straight_pulls

RNG = np.random.default_rng(7)
CONFIG = AdaptConfig()


def _hinge(direction: np.ndarray, position: np.ndarray) -> Joint:
    states = np.linspace(0.0, 1.2, 5)
    return Joint(JointType.REVOLUTE, unit(direction), position, states, (0.0, 1.2))


def _slide(direction: np.ndarray) -> Joint:
    states = np.linspace(0.0, 0.3, 5)
    return Joint(JointType.PRISMATIC, unit(direction), np.zeros(3), states, (0.0, 0.3))


def _arc(joint: Joint, start: np.ndarray, angles: np.ndarray) -> np.ndarray:
    motions = rotation_about_axis(joint.direction, joint.position, angles)
    return np.array([transform_points(m, start) for m in motions])


@pytest.mark.parametrize("trial", range(5))
def test_a_hinge_planned_off_is_refitted_to_the_arc_held(trial: int) -> None:
    """Held points on a true hinge's arc (any direction, any radius 0.15-0.8 m), planned 10 cm and
    10° off: the refit turns about the true line, states the angle turned, keeps the target."""
    direction = unit(RNG.normal(size=3))
    true = _hinge(direction, RNG.normal(size=3))
    side = unit(np.cross(direction, RNG.normal(size=3)))
    start = true.position + RNG.uniform(0.15, 0.8) * side
    held = _arc(true, start, np.radians(np.arange(0, 9)))
    tilted = unit(direction + 0.17 * unit(np.cross(direction, side)))
    planned = _hinge(tilted, true.position + 0.1 * side)
    fitted = refit(planned, 1.2, held, CONFIG)
    assert fitted is not None and fitted.joint.type is JointType.REVOLUTE
    assert abs(float(fitted.joint.direction @ direction)) > 1 - 1e-9
    offset = fitted.joint.position - true.position
    assert np.linalg.norm(offset - (offset @ direction) * direction) < 1e-6
    assert fitted.state == pytest.approx(math.copysign(math.radians(8), fitted.joint.direction @ direction))
    assert fitted.target == pytest.approx(math.copysign(1.2, fitted.state))


def test_a_short_arc_waits_and_a_line_is_a_slide() -> None:
    """An arc under ``min_arc_deg`` or under ``min_travel`` tells nothing yet; points on a line are
    a slide along it, and a hinge planned for them is opened as far as its grasp point's arc."""
    true = _hinge(np.array([0.0, 0.0, 1.0]), np.zeros(3))
    start = np.array([0.5, 0.0, 0.0])
    assert refit(true, 1.2, _arc(true, start, np.radians(np.linspace(0, 2, 5))), CONFIG) is None
    assert refit(true, 1.2, _arc(true, start, np.radians(np.linspace(0, 0.4, 5))), CONFIG) is None
    line = start + np.linspace(0, 0.05, 6)[:, None] * np.array([1.0, 0.0, 0.0])
    slide = refit(_slide(np.array([0.9, 0.1, 0.0])), 0.3, line, CONFIG)
    assert slide is not None and slide.joint.type is JointType.PRISMATIC
    assert slide.joint.direction == pytest.approx([1.0, 0.0, 0.0]) and slide.state == pytest.approx(0.05)
    planned = _hinge(np.array([0.0, 0.0, 1.0]), start + np.array([0.0, 0.4, 0.0]))  # reach 0.4 m
    crossed = refit(planned, 1.2, line, CONFIG)
    assert crossed is not None and crossed.joint.type is JointType.PRISMATIC
    assert crossed.target == pytest.approx(1.2 * 0.4)
    wobbly = line + RNG.normal(scale=0.01, size=line.shape)
    assert refit(_slide(np.array([1.0, 0.0, 0.0])), 0.3, wobbly, CONFIG) is None


def test_a_held_point_that_stops_has_stalled() -> None:
    """A held point that moves, then stands within a millimetre for ``stall_waypoints``, has stalled."""
    moving = np.linspace(0, 0.1, 20)[:, None] * np.array([1.0, 0.0, 0.0])
    assert not stalled(moving, CONFIG)
    stopped = np.concatenate([moving, moving[-1] + RNG.normal(scale=2e-4, size=(CONFIG.stall_waypoints, 3))])
    assert stalled(stopped, CONFIG)


def test_straight_pulls_keep_the_openings_and_drop_the_axes() -> None:
    """Each joint becomes a slide away from its grasp (the approach axis reversed), as far as a
    hinge's opening takes the grasp point; a joint beyond the grasps stays as planned."""
    grasp = np.eye(4)
    grasp[:3, 3] = [0.3, 0.0, 0.0]
    hinge = _hinge(np.array([0.0, 1.0, 0.0]), np.zeros(3))
    extra = _slide(np.array([0.0, 0.0, 1.0]))
    plan = OKSM("box-0", "box", "prediction", 5, (hinge, extra))
    pulled = straight_pulls(plan, [grasp])
    first = pulled.joints[0]
    assert first.type is JointType.PRISMATIC and first.direction == pytest.approx([0.0, 0.0, -1.0])
    assert reach(hinge, grasp[:3, 3]) == pytest.approx(0.3)
    assert first.states[-1] == pytest.approx(1.2 * 0.3) and pulled.joints[1] is extra
