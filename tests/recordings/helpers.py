"""A small stereo RGB-D recording in any of the four formats, for the recordings tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.geometry import make_transform
from pipeline.recordings.writers import RecordingWriter

K = np.array([[60.0, 0, 31.5], [0, 60.0, 23.5], [0, 0, 1]])


def write_stereo(
    path: Path,
    fmt: str,
    frames: int,
    jitter_ns: list[int],
    drop: set[int] = frozenset(),  # type: ignore[assignment]
) -> None:
    """Two 64x48 RGB-D cameras 0.3 m apart, ``frames`` frames at 15 Hz; camera 2's stamps
    shifted by ``jitter_ns`` and its frames ``drop`` left out."""
    with RecordingWriter(path, fmt) as writer:
        camera1_from_camera2 = make_transform(np.eye(3), [0.3, 0.0, 0.0])
        writer.write("/tf_static", writer.tf(0, [("cam1_optical", "cam2_optical", camera1_from_camera2)]), 1)
        rng = np.random.default_rng(0)
        for i in range(frames):
            for camera in (1, 2):
                if camera == 2 and i in drop:
                    continue
                stamp = 1_000_000_000 + i * 66_666_667 + (jitter_ns[i] if camera == 2 else 0)
                frame = f"cam{camera}_optical"
                rgb = rng.integers(0, 255, (48, 64, 3), dtype=np.uint8)
                depth = rng.integers(300, 3000, (48, 64), dtype=np.uint16)
                writer.write(
                    f"/cam{camera}/color/camera_info",
                    writer.camera_info(stamp, frame, 64, 48, K, np.zeros(5)),
                    stamp,
                )
                writer.write(f"/cam{camera}/color/image_raw", writer.image(stamp, frame, rgb, "rgb8"), stamp)
                writer.write(
                    f"/cam{camera}/depth/image_raw", writer.image(stamp, frame, depth, "16UC1"), stamp
                )
