"""Cards that stand off a panel, tabs and wings, and the checks that keep them honest.

A *tab* stands off one of a panel's edges, in the plane of that edge's face, as one tapes a
card to a lid. A *wing* lies in the plane of the panel's outer face, beyond one of its
edges: beside a chest of drawers, a lower drawer's wing stays in view from above while the
opened drawer over it hides its front. Both are offered at each edge's middle and a third of
the way to either end, and kept only where they stay clear of the object and the floor
throughout the demonstration (a tab hanging under a drawer's bottom would cut through the
drawer below) and hide no marker already chosen.
Everything is in the link frame unless named world.
"""

from __future__ import annotations

import numpy as np
import open3d as o3d
from numpy.typing import NDArray

from pipeline.geometry import transform_points, unit

Array = NDArray[np.float64]
#: A card's half side with its quiet zone, in printed sides: the marker plus a quarter each way.
HALF_CARD = 0.5 + 0.25
#: Closest a wing may come to the object or the floor, metres.
CLEARANCE = 0.003


def _panel(size: Array) -> tuple[int, list[int]] | None:
    """The thin axis and the two edge axes of a box that is a panel, else None."""
    thin = int(np.argmin(size))
    edges = [i for i in range(3) if i != thin]
    if size[thin] > 0.3 * min(size[i] for i in edges):
        return None
    return thin, edges


def _edge_places(size: Array, edges: list[int], marker: float) -> list[tuple[int, float, int, float]]:
    """(axis, sign, along, shift) of each spot on an edge: the edge normal to ``axis`` on the
    ``sign`` side, at ``shift`` along the other edge axis (the middle, and the thirds of a long edge)."""
    places = []
    for axis in edges:
        along = next(i for i in edges if i != axis)
        shifts = [0.0] + ([-size[along] / 3, size[along] / 3] if size[along] > 4 * marker else [])
        places += [(axis, sign, along, shift) for sign in (1.0, -1.0) for shift in shifts]
    return places


def tab_spots(size: Array, origin: Array, marker: float, outward: float) -> list[tuple[Array, Array]]:
    """(centre, normal) of the tabs of a box of ``size`` at ``origin`` (a panel; none for a box
    that is no panel), standing out on its ``outward`` side (+1 or -1 along its thin axis: away
    from the object, where a card hides nothing)."""
    panel = _panel(size)
    if panel is None:
        return []
    thin, edges = panel
    stand_off = size[thin] / 2 + 0.005 + marker * HALF_CARD
    spots = []
    for axis, sign, along, shift in _edge_places(size, edges, marker):
        normal = np.zeros(3)
        normal[axis] = sign
        local = normal * (size[axis] / 2 + 0.001)
        local[thin] = outward * stand_off
        local[along] = shift
        spots.append((transform_points(origin, local), origin[:3, :3] @ normal))
    return spots


def wing_spots(size: Array, origin: Array, marker: float, outward: float) -> list[tuple[Array, Array]]:
    """(centre, normal) of the wings of a panel: in the plane of its ``outward`` face, 5 mm
    beyond each edge, facing where that face does; none for a box that is no panel."""
    panel = _panel(size)
    if panel is None:
        return []
    thin, edges = panel
    normal = np.zeros(3)
    normal[thin] = outward
    spots = []
    for axis, sign, along, shift in _edge_places(size, edges, marker):
        local = normal * (size[thin] / 2 + 0.001)
        local[axis] = sign * (size[axis] / 2 + 0.005 + marker * HALF_CARD)
        local[along] = shift
        spots.append((transform_points(origin, local), origin[:3, :3] @ normal))
    return spots


def card_grid(center: Array, normal: Array, side: float, count: int = 5) -> Array:
    """(count², 3) points spread over a card of printed ``side``, its quiet zone included."""
    u = unit(np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0]))
    v = np.cross(normal, u)
    steps = np.linspace(-1.0, 1.0, count) * side * HALF_CARD
    return np.array([center + a * u + b * v for a in steps for b in steps])


def stays_clear(
    points: Array,
    world_from_link: list[Array],
    surfaces: list[o3d.t.geometry.RaycastingScene],
    floor: float,
) -> bool:
    """Whether a card's ``points`` keep ``CLEARANCE`` from the object's ``surfaces`` and above
    the ``floor`` (world z) in every pose of their link (one scene per pose): a card that
    would cut through a panel or the floor is refused."""
    for pose, scene in zip(world_from_link, surfaces, strict=True):
        world = transform_points(pose, points)
        if world[:, 2].min() < floor + CLEARANCE:
            return False
        query = o3d.core.Tensor.from_numpy(world.astype(np.float32))
        if float(scene.compute_distance(query).numpy().min()) < CLEARANCE:
            return False
    return True


def crosses_sight(square: Array, targets: Array, eyes: Array) -> bool:
    """Whether a card, whose printed ``square`` has world corners in OpenCV order, crosses
    (its quiet zone included) a sight line from one of the ``eyes`` (cameras' centres) to one
    of the ``targets`` (world points)."""
    center = square.mean(axis=0)
    right, up = square[1] - square[0], square[0] - square[3]  # each one printed side long
    normal = np.cross(right, up)
    for eye in eyes:
        rays = targets - eye
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((center - eye) @ normal) / (rays @ normal)  # NaN or inf: a ray in the card's plane
        hit = eye + t[:, None] * rays - center
        inside = (np.abs(hit @ right) / (right @ right) <= HALF_CARD) & (
            np.abs(hit @ up) / (up @ up) <= HALF_CARD
        )
        if ((t > 0) & (t < 0.999) & inside).any():
            return True
    return False
