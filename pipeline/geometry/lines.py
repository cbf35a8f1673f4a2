"""Axes as lines: sign-invariant angles, point-to-line distances, nearest points."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def unit(vector: ArrayLike, axis: int = -1) -> Array:
    """``vector`` scaled to unit length along ``axis``; raises on a zero vector."""
    v = np.asarray(vector, dtype=np.float64)
    norm = np.linalg.norm(v, axis=axis, keepdims=True)
    if np.any(norm == 0.0):
        raise ValueError("cannot normalise a zero vector")
    return v / norm


def axis_angle_deg(a: ArrayLike, b: ArrayLike) -> Array:
    """Angle in degrees between axis directions, sign-invariant: in [0, 90].

    Works on (3,) vectors or stacks (..., 3); the inputs need not be unit length.
    """
    cosine = np.abs(np.sum(unit(a) * unit(b), axis=-1))
    return np.degrees(np.arccos(np.clip(cosine, 0.0, 1.0)))


def nearest_point_on_line(point: ArrayLike, line_point: ArrayLike, line_direction: ArrayLike) -> Array:
    """The point of the line (through ``line_point`` along ``line_direction``) nearest ``point``."""
    d = unit(line_direction)
    p0 = np.asarray(line_point, dtype=np.float64)
    offset = np.asarray(point, dtype=np.float64) - p0
    return p0 + np.sum(offset * d, axis=-1, keepdims=True) * d


def point_line_distance(point: ArrayLike, line_point: ArrayLike, line_direction: ArrayLike) -> Array:
    """Distance from ``point`` to the line through ``line_point`` along ``line_direction``."""
    d = unit(line_direction)
    offset = np.asarray(point, dtype=np.float64) - np.asarray(line_point, dtype=np.float64)
    return np.linalg.norm(np.cross(offset, d), axis=-1)
