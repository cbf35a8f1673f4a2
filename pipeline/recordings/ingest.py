"""A recording to its frames: camera topics found, images decoded, the two cameras paired.

Streams the recording once (memory bounded by the pairing window, whatever its length) and
hands ``frame`` table rows to a callback. Camera topics are found by structure
(``pipeline.recordings.discovery``); params may order or name them instead.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from pydantic import ConfigDict

from pipeline.geometry import invert
from pipeline.recordings.decode import (
    CameraModel,
    camera_model,
    colour_image,
    depth_millimetres,
    stamp_ns,
)
from pipeline.recordings.decode import transforms as tf_transforms
from pipeline.recordings.discovery import IMAGE, describe, match_cameras, order_cameras, probe_topics
from pipeline.recordings.formats import Recording, RecordingError
from pipeline.recordings.pairing import NearestPairer

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class CameraTopics:
    """The three topics of one RGB-D camera."""

    __pydantic_config__ = ConfigDict(extra="forbid")  # params naming an unknown topic key are refused

    image: str
    """Colour image topic."""
    depth: str
    """Depth image topic (registered to the colour image)."""
    info: str
    """CameraInfo topic of the colour image."""


@dataclass(frozen=True)
class IngestConfig:
    """How a recording is read."""

    cameras: tuple[CameraTopics, CameraTopics] | None = None
    """Topics of camera 1 and camera 2; None: found by structure (``discovery``)."""
    camera_order: tuple[str, ...] | None = None
    """The found cameras' roots (or colour topics) in order, camera 1 first; None: by root."""
    pair_tolerance_ms: float = 10.0
    """Largest stamp difference between the two cameras' frames of a pair."""
    tf_topic: str = "/tf_static"
    """Where the cameras' extrinsics are published."""
    salvage_min_share: float | None = 0.5
    """A damaged recording is read as far as it can be (``salvage``) and kept when at least
    this share of it was; None: a damaged recording is refused."""


@dataclass
class IngestReport:
    """What happened to one recording."""

    recording: str
    kind: str = ""
    frames: int = 0
    unpaired: dict[str, int] = field(default_factory=dict)
    cameras: list[dict[str, str]] = field(default_factory=list)
    extrinsics_from: str = ""
    seconds: float = 0.0
    damage: dict[str, object] | None = None
    error: str | None = None


def find_cameras(
    recording: Recording, order: tuple[str, ...] | None = None
) -> tuple[CameraTopics, CameraTopics]:
    """The two cameras' topics, matched by structure (``discovery``), camera 1 first: in
    ``order`` (roots or colour topics) when given, else in the order of their roots."""
    cameras = order_cameras(match_cameras(probe_topics(recording)), order, str(recording.path))
    if len(cameras) != 2:
        images = [t for t, kind in recording.topic_types().items() if kind == IMAGE]
        found = describe(cameras) or "  none"
        raise RecordingError(
            recording.path,
            f"found {len(cameras)} RGB-D camera(s), not 2 (a colour Image with a depth Image and a "
            f"CameraInfo of its own):\n{found}\nImage topics: {images}; name the two cameras "
            "(ingest.camera_order or ingest.cameras; --cameras)",
        )
    first, second = (CameraTopics(c.image, c.depth, c.info) for c in cameras)
    return first, second


def _extrinsics(
    tree: dict[str, tuple[str, NDArray[np.float64]]], frame1: str, frame2: str
) -> NDArray[np.float64] | None:
    def to_root(frame: str) -> tuple[str, NDArray[np.float64]]:
        pose = np.eye(4)
        seen = set()
        while frame in tree and frame not in seen:
            seen.add(frame)
            parent, parent_from_child = tree[frame]
            pose = parent_from_child @ pose
            frame = parent
        return frame, pose

    root1, root_from_1 = to_root(frame1)
    root2, root_from_2 = to_root(frame2)
    if root1 != root2:
        return None
    return invert(root_from_2) @ root_from_1


