"""ArUco marker detection with sub-pixel corners (OpenCV 5 ``ArucoDetector``)."""

from __future__ import annotations

from functools import cache

import cv2
import numpy as np
from numpy.typing import NDArray


@cache
def dictionary(name: str) -> cv2.aruco.Dictionary:
    """A predefined ArUco dictionary by name, e.g. ``DICT_4X4_50``."""
    if not hasattr(cv2.aruco, name):
        raise ValueError(f"unknown ArUco dictionary {name!r}")
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))


#: Sub-pixel corner window as a share of the marker's module (bit cell), OpenCV's
#: ``relativeCornerRefinmentWinSize``; its default 0.3 leaves a 1 px window on an 18 px marker.
#: 0.5 took the triangulated corners' median error on 4-6 cm markers from 2.5 to 1.4 mm
#: (reports/experiments.md) and keeps OpenCV's own test images within its 1 px.
RELATIVE_CORNER_WINDOW = 0.5


def detector(name: str, refine: str = "subpix") -> cv2.aruco.ArucoDetector:
    """A detector for dictionary ``name``; ``refine``: subpix (default, its window
    ``RELATIVE_CORNER_WINDOW`` of a module, at most 5 px), contour, apriltag or none."""
    parameters = cv2.aruco.DetectorParameters()
    parameters.relativeCornerRefinmentWinSize = RELATIVE_CORNER_WINDOW
    methods = {
        "none": cv2.aruco.CORNER_REFINE_NONE,
        "subpix": cv2.aruco.CORNER_REFINE_SUBPIX,
        "contour": cv2.aruco.CORNER_REFINE_CONTOUR,
        "apriltag": cv2.aruco.CORNER_REFINE_APRILTAG,
    }
    parameters.cornerRefinementMethod = methods[refine]
    return cv2.aruco.ArucoDetector(dictionary(name), parameters)


def detect_markers(
    image: NDArray[np.uint8], name: str, refine: str = "subpix"
) -> dict[int, NDArray[np.float64]]:
    """Marker id -> its 4 corners (4, 2) in pixels, OpenCV order (top-left first, clockwise)."""
    grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    corners, ids, _ = detector(name, refine).detectMarkers(grey)
    if ids is None:
        return {}
    return {
        int(i): np.asarray(c, dtype=np.float64).reshape(4, 2)
        for i, c in zip(ids.reshape(-1), corners, strict=True)
    }


def marker_image(name: str, marker_id: int, pixels: int, border_bits: int = 1) -> NDArray[np.uint8]:
    """The printable image of one marker (grey, ``pixels`` square, no quiet zone)."""
    return np.asarray(
        cv2.aruco.generateImageMarker(dictionary(name), marker_id, pixels, borderBits=border_bits), np.uint8
    )
