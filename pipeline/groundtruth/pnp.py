"""A part's pose from one camera's view of its markers, the planar PnP ambiguity resolved.

Markers on one face of a part are coplanar, and a plane seen by one camera has two poses
that project almost alike (OpenCV's IPPE returns both): the wrong one flips the part's tilt
and, far from the camera, throws its position by metres. Both are kept, with the iterative
solution from the part's last pose; the one nearest that pose wins among those whose
reprojection error is within ``AMBIGUITY`` of the least, and one that jumps farther from it
than the part can move in the frames between is refused (a gap, not an outlier in the fit).
Without a last pose an ambiguous view is refused too: it is weak evidence, not a pose.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from pipeline.geometry import invert, make_transform

Array = NDArray[np.float64]

#: Two solutions whose reprojection errors are within this factor are alike: the view alone
#: cannot choose between them.
AMBIGUITY = 2.0
#: How far a part may move between two frames: metres and degrees, plus as much again per
#: frame between them, at most ``MAX_JUMP`` (a door swung fast at 15 Hz turns about 6° a frame).
JUMP_PER_FRAME = (0.03, 8.0)
JUMP_BASE = (0.05, 10.0)
MAX_JUMP = (0.5, 90.0)


def is_planar(points: Array, tolerance: float = 1e-3) -> bool:
    """Whether (N, 3) ``points`` lie on a plane, within ``tolerance`` of their extent."""
    centred = points - points.mean(axis=0)
    singular = np.linalg.svd(centred, compute_uv=False)
    return bool(singular[-1] <= tolerance * max(singular[0], 1e-12))


def _pose(rvec: Any, tvec: Any) -> Array:
    return make_transform(Rotation.from_rotvec(np.asarray(rvec).reshape(3)), np.asarray(tvec).reshape(3))


def _error(pose: Array, object_points: Array, image_points: Array, K: Array, d: Array) -> float:
    rvec = Rotation.from_matrix(pose[:3, :3]).as_rotvec()
    projected, _ = cv2.projectPoints(object_points, rvec, pose[:3, 3], K, d)
    return float(np.sqrt(np.mean(np.sum((projected.reshape(-1, 2) - image_points) ** 2, axis=1))))


def candidates(
    object_points: Array, image_points: Array, K: Array, d: Array, guess: Array | None
) -> list[tuple[Array, float]]:
    """(camera_from_object, RMS reprojection error in px) of every PnP solution: both IPPE
    solutions of a planar layout (else the iterative one from scratch), and the iterative one
    refined from ``guess`` when given."""
    found: list[Array] = []
    if is_planar(object_points) and len(object_points) >= 4:
        ippe = cv2.SOLVEPNP_IPPE
        count, rvecs, tvecs, _ = cv2.solvePnPGeneric(object_points, image_points, K, d, flags=ippe)
        found += [_pose(rvecs[i], tvecs[i]) for i in range(count)]
    elif guess is None:
        ok, rvec, tvec = cv2.solvePnP(object_points, image_points, K, d, flags=cv2.SOLVEPNP_ITERATIVE)
        if ok:
            found.append(_pose(rvec, tvec))
    if guess is not None:
        rvec0 = Rotation.from_matrix(guess[:3, :3]).as_rotvec().reshape(3, 1)
        tvec0 = guess[:3, 3].reshape(3, 1).copy()
        ok, rvec, tvec = cv2.solvePnP(
            object_points, image_points, K, d, rvec0, tvec0, True, flags=cv2.SOLVEPNP_ITERATIVE
        )
        if ok:
            found.append(_pose(rvec, tvec))
    in_front = [p for p in found if p[2, 3] > 0]
    return [(p, _error(p, object_points, image_points, K, d)) for p in in_front]


def jump(first: Array, second: Array) -> tuple[float, float]:
    """Translation (m) and rotation (°) between two poses of the same object."""
    relative = invert(first) @ second
    angle = float(np.degrees(Rotation.from_matrix(relative[:3, :3]).magnitude()))
    return float(np.linalg.norm(second[:3, 3] - first[:3, 3])), angle


def allowed_jump(frames_since: int) -> tuple[float, float]:
    """How far (m, °) a part may have moved since a pose ``frames_since`` frames ago."""
    return (
        min(JUMP_BASE[0] + JUMP_PER_FRAME[0] * frames_since, MAX_JUMP[0]),
        min(JUMP_BASE[1] + JUMP_PER_FRAME[1] * frames_since, MAX_JUMP[1]),
    )


def single_camera_pose(
    object_points: Array,
    image_points: Array,
    K: Array,
    d: Array,
    guess: Array | None = None,
    frames_since: int = 1,
) -> Array | None:
    """camera_from_object from one camera's view, or None where the view cannot tell (see the
    module's docstring); ``guess`` is the object's last pose in this camera's frame, seen
    ``frames_since`` frames before."""
    found = sorted(candidates(object_points, image_points, K, d, guess), key=lambda item: item[1])
    if not found:
        return None
    least = min(error for _, error in found)
    plausible = [pose for pose, error in found if error <= AMBIGUITY * max(least, 0.05)]
    if guess is None:
        distinct = [p for p in plausible if jump(plausible[0], p)[1] > 5.0]
        return plausible[0] if not distinct else None
    limit_m, limit_deg = allowed_jump(frames_since)
    near = [(p, jump(guess, p)) for p in plausible]
    near = [(p, (m, deg)) for p, (m, deg) in near if m <= limit_m and deg <= limit_deg]
    if not near:
        return None
    return min(near, key=lambda item: item[1][0] / limit_m + item[1][1] / limit_deg)[0]
