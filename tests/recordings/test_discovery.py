"""Cameras found by structure in the layouts people record, camera order stated and settable."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pipeline.cli import main
from pipeline.recordings.discovery import IMAGE, TopicProbe, match_cameras, order_cameras
from pipeline.recordings.formats import Recording, RecordingError
from pipeline.recordings.ingest import IngestConfig, find_cameras, ingest_recording
from pipeline.recordings.writers import RecordingWriter

INFO = "sensor_msgs/msg/CameraInfo"


def _image(topic: str, frame: str, encoding: str = "rgb8") -> TopicProbe:
    return TopicProbe(topic, IMAGE, frame, encoding)


def _info(topic: str, frame: str) -> TopicProbe:
    return TopicProbe(topic, INFO, frame)


def _realsense(ns: str) -> list[TopicProbe]:  # both cameras with the driver's default frame names
    colour, depth = "camera_color_optical_frame", "camera_depth_optical_frame"
    return [
        _image(f"{ns}/color/image_raw", colour),
        _info(f"{ns}/color/camera_info", colour),
        _image(f"{ns}/depth/image_rect_raw", depth, "16UC1"),
        _info(f"{ns}/depth/camera_info", depth),
        _image(f"{ns}/aligned_depth_to_color/image_raw", colour, "16UC1"),
        _info(f"{ns}/aligned_depth_to_color/camera_info", colour),
    ]


def _kinect(ns: str) -> list[TopicProbe]:
    rgb, depth = f"{ns}rgb_camera_link", f"{ns}depth_camera_link"
    return [
        _image(f"{ns}/rgb/image_raw", rgb, "bgra8"),
        _info(f"{ns}/rgb/camera_info", rgb),
        _image(f"{ns}/depth/image_raw", depth, "16UC1"),
        _info(f"{ns}/depth/camera_info", depth),
        _image(f"{ns}/ir/image_raw", depth, "mono16"),
        _image(f"{ns}/depth_to_rgb/image_raw", rgb, "16UC1"),
        _info(f"{ns}/depth_to_rgb/camera_info", rgb),
    ]


def _zed(ns: str) -> list[TopicProbe]:
    left, right = f"{ns}_left_camera_optical_frame", f"{ns}_right_camera_optical_frame"
    node = f"{ns}/zed_node"
    return [
        _image(f"{node}/rgb/image_rect_color", left, "bgra8"),
        _info(f"{node}/rgb/camera_info", left),
        _image(f"{node}/left/image_rect_color", left, "bgra8"),
        _info(f"{node}/left/camera_info", left),
        _image(f"{node}/right/image_rect_color", right, "bgra8"),
        _info(f"{node}/right/camera_info", right),
        _image(f"{node}/depth/depth_registered", left, "32FC1"),
    ]


def _rig(camera: str) -> list[TopicProbe]:
    frame = f"{camera}_optical"
    return [
        _image(f"/rig/{camera}/color/image", frame, "bgr8"),
        _image(f"/rig/{camera}/depth/image", frame, "16UC1"),
        _info(f"/rig/{camera}/color/camera_info", frame),
    ]


@pytest.mark.parametrize(
    ("probes", "expected"),
    [
        (
            _realsense("/camera1") + _realsense("/camera2"),
            [
                ("/camera1", "/camera1/aligned_depth_to_color/image_raw", "/camera1/color/camera_info"),
                ("/camera2", "/camera2/aligned_depth_to_color/image_raw", "/camera2/color/camera_info"),
            ],
        ),
        (
            _kinect("/k1") + _kinect("/k0"),
            [
                ("/k0", "/k0/depth_to_rgb/image_raw", "/k0/rgb/camera_info"),
                ("/k1", "/k1/depth_to_rgb/image_raw", "/k1/rgb/camera_info"),
            ],
        ),
        (
            _zed("/zed_b") + _zed("/zed_a"),
            [
                (
                    "/zed_a/zed_node",
                    "/zed_a/zed_node/depth/depth_registered",
                    "/zed_a/zed_node/rgb/camera_info",
                ),
                (
                    "/zed_b/zed_node",
                    "/zed_b/zed_node/depth/depth_registered",
                    "/zed_b/zed_node/rgb/camera_info",
                ),
            ],
        ),
        (
            [*_rig("cam_b"), *_rig("cam_a"), _image("/rig/overview/image", "overview")],
            [
                ("/rig/cam_a", "/rig/cam_a/depth/image", "/rig/cam_a/color/camera_info"),
                ("/rig/cam_b", "/rig/cam_b/depth/image", "/rig/cam_b/color/camera_info"),
            ],
        ),
        (
            _kinect(""),  # one camera, no namespace: matched by its frame
            [("/", "/depth_to_rgb/image_raw", "/rgb/camera_info")],
        ),
    ],
    ids=["realsense", "azure-kinect", "zed", "namespaced-rig", "kinect-alone"],
)
def test_vendor_layouts_are_found_without_naming_cameras(
    probes: list[TopicProbe], expected: list[tuple[str, str, str]]
) -> None:
    cameras = match_cameras(probes)
    assert [(c.root, c.depth, c.info) for c in cameras] == expected


def test_the_camera_order_is_settable_and_an_unknown_camera_named() -> None:
    cameras = match_cameras(_realsense("/camera1") + _realsense("/camera2"))
    swapped = order_cameras(cameras, ("/camera2", "/camera1/color/image_raw"), "rec.mcap")
    assert [c.root for c in swapped] == ["/camera2", "/camera1"]
    with pytest.raises(RecordingError, match=r"no camera \['/cam3'\].*/camera1 \(/camera1/color/image_raw\)"):
        order_cameras(cameras, ("/cam3", "/camera1"), "rec.mcap")


def _write(path: Path, layout: str) -> None:
    """A short recording of two cameras in a vendor's layout (Azure Kinect or the ZED's)."""
    K = np.array([[60.0, 0, 31.5], [0, 60.0, 23.5], [0, 0, 1]])
    rng = np.random.default_rng(0)
    with RecordingWriter(path, "mcap") as writer:
        for i in range(4):
            stamp = 1_000_000_000 + i * 66_666_667
            for ns in ("/left_cam", "/right_cam"):
                if layout == "kinect":
                    colour, depth, info, frame = (
                        f"{ns}/rgb/image_raw",
                        f"{ns}/depth_to_rgb/image_raw",
                        f"{ns}/rgb/camera_info",
                        f"{ns}_rgb",
                    )
                else:
                    node = f"{ns}/zed_node"
                    colour, depth, info, frame = (
                        f"{node}/rgb/image_rect_color",
                        f"{node}/depth/depth_registered",
                        f"{node}/rgb/camera_info",
                        f"{ns}_left",
                    )
                writer.write(info, writer.camera_info(stamp, frame, 64, 48, K, np.zeros(5)), stamp)
                rgb = rng.integers(0, 255, (48, 64, 3), dtype=np.uint8)
                writer.write(colour, writer.image(stamp, frame, rgb, "rgb8"), stamp)
                metres = rng.uniform(0.3, 3.0, (48, 64)).astype(np.float32)
                writer.write(depth, writer.image(stamp, frame, metres, "32FC1"), stamp)


@pytest.mark.parametrize("layout", ["kinect", "zed"])
def test_a_vendor_recording_is_ingested_and_inspected_without_naming_cameras(
    tmp_path: Path, layout: str, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / f"{layout}.mcap"
    _write(path, layout)
    with Recording(path) as recording:
        first, second = find_cameras(recording)
        assert first.image.startswith("/left_cam/") and second.image.startswith("/right_cam/")
        rows: list[dict[str, object]] = []
        report = ingest_recording(recording, IngestConfig(), rows.append, layout)
    assert report.frames == 4 and len(rows) == 4
    with Recording(path) as recording:
        swapped = find_cameras(
            recording, ("/right_cam" if layout == "kinect" else "/right_cam/zed_node", first.image)
        )
    assert swapped == (second, first)
    assert main(["inspect", str(path)]) == 0
    shown = capsys.readouterr().out
    assert "2 RGB-D camera(s)" in shown and "camera 1 /left_cam" in shown and "15.00" in shown  # 15 Hz


def test_a_recording_with_one_camera_is_refused_listing_what_was_found(tmp_path: Path) -> None:
    path = tmp_path / "one.mcap"
    K = np.eye(3) * 60
    K[2, 2] = 1
    with RecordingWriter(path, "mcap") as writer:
        writer.write("/cam/color/camera_info", writer.camera_info(1, "f", 64, 48, K, np.zeros(5)), 1)
        black, flat = np.zeros((48, 64, 3), np.uint8), np.ones((48, 64), np.uint16)
        writer.write("/cam/color/image_raw", writer.image(1, "f", black, "rgb8"), 1)
        writer.write("/cam/depth/image_raw", writer.image(1, "f", flat, "16UC1"), 1)
    refused = r"(?s)found 1 RGB-D camera.*camera 1 /cam: /cam/color/image_raw \| /cam/depth/image_raw"
    with Recording(path) as recording, pytest.raises(RecordingError, match=refused):
        find_cameras(recording)
