"""A joint's axis refined on the marker corners themselves.

The pose fit sees one pose per frame, each from whichever of the part's markers are seen; when
that set changes (markers turning out of view as a flap opens) the poses jump by the error of
the layout between the two sets, and the hinge shifts. Here every corner is its own unknown
point at state 0 in the base frame, every frame its own state, and one axis moves them all:
a bundle adjustment (scipy ``least_squares``, robust loss) started from the pose fit. No marker
set is preferred, and a marker seen in few frames weighs by the corners it gives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares
from scipy.sparse import lil_matrix
from scipy.spatial.transform import Rotation

from pipeline.geometry import nearest_point_on_line, unit

Array = NDArray[np.float64]


@dataclass(frozen=True)
class CornerObservations:
    """A part's marker corners in the base frame, flattened over frames and markers."""

    frame: NDArray[np.intp]
    """Index into the joint's states of each observed corner."""
    point: NDArray[np.intp]
    """Which unknown corner (marker id x corner) each observation is."""
    xyz: Array
    """The observed corner (N, 3), metres, base frame."""

    @property
    def points(self) -> int:
        """Number of distinct corners observed."""
        return int(self.point.max()) + 1 if self.point.size else 0


def observations(corners: list[dict[int, Array]]) -> CornerObservations:
    """``corners`` per state frame (marker id -> (4, 3) corners, base frame) as flat arrays."""
    ids = sorted({marker for seen in corners for marker in seen})
    index = {marker: k for k, marker in enumerate(ids)}
    frame: list[int] = []
    point: list[int] = []
    xyz: list[Array] = []
    for t, seen in enumerate(corners):
        for marker, four in seen.items():
            frame.extend([t] * len(four))
            point.extend(4 * index[marker] + k for k in range(len(four)))
            xyz.append(np.asarray(four, np.float64))
    empty = np.zeros((0, 3))
    return CornerObservations(
        np.asarray(frame, np.intp), np.asarray(point, np.intp), np.concatenate(xyz) if xyz else empty
    )


def _basis(direction: Array) -> tuple[Array, Array]:
    """Two unit vectors perpendicular to ``direction`` and to each other."""
    helper = np.eye(3)[int(np.argmin(np.abs(direction)))]
    first = unit(np.cross(direction, helper))
    return first, np.cross(direction, first)


def _moved(model: str, direction: Array, position: Array, states: Array, rest: Array) -> Array:
    """Where each rest point (N, 3) lies at its own state (N,)."""
    if model == "prismatic":
        return rest + states[:, None] * direction
    turn = Rotation.from_rotvec(states[:, None] * direction[None, :])
    return turn.apply(rest - position) + position


def _sparsity(seen: CornerObservations, free: NDArray[np.intp]) -> lil_matrix:
    """Which unknowns each residual depends on: the axis, its frame's state, its corner."""
    rows = 3 * len(seen.xyz)
    matrix = lil_matrix((rows, 4 + free.size + 3 * seen.points), dtype=np.int8)
    slot = {int(t): 4 + k for k, t in enumerate(free)}
    for i, (t, p) in enumerate(zip(seen.frame, seen.point, strict=True)):
        block = slice(3 * i, 3 * i + 3)
        matrix[block, 0:4] = 1
        if int(t) in slot:
            matrix[block, slot[int(t)]] = 1
        first = 4 + free.size + 3 * int(p)
        matrix[block, first : first + 3] = 1
    return matrix


def refine_axis(
    model: str,
    direction: Array,
    position: Array,
    states: Array,
    seen: CornerObservations,
    scale_m: float = 0.002,
) -> tuple[Array, Array]:
    """The axis (direction, a point on it) that best moves the observed corners, from the pose
    fit's ``direction``, ``position`` and per-frame ``states``; the pose fit's axis where there is
    too little to refine it (fewer than two observed frames).

    ``scale_m`` is where the robust loss (soft L1) stops counting residuals quadratically: a
    few triangulation errors, and marker corners misdetected by centimetres, barely pull."""
    frames = np.unique(seen.frame)
    if frames.size < 2:
        return direction, position
    direction = unit(direction)
    anchor_frame = int(frames[np.argmax(np.bincount(seen.frame)[frames])])  # fixes the states' gauge
    free = frames[frames != anchor_frame]
    u1, u2 = _basis(direction)
    rest = np.zeros((seen.points, 3))
    back = _moved(model, direction, position, -states[seen.frame], seen.xyz)
    np.add.at(rest, seen.point, back)
    rest /= np.bincount(seen.point, minlength=seen.points)[:, None]

    def unpack(x: Array) -> tuple[Array, Array, Array, Array]:
        turned = unit(direction + x[0] * u1 + x[1] * u2)
        point = position + x[2] * u1 + x[3] * u2
        frame_states = states.copy()
        frame_states[free] = x[4 : 4 + free.size]
        return turned, point, frame_states, x[4 + free.size :].reshape(-1, 3)

    def residuals(x: Array) -> Array:
        turned, point, frame_states, points = unpack(x)
        moved = _moved(model, turned, point, frame_states[seen.frame], points[seen.point])
        return (moved - seen.xyz).ravel()

    start = np.concatenate([np.zeros(4), states[free], rest.ravel()])
    solved = least_squares(
        residuals,
        start,
        jac_sparsity=_sparsity(seen, free),
        loss="soft_l1",
        f_scale=scale_m,
        method="trf",
    )
    turned, point, _, _ = unpack(solved.x)
    if model == "prismatic":
        return turned, position
    return turned, nearest_point_on_line(position, point, turned)
