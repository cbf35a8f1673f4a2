"""Markers seen by both cameras, triangulated into camera 1's frame."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from pipeline.calibration.aruco import detect_markers
from pipeline.geometry import make_transform, transform_points

Array = NDArray[np.float64]


@dataclass(frozen=True)
class StereoCameras:
    """Intrinsics of both cameras and camera2_from_camera1."""

    K1: Array
    d1: Array
    K2: Array
    d2: Array
    camera2_from_camera1: Array

    def projections(self) -> tuple[Array, Array]:
        """Projection matrices of normalised (undistorted) coordinates: [I|0] and [R|t]."""
        return np.hstack([np.eye(3), np.zeros((3, 1))]), self.camera2_from_camera1[:3, :]


@dataclass
class FrameMarkers:
    """What one stereo frame shows of the markers."""

    points: dict[int, Array]
    """Marker id -> triangulated corners (4, 3), camera-1 frame, metres (seen by both cameras)."""
    pixels: tuple[dict[int, Array], dict[int, Array]]
    """Detected corners (4, 2) per camera, id -> pixels."""
    reprojection: dict[int, float]
    """Marker id -> RMS reprojection error of its triangulated corners, pixels."""


def _normalised(pixels: Array, K: Array, d: Array) -> Array:
    return np.asarray(
        cv2.undistortPoints(pixels.reshape(-1, 1, 2).astype(np.float64), K, d), np.float64
    ).reshape(-1, 2)


def _reprojection(corners: Array, pixels: tuple[Array, Array], cameras: StereoCameras) -> Array:
    """Residuals (16,) of ``corners`` (camera 1) projected into both cameras against their pixels."""
    R, t = cameras.camera2_from_camera1[:3, :3], cameras.camera2_from_camera1[:3, 3]
    back1 = cv2.projectPoints(corners, np.zeros(3), np.zeros(3), cameras.K1, cameras.d1)[0].reshape(-1, 2)
    back2 = cv2.projectPoints(corners, cv2.Rodrigues(R)[0], t, cameras.K2, cameras.d2)[0].reshape(-1, 2)
    return np.concatenate([(back1 - pixels[0]).ravel(), (back2 - pixels[1]).ravel()])


def fit_points(points: Array, pixels: tuple[Array, Array], cameras: StereoCameras, start: Array) -> Array:
    """camera1_from_points: the pose of rigid ``points`` whose projections best match both
    cameras' ``pixels`` (rows matching), refined from ``start`` by scipy's ``least_squares``.

    This is the maximum-likelihood pose under pixel noise. A rigid fit in 3-D weighs every
    triangulated coordinate alike, though depth along a 0.3 m baseline is several times less
    certain than position across the view.
    """

    def residuals(x: Array) -> Array:
        pose = make_transform(Rotation.from_rotvec(x[:3]), x[3:])
        return _reprojection(transform_points(pose, points), pixels, cameras)

    x0 = np.concatenate([Rotation.from_matrix(start[:3, :3]).as_rotvec(), start[:3, 3]])
    solution = least_squares(residuals, x0, method="lm", x_scale="jac")
    return make_transform(Rotation.from_rotvec(solution.x[:3]), solution.x[3:])


def triangulate_frame(
    rgb1: NDArray[np.uint8],
    rgb2: NDArray[np.uint8],
    cameras: StereoCameras,
    dictionary: str,
    max_reprojection_px: float = 2.0,
) -> FrameMarkers:
    """Detect markers in both images (sub-pixel corners) and triangulate those seen by both.

    Each corner is triangulated alone: a square of the printed size fitted to each marker
    would err in its tilt as a whole, which moves hinge positions more than the corners'
    own noise does (reports/experiments.md)."""
    first, second = detect_markers(rgb1, dictionary), detect_markers(rgb2, dictionary)
    common = sorted(set(first) & set(second))
    points: dict[int, Array] = {}
    errors: dict[int, float] = {}
    if common:
        n1 = np.concatenate([_normalised(first[i], cameras.K1, cameras.d1) for i in common])
        n2 = np.concatenate([_normalised(second[i], cameras.K2, cameras.d2) for i in common])
        P1, P2 = cameras.projections()
        homogeneous = cv2.triangulatePoints(P1, P2, n1.T, n2.T)
        xyz = (homogeneous[:3] / homogeneous[3]).T
        for k, marker_id in enumerate(common):
            corners = xyz[4 * k : 4 * k + 4]
            if (corners[:, 2] <= 0).any():
                continue
            pixels = (first[marker_id], second[marker_id])
            error = float(np.sqrt(np.mean(_reprojection(corners, pixels, cameras).reshape(-1, 2) ** 2) * 2))
            if error <= max_reprojection_px:
                points[marker_id], errors[marker_id] = corners, error
    return FrameMarkers(points, (first, second), errors)
