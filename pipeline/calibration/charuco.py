"""ChArUco boards: detection, camera intrinsics from several views, board poses, stereo extrinsics."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from pipeline.calibration.aruco import dictionary
from pipeline.geometry import make_transform


@dataclass(frozen=True)
class BoardSpec:
    """A ChArUco board."""

    squares_x: int = 5
    """Squares along x."""
    squares_y: int = 7
    """Squares along y."""
    square_length: float = 0.04
    """Side of a chessboard square, metres."""
    marker_length: float = 0.02
    """Side of a marker, metres."""
    dictionary: str = "DICT_6X6_250"
    """ArUco dictionary of its markers."""

    def board(self) -> cv2.aruco.CharucoBoard:
        """The OpenCV board object."""
        return cv2.aruco.CharucoBoard(
            (self.squares_x, self.squares_y),
            self.square_length,
            self.marker_length,
            dictionary(self.dictionary),
        )

    def image(self, pixels_per_square: int = 100) -> NDArray[np.uint8]:
        """The board as a printable grey image."""
        size = (self.squares_x * pixels_per_square, self.squares_y * pixels_per_square)
        return np.asarray(self.board().generateImage(size, marginSize=0, borderBits=1), dtype=np.uint8)


@dataclass(frozen=True)
class Calibration:
    """Intrinsics fitted to board views."""

    K: NDArray[np.float64]
    """3x3 camera matrix."""
    distortion: NDArray[np.float64]
    """k1 k2 p1 p2 k3."""
    rms: float
    """Root-mean-square reprojection error, pixels."""
    views: int
    """Views used."""


def detect_corners(
    image: NDArray[np.uint8], spec: BoardSpec
) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """The board's inner corners seen in ``image``: pixels (N, 2) and their ids (N,)."""
    grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    detector = cv2.aruco.CharucoDetector(spec.board())
    corners, ids, _, _ = detector.detectBoard(grey)
    if ids is None or len(ids) == 0:
        return np.empty((0, 2)), np.empty(0, dtype=np.int32)
    return np.asarray(corners, np.float64).reshape(-1, 2), np.asarray(ids, np.int32).reshape(-1)


def _object_points(spec: BoardSpec, ids: NDArray[np.int32]) -> NDArray[np.float64]:
    return np.asarray(spec.board().getChessboardCorners(), np.float64)[ids]


def calibrate(images: list[NDArray[np.uint8]], spec: BoardSpec, min_corners: int = 6) -> Calibration:
    """Intrinsics from views of the board (OpenCV's ``calibrateCamera``)."""
    object_points, image_points = [], []
    size: tuple[int, int] | None = None
    for image in images:
        size = (image.shape[1], image.shape[0])
        corners, ids = detect_corners(image, spec)
        if len(ids) >= min_corners:
            object_points.append(_object_points(spec, ids).astype(np.float32))
            image_points.append(corners.astype(np.float32))
    if len(object_points) < 3 or size is None:
        raise ValueError(
            f"only {len(object_points)} of {len(images)} views show >= {min_corners} board corners"
        )
    rms, K, distortion, _, _ = cv2.calibrateCamera(object_points, image_points, size, None, None)
    return Calibration(
        np.asarray(K, np.float64),
        np.asarray(distortion, np.float64).reshape(-1)[:5],
        float(rms),
        len(object_points),
    )


def board_pose(
    image: NDArray[np.uint8],
    spec: BoardSpec,
    K: NDArray[np.float64],
    distortion: NDArray[np.float64],
    min_corners: int = 6,
) -> tuple[NDArray[np.float64], float] | None:
    """camera_from_board by PnP on the detected corners, and its RMS reprojection error; None if unseen."""
    corners, ids = detect_corners(image, spec)
    if len(ids) < min_corners:
        return None
    points = _object_points(spec, ids)
    ok, rvec, tvec = cv2.solvePnP(points, corners, K, distortion, flags=cv2.SOLVEPNP_ITERATIVE)
    if not ok:
        return None
    projected, _ = cv2.projectPoints(points, rvec, tvec, K, distortion)
    error = float(np.sqrt(np.mean(np.sum((projected.reshape(-1, 2) - corners) ** 2, axis=1))))
    return make_transform(cv2.Rodrigues(rvec)[0], tvec.reshape(3)), error


def stereo_extrinsics(
    pairs: list[tuple[NDArray[np.uint8], NDArray[np.uint8]]],
    spec: BoardSpec,
    cameras: Any,
    min_corners: int = 6,
) -> tuple[NDArray[np.float64], float, int]:
    """camera2_from_camera1 from views of the board seen by both cameras (OpenCV ``stereoCalibrate``,
    intrinsics fixed: one joint fit over every shared corner, far steadier than averaging per-view poses).

    ``cameras`` is ((K1, d1), (K2, d2)). Returns the transform, the RMS reprojection error
    (px) and the number of views used.
    """
    (K1, d1), (K2, d2) = (tuple(np.array(a, np.float64) for a in camera) for camera in cameras)  # writable
    board_points = np.asarray(spec.board().getChessboardCorners(), np.float64)
    objects, first, second = [], [], []
    size: tuple[int, int] | None = None
    for image1, image2 in pairs:
        size = (image1.shape[1], image1.shape[0])
        corners1, ids1 = detect_corners(image1, spec)
        corners2, ids2 = detect_corners(image2, spec)
        common, at1, at2 = np.intersect1d(ids1, ids2, return_indices=True)
        if len(common) < min_corners:
            continue
        objects.append(board_points[common].astype(np.float32))
        first.append(corners1[at1].astype(np.float32))
        second.append(corners2[at2].astype(np.float32))
    if len(objects) < 2 or size is None:
        raise ValueError(f"the board is seen by both cameras in only {len(objects)} view(s) (need 2)")
    rms, _, _, _, _, R, T, _, _ = cv2.stereoCalibrate(
        objects, first, second, K1, d1, K2, d2, size, flags=cv2.CALIB_FIX_INTRINSIC
    )
    return make_transform(R, np.asarray(T).reshape(3)), float(rms), len(objects)
