"""ChArUco boards: detection, camera intrinsics from several views, board poses, stereo extrinsics."""

from __future__ import annotations

from dataclasses import dataclass, replace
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
    std: NDArray[np.float64]
    """Standard deviations of fx, fy, cx, cy from the fit's covariance, pixels: how far apart two
    equally good calibrations from the same views may land."""


def _grey(image: NDArray[np.uint8]) -> NDArray[np.uint8]:
    return image if image.ndim == 2 else np.asarray(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY), np.uint8)


def detect_corners(
    image: NDArray[np.uint8],
    spec: BoardSpec,
    camera: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    markers: tuple[Any, Any] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """The board's inner corners seen in ``image``: pixels (N, 2) and their ids (N,).

    With ``camera`` (K, distortion) each corner's starting guess is the board's corner projected
    from the pose the markers give, not a local homography, before the sub-pixel refinement;
    ``markers`` (corners, ids from ``ArucoDetector``) skips the marker detection.
    """
    detector = cv2.aruco.CharucoDetector(spec.board())
    if camera is not None:
        parameters = detector.getCharucoParameters()
        parameters.cameraMatrix, parameters.distCoeffs = (np.asarray(a, np.float64) for a in camera)
        detector.setCharucoParameters(parameters)
    if markers is None:
        corners, ids, _, _ = detector.detectBoard(_grey(image))
    else:
        corners, ids, _, _ = detector.detectBoard(
            _grey(image), markerCorners=markers[0], markerIds=markers[1]
        )
    if ids is None or len(ids) == 0:
        return np.empty((0, 2)), np.empty(0, dtype=np.int32)
    return np.asarray(corners, np.float64).reshape(-1, 2), np.asarray(ids, np.int32).reshape(-1)


def _object_points(spec: BoardSpec, ids: NDArray[np.int32]) -> NDArray[np.float64]:
    return np.asarray(spec.board().getChessboardCorners(), np.float64)[ids]


def calibrate(images: list[NDArray[np.uint8]], spec: BoardSpec, min_corners: int = 6) -> Calibration:
    """Intrinsics from views of the board, in two passes as OpenCV's ChArUco calibration sample does.

    The first pass calibrates on the marker corners alone; with that camera, each view's
    chessboard corners start from the board pose's projection (steadier than local homographies
    under distortion) and are refined sub-pixel; the second pass (``calibrateCameraExtended``)
    fits the intrinsics to those corners and reports their standard deviations.
    """
    board = spec.board()
    markers_only = cv2.aruco.Board(
        [np.asarray(square, np.float32) for square in board.getObjPoints()],
        board.getDictionary(),
        np.asarray(board.getIds(), np.int32),
    )
    marker_detector = cv2.aruco.ArucoDetector(board.getDictionary())
    views: list[tuple[NDArray[np.uint8], Any, Any]] = []
    marker_objects, marker_pixels = [], []
    for image in images:
        grey = _grey(image)
        corners, ids, _ = marker_detector.detectMarkers(grey)
        if ids is None or len(ids) < 2:  # a corner is interpolated between two markers
            continue
        objects, pixels = markers_only.matchImagePoints(corners, ids)
        views.append((grey, corners, ids))
        marker_objects.append(objects)
        marker_pixels.append(pixels)
    if len(views) < 3:
        raise ValueError(f"only {len(views)} of {len(images)} views show enough board markers (need 3)")
    size = (images[0].shape[1], images[0].shape[0])
    _, K0, distortion0, _, _ = cv2.calibrateCamera(marker_objects, marker_pixels, size, None, None)
    first_pass = (np.asarray(K0, np.float64), np.asarray(distortion0, np.float64))
    object_points, image_points = [], []
    for grey, corners, ids in views:
        pixels, corner_ids = detect_corners(grey, spec, first_pass, (corners, ids))
        if len(corner_ids) >= min_corners:
            object_points.append(_object_points(spec, corner_ids).astype(np.float32))
            image_points.append(pixels.astype(np.float32))
    if len(object_points) < 3:
        raise ValueError(
            f"only {len(object_points)} of {len(images)} views show >= {min_corners} board corners"
        )
    rms, K, distortion, _, _, std, _, _ = cv2.calibrateCameraExtended(  # flags 0: no guess is used
        object_points, image_points, size, np.eye(3), np.zeros(5)
    )
    return Calibration(
        np.asarray(K, np.float64),
        np.asarray(distortion, np.float64).reshape(-1)[:5],
        float(rms),
        len(object_points),
        np.asarray(std, np.float64).reshape(-1)[:4],
    )


def board_pose(
    image: NDArray[np.uint8],
    spec: BoardSpec,
    K: NDArray[np.float64],
    distortion: NDArray[np.float64],
    min_corners: int = 6,
) -> tuple[NDArray[np.float64], float] | None:
    """camera_from_board by PnP on the detected corners, and its RMS reprojection error; None if unseen."""
    corners, ids = detect_corners(image, spec, (K, distortion))
    if len(ids) < min_corners:
        return None
    points = _object_points(spec, ids)
    ok, rvec, tvec = cv2.solvePnP(points, corners, K, distortion, flags=cv2.SOLVEPNP_ITERATIVE)
    if not ok:
        return None
    projected, _ = cv2.projectPoints(points, rvec, tvec, K, distortion)
    error = float(np.sqrt(np.mean(np.sum((projected.reshape(-1, 2) - corners) ** 2, axis=1))))
    return make_transform(cv2.Rodrigues(rvec)[0], tvec.reshape(3)), error


def _shared_views(
    pairs: list[tuple[NDArray[np.uint8], NDArray[np.uint8]]], spec: BoardSpec, min_corners: int
) -> tuple[list[NDArray[np.float32]], list[NDArray[np.float32]], list[NDArray[np.float32]]]:
    """Board points and both cameras' corners of every view both see at least ``min_corners`` of."""
    board_points = np.asarray(spec.board().getChessboardCorners(), np.float64)
    objects, first, second = [], [], []
    for image1, image2 in pairs:
        corners1, ids1 = detect_corners(image1, spec)
        corners2, ids2 = detect_corners(image2, spec)
        common, at1, at2 = np.intersect1d(ids1, ids2, return_indices=True)
        if len(common) >= min_corners:
            objects.append(board_points[common].astype(np.float32))
            first.append(corners1[at1].astype(np.float32))
            second.append(corners2[at2].astype(np.float32))
    return objects, first, second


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
    objects, first, second = _shared_views(pairs, spec, min_corners)
    if len(objects) < 2 or not pairs:
        message = f"the board is seen by both cameras in only {len(objects)} view(s) (need 2)"
        turned = replace(spec, squares_x=spec.squares_y, squares_y=spec.squares_x)
        if spec.squares_x != spec.squares_y and len(_shared_views(pairs, turned, min_corners)[0]) >= 2:
            message += (
                f"; with squares_x {turned.squares_x} and squares_y {turned.squares_y} it is seen: the board"
                " looks transposed in rig.json (squares_x runs along the board's x as printed)"
            )
        raise ValueError(message)
    size = (pairs[0][0].shape[1], pairs[0][0].shape[0])
    rms, _, _, _, _, R, T, _, _ = cv2.stereoCalibrate(
        objects, first, second, K1, d1, K2, d2, size, flags=cv2.CALIB_FIX_INTRINSIC
    )
    return make_transform(R, np.asarray(T).reshape(3)), float(rms), len(objects)
