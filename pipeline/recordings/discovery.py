"""Which topics of a recording make up its RGB-D cameras, matched by structure, not by name.

Every vendor names its topics its own way: RealSense ``/camera/color/image_raw`` with
``/camera/aligned_depth_to_color/image_raw``, Azure Kinect ``/rgb/image_raw`` with
``/depth_to_rgb/image_raw``, ZED ``/zed/zed_node/rgb/image_rect_color`` with
``/zed/zed_node/depth/depth_registered``, a rig of one's own ``/rig/cam_a/color/image``. So
the first message of each Image and CameraInfo topic is read: Image topics are colour or depth
by their encoding, and each colour image is matched to the depth image and the CameraInfo that
(1) share the longest leading run of its topic's parts, then (2) carry its ``frame_id`` (a
depth image registered to the colour one does; a raw one does not), then (3) are named as
registered depth (``aligned``, ``registered``, ``depth_to_rgb``). A camera is named by its
root, the topics' common leading parts; cameras come in the order of their roots unless an
order is given.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from pipeline.recordings.decode import DEPTH_ENCODINGS
from pipeline.recordings.formats import Recording, RecordingError

IMAGE = "sensor_msgs/msg/Image"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
#: Names of depth images registered to a colour image.
REGISTERED = re.compile(r"aligned|registered|depth_to_rgb|to_colou?r")


@dataclass(frozen=True)
class TopicProbe:
    """What the first message of an Image or CameraInfo topic says about it."""

    topic: str
    """The topic."""
    msgtype: str
    """``sensor_msgs/msg/Image`` or ``sensor_msgs/msg/CameraInfo``."""
    frame_id: str
    """``header.frame_id`` of its first message."""
    encoding: str = ""
    """Image encoding (empty for CameraInfo)."""

    @property
    def is_depth(self) -> bool:
        """A depth image."""
        return self.msgtype == IMAGE and self.encoding in DEPTH_ENCODINGS


@dataclass(frozen=True)
class Camera:
    """One RGB-D camera found in a recording."""

    root: str
    """The common leading parts of its topics (``/camera1``; ``/`` when they share none)."""
    image: str
    """Colour image topic."""
    depth: str
    """Depth image topic."""
    info: str
    """CameraInfo topic of the colour image."""


def _parts(topic: str) -> list[str]:
    return [part for part in topic.split("/") if part]


def _shared(a: str, b: str) -> int:
    """How many leading parts two topics' folders share."""
    count = 0
    for x, y in zip(_parts(a)[:-1], _parts(b)[:-1], strict=False):
        if x != y:
            break
        count += 1
    return count


def _score(colour: TopicProbe, other: TopicProbe) -> tuple[int, bool, bool]:
    return (
        _shared(colour.topic, other.topic),
        colour.frame_id == other.frame_id,
        bool(REGISTERED.search(other.topic)),
    )


def _assign(colours: list[TopicProbe], others: list[TopicProbe]) -> dict[str, TopicProbe]:
    """Each colour topic's best partner among ``others``, greedily, each partner used once; a
    partner must share a leading part or the frame."""
    candidates = sorted(
        ((_score(c, o), c.topic, o) for c in colours for o in others),
        key=lambda item: (item[0], -len(item[1]), item[1]),
        reverse=True,
    )
    chosen: dict[str, TopicProbe] = {}
    used: set[str] = set()
    for (shared, same_frame, _), colour, other in candidates:
        if colour in chosen or other.topic in used or not (shared or same_frame):
            continue
        chosen[colour], used = other, used | {other.topic}
    return chosen


def match_cameras(probes: list[TopicProbe]) -> list[Camera]:
    """Every colour image with a depth image and a CameraInfo of its own, in order of root."""
    colours = [p for p in probes if p.msgtype == IMAGE and not p.is_depth]
    depths = [p for p in probes if p.is_depth]
    infos = [p for p in probes if p.msgtype == CAMERA_INFO]
    depth_of, info_of = _assign(colours, depths), _assign(colours, infos)
    cameras = []
    for colour in colours:
        if colour.topic in depth_of and colour.topic in info_of:
            depth = depth_of[colour.topic].topic
            shared = _shared(colour.topic, depth)
            root = "/" + "/".join(_parts(colour.topic)[:shared])
            cameras.append(Camera(root, colour.topic, depth, info_of[colour.topic].topic))
    return sorted(cameras, key=lambda c: (c.root, c.image))


def probe_topics(recording: Recording) -> list[TopicProbe]:
    """The first message of every Image and CameraInfo topic of ``recording``."""
    wanted = {t for t, kind in recording.topic_types().items() if kind in (IMAGE, CAMERA_INFO)}
    probes: dict[str, TopicProbe] = {}
    for message in recording.messages(wanted):
        if message.topic not in probes:
            data = message.data
            probes[message.topic] = TopicProbe(
                message.topic, message.msgtype, str(data.header.frame_id), str(getattr(data, "encoding", ""))
            )
            if len(probes) == len(wanted):
                break
    return [probes[t] for t in sorted(probes)]


def order_cameras(cameras: list[Camera], order: tuple[str, ...] | None, where: str) -> list[Camera]:
    """The cameras in ``order`` (roots or colour topics, camera 1 first), else as found."""
    if not order:
        return cameras
    by_name = {c.root: c for c in cameras} | {c.image: c for c in cameras}
    missing = [name for name in order if name not in by_name]
    if missing:
        found = ", ".join(f"{c.root} ({c.image})" for c in cameras) or "none"
        raise RecordingError(where, f"no camera {missing} in the recording; cameras found: {found}")
    return [by_name[name] for name in order]


def describe(cameras: list[Camera]) -> str:
    """The cameras in one line each: root, then colour / depth / info topics."""
    return "\n".join(
        f"  camera {k + 1} {c.root}: {c.image} | {c.depth} | {c.info}" for k, c in enumerate(cameras)
    )
