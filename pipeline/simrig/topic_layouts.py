"""How camera drivers name and encode their topics, for the recorder to write as they do.

The layouts are those of the drivers' default launch files for two cameras: RealSense
(``realsense2_camera``, rgb8 colour, 16UC1 depth in millimetres), Azure Kinect
(``Azure_Kinect_ROS_Driver``, bgra8, 16UC1), ZED (``zed_wrapper``, bgra8, 32FC1 depth in
metres, NaN where unknown) and a rig of one's own under one namespace (bgr8, 32FC1).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class TopicLayout:
    """One driver's topics for camera ``k`` (1 or 2; ``{k}`` a digit, ``{n}`` a letter)."""

    image: str
    """Colour image topic."""
    depth: str
    """Depth image topic, registered to the colour image."""
    info: str
    """CameraInfo topic of the colour image."""
    frame: str
    """``frame_id`` of the colour image and of the registered depth."""
    colour_encoding: str
    """rgb8, bgr8 or bgra8."""
    depth_encoding: str
    """16UC1 (millimetres, 0 unknown) or 32FC1 (metres, NaN unknown)."""

    def topics(self, k: int) -> dict[str, str]:
        """Camera ``k``'s image, depth and info topics and its frame."""
        names = {"image": self.image, "depth": self.depth, "info": self.info, "frame": self.frame}
        return {key: value.format(k=k, n="ab"[k - 1]) for key, value in names.items()}

    def colour(self, rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """An RGB image (h, w, 3) in this layout's colour encoding."""
        if self.colour_encoding == "rgb8":
            return rgb
        bgr = rgb[..., ::-1]
        if self.colour_encoding == "bgr8":
            return np.ascontiguousarray(bgr)
        alpha = np.full((*rgb.shape[:2], 1), 255, np.uint8)
        return np.concatenate([bgr, alpha], axis=2)

    def depth_image(self, millimetres: NDArray[np.uint16]) -> NDArray[Any]:
        """A depth image (h, w) of uint16 millimetres in this layout's depth encoding."""
        if self.depth_encoding == "16UC1":
            return millimetres
        metres = millimetres.astype(np.float32) / np.float32(1000.0)
        return np.where(millimetres > 0, metres, np.float32(np.nan)).astype(np.float32)


LAYOUTS: dict[str, TopicLayout] = {
    "realsense": TopicLayout(
        "/camera{k}/color/image_raw",
        "/camera{k}/aligned_depth_to_color/image_raw",
        "/camera{k}/color/camera_info",
        "camera{k}_color_optical_frame",
        "rgb8",
        "16UC1",
    ),
    "azure_kinect": TopicLayout(
        "/k4a_{k}/rgb/image_raw",
        "/k4a_{k}/depth_to_rgb/image_raw",
        "/k4a_{k}/rgb/camera_info",
        "k4a_{k}_rgb_camera_link",
        "bgra8",
        "16UC1",
    ),
    "zed": TopicLayout(
        "/zed{k}/zed_node/rgb/image_rect_color",
        "/zed{k}/zed_node/depth/depth_registered",
        "/zed{k}/zed_node/rgb/camera_info",
        "zed{k}_left_camera_optical_frame",
        "bgra8",
        "32FC1",
    ),
    "namespaced": TopicLayout(
        "/rig/cam_{n}/color/image",
        "/rig/cam_{n}/depth/image",
        "/rig/cam_{n}/color/camera_info",
        "rig_cam_{n}_optical",
        "bgr8",
        "32FC1",
    ),
}


def check_layout(name: str) -> str:
    """``name`` if it is a known layout; else a ValueError listing the known ones."""
    if name not in LAYOUTS:
        raise ValueError(f"unknown topic layout {name!r} (known: {', '.join(LAYOUTS)})")
    return name
