"""Rigid transforms as 4x4 matrices, built on scipy's rotations."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from pipeline.geometry.lines import unit

Array = NDArray[np.float64]


def make_transform(rotation: Rotation | ArrayLike, translation: ArrayLike) -> Array:
    """4x4 transforms from rotations (scipy ``Rotation`` or matrices) and translations.

    Stacks broadcast: N rotations and N translations give (N, 4, 4).
    """
    matrix = rotation.as_matrix() if isinstance(rotation, Rotation) else np.asarray(rotation, float)
    t = np.asarray(translation, dtype=np.float64)
    shape = np.broadcast_shapes(matrix.shape[:-2], t.shape[:-1])
    out = np.zeros((*shape, 4, 4))
    out[..., :3, :3] = matrix
    out[..., :3, 3] = t
    out[..., 3, 3] = 1.0
    return out


def gravity_rotation(up: ArrayLike) -> Array:
    """(3, 3) rotation whose rows are a frame with z along ``up`` and x the old x made
    perpendicular to it (old z where x is along ``up``): turns vectors into a gravity-aligned frame."""
    z = unit(up)
    x = np.array([1.0, 0.0, 0.0]) - z * z[0]
    if np.linalg.norm(x) < 1e-6:
        x = np.array([0.0, 0.0, 1.0]) - z * z[2]
    x = unit(x)
    return np.stack([x, np.cross(z, x), z])


def gravity_frame(world_from_camera: ArrayLike | None) -> Array:
    """(3, 3) rotation from a camera frame to a frame whose z is up (world z of the
    ``world_from_camera`` pose) and whose x is the camera's x made horizontal; the camera's -y
    is up when no pose is known (None, or an identity pose: one nobody knew)."""
    up = np.array([0.0, -1.0, 0.0])
    if world_from_camera is not None:
        pose = np.asarray(world_from_camera, np.float64).reshape(4, 4)
        if not np.allclose(pose[:3, :3], np.eye(3)):
            up = pose[:3, :3].T @ np.array([0.0, 0.0, 1.0])
    return gravity_rotation(up)


def invert(transform: ArrayLike) -> Array:
    """Inverse of rigid transforms (..., 4, 4)."""
    T = np.asarray(transform, dtype=np.float64)
    R = T[..., :3, :3]
    Rt = np.swapaxes(R, -1, -2)
    return make_transform(Rt, -np.einsum("...ij,...j->...i", Rt, T[..., :3, 3]))


def transform_points(transform: ArrayLike, points: ArrayLike) -> Array:
    """Apply a 4x4 transform to points (..., 3)."""
    T = np.asarray(transform, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64)
    return p @ T[:3, :3].T + T[:3, 3]


def rotation_about_axis(direction: ArrayLike, point: ArrayLike, angles: ArrayLike) -> Array:
    """Transforms (N, 4, 4) rotating by ``angles`` (rad) about the line through ``point``."""
    d = unit(direction)
    q = np.atleast_1d(np.asarray(angles, dtype=np.float64))
    R = Rotation.from_rotvec(q[:, None] * d[None, :]).as_matrix()
    p = np.asarray(point, dtype=np.float64)
    return make_transform(R, p - R @ p)


def rigid_fit(source: ArrayLike, target: ArrayLike) -> tuple[Array, Array]:
    """target_from_source (4x4) minimising squared distances (Kabsch, scipy), and each point's residual."""
    src, dst = np.asarray(source, np.float64), np.asarray(target, np.float64)
    cs, ct = src.mean(axis=0), dst.mean(axis=0)
    rotation, _ = Rotation.align_vectors(dst - ct, src - cs)
    transform = make_transform(rotation, ct - rotation.apply(cs))
    return transform, np.linalg.norm(transform_points(transform, src) - dst, axis=1)