def ingest_recording(
    recording: Recording,
    config: IngestConfig,
    write_row: Callable[[dict[str, Any]], None],
    recording_id: str,
) -> IngestReport:
    """Stream ``recording`` into ``frame`` rows; raises ``RecordingError`` when it cannot be read."""
    start = time.perf_counter()
    report = IngestReport(recording_id, recording.kind)
    cameras = config.cameras or find_cameras(recording, config.camera_order)
    report.cameras = [vars(c) for c in cameras]
    topic_role = {}
    for number, topics in enumerate(cameras):
        topic_role[topics.image] = (number, "image")
        topic_role[topics.depth] = (number, "depth")
        topic_role[topics.info] = (number, "info")
    models: list[CameraModel | None] = [None, None]
    tree: dict[str, tuple[str, NDArray[np.float64]]] = {}
    per_camera = [NearestPairer[Any, Any](1_000_000), NearestPairer[Any, Any](1_000_000)]  # colour-depth
    stereo = NearestPairer[Any, Any](int(config.pair_tolerance_ms * 1e6))
    index = 0

    def emit(s1: int, frame1: Any, s2: int, frame2: Any) -> None:
        nonlocal index
        if models[0] is None or models[1] is None:
            report.unpaired["no_camera_info"] = report.unpaired.get("no_camera_info", 0) + 1
            return
        if frame1[0].shape != frame2[0].shape:
            raise RecordingError(
                recording.path, f"the cameras' images differ in size: {frame1[0].shape} vs {frame2[0].shape}"
            )
        extrinsics = _extrinsics(tree, models[0].frame_id, models[1].frame_id)
        report.extrinsics_from = "tf_static" if extrinsics is not None else "none (identity)"
        write_row(
            {
                "recording_id": recording_id,
                "frame_index": index,
                "stamp_ns": np.array([s1, s2], np.int64),
                "rgb": np.stack([frame1[0], frame2[0]]),
                "depth": np.stack([frame1[1], frame2[1]]),
                "intrinsics": np.stack([models[0].K, models[1].K]),
                "distortion": np.stack([models[0].distortion, models[1].distortion]),
                "camera2_from_camera1": extrinsics if extrinsics is not None else np.eye(4),
            }
        )
        index += 1

    wanted = {*topic_role, config.tf_topic}
    for message in recording.messages(wanted):
        if message.topic == config.tf_topic:
            for parent, child, matrix in tf_transforms(message.data):
                tree[child] = (parent, matrix)
            continue
        camera, role = topic_role[message.topic]
        if role == "info":
            models[camera] = models[camera] or camera_model(message.data)
            continue
        stamp = stamp_ns(message.data)
        try:
            pairs = (
                per_camera[camera].push_a(stamp, colour_image(message.data))
                if role == "image"
                else per_camera[camera].push_b(stamp, depth_millimetres(message.data))
            )
        except ValueError as error:
            raise RecordingError(recording.path, f"{message.topic}: {error}") from error
        for s, rgb, _, depth in pairs:
            for pair in stereo.push_a(s, (rgb, depth)) if camera == 0 else stereo.push_b(s, (rgb, depth)):
                emit(*pair)
    for camera, pairer in enumerate(per_camera):
        for s, rgb, _, depth in pairer.finish():
            for pair in stereo.push_a(s, (rgb, depth)) if camera == 0 else stereo.push_b(s, (rgb, depth)):
                emit(*pair)
        report.unpaired[f"camera{camera + 1}_colour_without_depth"] = pairer.unpaired_a
        report.unpaired[f"camera{camera + 1}_depth_without_colour"] = pairer.unpaired_b
    for pair in stereo.finish():
        emit(*pair)
    report.unpaired["camera1_without_camera2"] = stereo.unpaired_a
    report.unpaired["camera2_without_camera1"] = stereo.unpaired_b
    report.frames = index
    report.seconds = time.perf_counter() - start
    if index == 0:
        raise RecordingError(recording.path, f"no stereo frame could be paired ({report.unpaired})")
    if recording.damage is not None:
        report.damage = recording.damage.summary()
        share, least = recording.damage.kept_share, config.salvage_min_share or 0.0
        if share < least:
            raise RecordingError(
                recording.path,
                f"damaged ({recording.damage.problem}); {share:.0%} of it could be read, under "
                f"ingest.salvage_min_share ({least:.0%})",
            )
        log.warning("%s: damaged, %.0f%% salvaged: %s", recording.path, 100 * share, recording.damage.problem)
    return report
