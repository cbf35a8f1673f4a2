"""Clouds of a cabinet whose front panel turns, drawn fresh each frame as a farthest-point sample is."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from pipeline.oksm import OKSM, Joint

Array = NDArray[np.float64]
FRAMES = 10
FRAME = np.eye(3)  # the object's axes are the camera's: x out of the front, z up
#: Where the door's and the flap's hinges pass: the front's (x = 0.3) lower left corner.
HINGE = np.array([0.3, 0.0, 0.0])


def _grid(low: Array, span: Array, count: int, rng: np.random.Generator) -> Array:
    """About ``count`` points spread evenly over a box (a farthest-point sample's even cover),
    jittered by a quarter of their spacing."""
    spacing = (np.prod(span[span > 0]) / count) ** (1.0 / np.count_nonzero(span))
    axes = [np.arange(0.5, max(s / spacing, 1.0)) * spacing if s > 0 else np.zeros(1) for s in span]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return low + grid + rng.uniform(-0.25, 0.25, grid.shape) * spacing * (span > 0)


def _turning(axis: Array, hinge: Array, seed: int, density: float = 1.0) -> tuple[Array, Array]:
    """(T, N, 3) clouds of a cabinet's standing sides and a front panel (x = 0.3) turning about
    ``axis`` through ``hinge``, each frame's points drawn anew with 2 mm noise (``density``
    times 800 points a frame); and the states (rad)."""
    return _moving(
        lambda panel, state: Rotation.from_rotvec(state * axis).apply(panel - hinge) + hinge,
        1.2,
        seed,
        density,
    )


def _moving(
    move: Callable[[Array, float], Array], end: float, seed: int, density: float
) -> tuple[Array, Array]:
    """The cabinet's clouds with its front panel placed by ``move`` (points, state) at states
    from 0 to ``end``; and the states."""
    rng = np.random.default_rng(seed)
    states = np.linspace(0.0, end, FRAMES)
    frames = []
    for state in states:
        side = _grid(np.array([-0.4, 0.0, 0.0]), np.array([0.7, 0.0, 0.8]), round(250 * density), rng)
        top = _grid(np.array([-0.4, 0.0, 0.8]), np.array([0.7, 0.6, 0.0]), round(250 * density), rng)
        panel = _grid(np.array([0.3, 0.0, 0.0]), np.array([0.0, 0.6, 0.8]), round(300 * density), rng)
        turned = move(panel, float(state))
        cloud = np.concatenate([side, top, turned])
        frames.append(cloud + rng.normal(0.0, 0.002, cloud.shape))
    count = min(len(f) for f in frames)
    return np.stack([f[:count] for f in frames]), states


def door_clouds(seed: int = 0, density: float = 1.0) -> tuple[Array, Array]:
    """A door on the front (x = 0.3), hinged on its left edge (y = 0), opening outwards."""
    return _turning(np.array([0.0, 0.0, -1.0]), HINGE, seed, density)


def flap_clouds(seed: int = 0) -> tuple[Array, Array]:
    """A flap on the front hinged on its bottom edge (z = 0), falling open outwards."""
    return _turning(np.array([0.0, 1.0, 0.0]), HINGE, seed)


def slide_clouds(seed: int = 0) -> tuple[Array, Array]:
    """The front panel pulled straight out (along x) by up to 30 cm, as a drawer's; states in m."""
    return _moving(lambda panel, state: panel + np.array([state, 0.0, 0.0]), 0.3, seed, 1.0)


def one_hinge(direction: Array, states: Array, joints: int = 1, position: Array = HINGE) -> OKSM:
    """A predicted cabinet OKSM of ``joints`` copies of one revolute joint through ``position``."""
    joint = Joint.with_unit_direction(
        type="revolute",
        direction=direction,
        position=position,
        states=states,
        limits=(float(states.min()), float(states.max())),
    )
    return OKSM("cabinet", "storage_furniture", "prediction", len(states), (joint,) * joints)
