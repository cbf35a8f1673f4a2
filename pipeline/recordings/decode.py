"""ROS camera messages to NumPy: images (colour and depth) and camera models."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from pipeline.geometry import make_transform

#: Colour encodings decoded to RGB (channels, reorder).
COLOUR_ENCODINGS = {
    "rgb8": (3, [0, 1, 2]),
    "bgr8": (3, [2, 1, 0]),
    "rgba8": (4, [0, 1, 2]),
    "bgra8": (4, [2, 1, 0]),
    "mono8": (1, [0, 0, 0]),
}
#: Depth encodings: (dtype, metres per unit).
DEPTH_ENCODINGS: dict[str, tuple[np.dtype[Any], float]] = {
    "16UC1": (np.dtype("<u2"), 0.001),
    "mono16": (np.dtype("<u2"), 0.001),
    "32FC1": (np.dtype("<f4"), 1.0),
}


class DecodeError(ValueError):
    """A message cannot be decoded (unknown encoding, wrong size)."""


def stamp_ns(message: Any) -> int:
    """The header stamp of a message in nanoseconds."""
    stamp = message.header.stamp
    seconds = getattr(stamp, "sec", getattr(stamp, "secs", 0))
    nanoseconds = getattr(stamp, "nanosec", getattr(stamp, "nsecs", 0))
    return int(seconds) * 1_000_000_000 + int(nanoseconds)


def _pixels(message: Any, dtype: np.dtype, channels: int) -> NDArray[Any]:
    data = np.frombuffer(
        bytes(message.data) if not isinstance(message.data, np.ndarray) else message.data, dtype=np.uint8
    )
    height, width, step = int(message.height), int(message.width), int(message.step)
    row = width * channels * dtype.itemsize
    if step < row or data.size != step * height:
        raise DecodeError(
            f"{message.encoding} image {width}x{height}: {data.size} bytes, step {step}: expected "
            f"step x height = {step * height} bytes and a step of at least {row}"
        )
    dtype = dtype.newbyteorder(">") if getattr(message, "is_bigendian", 0) and dtype.itemsize > 1 else dtype
    if step == row:  # no row padding: a view of the message's buffer, no copy
        return data[: step * height].view(dtype).reshape(height, width, channels)
    rows = data[: step * height].reshape(height, step)[:, :row]
    return np.ascontiguousarray(rows).view(dtype).reshape(height, width, channels)


def is_depth(message: Any) -> bool:
    """Whether an Image message holds depth."""
    return str(message.encoding) in DEPTH_ENCODINGS


def colour_image(message: Any) -> NDArray[np.uint8]:
    """An RGB uint8 (height, width, 3) image from an Image message."""
    encoding = str(message.encoding)
    if encoding not in COLOUR_ENCODINGS:
        raise DecodeError(f"unknown colour encoding {encoding!r} (known: {', '.join(COLOUR_ENCODINGS)})")
    channels, order = COLOUR_ENCODINGS[encoding]
    pixels = _pixels(message, np.dtype(np.uint8), channels)
    if channels == 3 and order == [0, 1, 2]:
        return pixels  # rgb8 as stored
    return np.ascontiguousarray(pixels[..., order])


def depth_millimetres(message: Any) -> NDArray[np.uint16]:
    """Depth in millimetres (height, width) as uint16, 0 where invalid: 16UC1 as stored (a view,
    no copy), 32FC1 metres rounded to the millimetre (0 beyond 65.535 m)."""
    encoding = str(message.encoding)
    if encoding not in DEPTH_ENCODINGS:
        raise DecodeError(f"unknown depth encoding {encoding!r} (known: {', '.join(DEPTH_ENCODINGS)})")
    dtype, scale = DEPTH_ENCODINGS[encoding]
    pixels = _pixels(message, dtype, 1)[..., 0]
    if dtype == np.dtype("<u2"):
        return pixels
    millimetres = np.nan_to_num(pixels.astype(np.float64) * (scale * 1000.0), nan=0.0, posinf=0.0, neginf=0.0)
    millimetres[(millimetres < 0) | (millimetres > 65535)] = 0.0
    return np.round(millimetres).astype(np.uint16)


@dataclass(frozen=True)
class CameraModel:
    """A pinhole camera with plumb_bob distortion, as a CameraInfo message gives it."""

    width: int
    """Image width, pixels."""
    height: int
    """Image height, pixels."""
    K: NDArray[np.float64]
    """3x3 intrinsic matrix."""
    distortion: NDArray[np.float64]
    """k1 k2 p1 p2 k3 (zeros when the message gives none)."""
    frame_id: str
    """The optical frame the images are in."""


def camera_model(message: Any) -> CameraModel:
    """The camera model of a CameraInfo message (ROS 1 ``K``/``D`` or ROS 2 ``k``/``d``)."""
    k = np.asarray(getattr(message, "k", getattr(message, "K", None)), dtype=np.float64)
    d = np.asarray(getattr(message, "d", getattr(message, "D", [])), dtype=np.float64)
    if k.size != 9 or not np.isfinite(k).all() or k[0] <= 0:
        raise DecodeError(f"CameraInfo without a valid K: {k.tolist()}")
    distortion = np.zeros(5)
    distortion[: min(5, d.size)] = d[:5]
    return CameraModel(
        int(message.width), int(message.height), k.reshape(3, 3), distortion, str(message.header.frame_id)
    )


def transforms(message: Any) -> list[tuple[str, str, NDArray[np.float64]]]:
    """(parent, child, parent_from_child) of every transform in a TFMessage."""
    found = []
    for item in message.transforms:
        t, q = item.transform.translation, item.transform.rotation
        matrix = make_transform(Rotation.from_quat([q.x, q.y, q.z, q.w]), [t.x, t.y, t.z])
        found.append((str(item.header.frame_id), str(item.child_frame_id), matrix))
    return found
