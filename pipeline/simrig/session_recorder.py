"""Recording sessions: a demonstration and a ChArUco calibration sequence from the rig, in any format.

A session folder holds ``demo`` (the demonstration), ``calibration`` (the board at several
poses) in one of the four formats, and ``rig.json`` (what a person running a rig knows: the
marker dictionary and size, which marker is on which part). The truth (link poses, marker
corners, the OKSM, the true extrinsics) goes to a separate file for scoring only.
"""

from __future__ import annotations

import json
import logging
import math
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from pipeline.calibration.charuco import BoardSpec
from pipeline.geometry import invert, make_transform
from pipeline.io import atomic_write_text
from pipeline.oksm import oksm_to_dict
from pipeline.recordings.writers import SUFFIX, RecordingWriter
from pipeline.sim import procedural
from pipeline.sim.demonstration import Demonstration
from pipeline.sim.hand import contact_frame
from pipeline.sim.labels import camera_oksm
from pipeline.sim.objects import SimObject
from pipeline.simrig.markers import MIN_SIDE_PX, Marker, place_decodable
from pipeline.simrig.rig import RigConfig, relative
from pipeline.simrig.scene import RecorderScene
from pipeline.simrig.topic_layouts import LAYOUTS, check_layout

Array = NDArray[np.float64]
EPOCH_NS = 1_765_000_000_000_000_000
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RecorderConfig:
    """What the recorder records and how."""

    rig: RigConfig = field(default_factory=RigConfig)
    """Cameras and sensor noise."""
    dictionary: str = "DICT_4X4_50"
    """ArUco dictionary of the object's markers."""
    marker_pixels: float = 36.0
    """Marker side as seen at the object's distance, pixels (sets the printed size)."""
    marker_size_m: tuple[float, float] | None = (0.04, 0.06)
    """Printed marker side drawn per session from this range, metres (None: ``marker_pixels``)."""
    markers_per_link: tuple[int, int] = (2, 4)
    """Most markers on one part, drawn per session from this range (inclusive)."""
    min_marker_px: float = MIN_SIDE_PX
    """Shortest edge a marker's image must span in both cameras where it counts as seen."""
    joint_seconds: tuple[float, float] = (1.2, 2.0)
    """How long opening one joint takes."""
    still_seconds: float = 0.6
    """Still time before the first and after the last motion, and between joints."""
    max_revolute_deg: float = 80.0
    """Doors and lids open at most this far (markers stay in view)."""
    min_opening: float = 0.5
    """Smallest opening, share of the joint's range (or of ``max_revolute_deg``)."""
    board: BoardSpec = field(default_factory=lambda: BoardSpec(5, 7, 0.06, 0.045, "DICT_6X6_250"))
    """Calibration board."""
    calibration_views: int = 8
    """Board poses in the calibration sequence."""
    room: bool = True
    """Walls behind and beside the object, as in a kitchen (``RecorderScene.add_room``)."""
    clutter: int = 2
    """Boxes standing on the floor beside the object (with ``room``)."""
    layout: str = "realsense"
    """Topic names and encodings, as this camera driver writes them (``topic_layouts.LAYOUTS``)."""

    def __post_init__(self) -> None:
        check_layout(self.layout)


def plan_recording(
    obj: SimObject, config: RecorderConfig, rng: np.random.Generator
) -> tuple[Demonstration, Array]:
    """Joint values at the rig's frame rate, and the stamps (seconds from the start)."""
    rate = config.rig.rate_hz
    targets = []
    for operation in obj.operations:
        span = operation.open_limit - operation.closed
        if obj.articulation.joints[operation.joint].type == "revolute":
            span = math.copysign(min(abs(span), math.radians(config.max_revolute_deg)), span)
        targets.append(operation.closed + rng.uniform(config.min_opening, 1.0) * span)
    values = [np.array([op.closed for op in obj.operations])]
    held = [0]
    still = max(1, round(config.still_seconds * rate))
    for _ in range(still):
        values.append(values[-1].copy())
        held.append(0)
    for k, target in enumerate(targets):
        steps = max(2, round(rng.uniform(*config.joint_seconds) * rate))
        start = values[-1][k]
        for step in range(1, steps + 1):
            row = values[-1].copy()
            row[k] = start + (target - start) * (1 - math.cos(math.pi * step / steps)) / 2
            values.append(row)
            held.append(k)
        for _ in range(still):
            values.append(values[-1].copy())
            held.append(k)
    array = np.stack(values)
    qpos = np.stack([obj.articulation.qpos(dict(zip(obj.order, row, strict=True))) for row in array])
    return Demonstration(array, qpos, np.asarray(held)), np.arange(len(array)) / rate


def marker_sizing(config: RecorderConfig, distance: float, rng: np.random.Generator) -> tuple[float, int]:
    """The session's printed marker side (m) and most markers a part, by their own draws."""
    low, high = config.markers_per_link
    per_link = int(rng.integers(low, high + 1))
    if config.marker_size_m is None:
        return config.marker_pixels * distance / config.rig.focal, per_link
    return float(rng.uniform(*config.marker_size_m)), per_link


def _noisy(
    rgb: NDArray[np.uint8], depth: NDArray[np.float32], rig: RigConfig, rng: np.random.Generator
) -> tuple[NDArray[np.uint8], NDArray[np.uint16]]:
    image = cv2.GaussianBlur(rgb, (0, 0), rig.blur_sigma) if rig.blur_sigma > 0 else rgb
    image = np.clip(image + rng.normal(0.0, rig.image_sigma, image.shape), 0, 255).astype(np.uint8)
    valid = depth > 0
    sigma = rig.depth_sigma[0] + rig.depth_sigma[1] * (depth - 0.4) ** 2
    noisy = np.where(valid, depth + rng.normal(size=depth.shape) * sigma, 0.0)
    millimetres = np.clip(np.round(noisy * 1000.0), 0, 65535).astype(np.uint16)  # 1 mm quantisation
    return image, millimetres


def _write_frame(
    writer: RecordingWriter, k: int, stamp: int, rgb: Any, depth: Any, config: RecorderConfig
) -> None:
    layout, rig = LAYOUTS[config.layout], config.rig
    topics = layout.topics(k)
    frame = topics["frame"]
    writer.write(
        topics["info"],
        writer.camera_info(stamp, frame, rig.width, rig.height, rig.intrinsics(), np.zeros(5)),
        stamp,
    )
    colour = writer.image(stamp, frame, layout.colour(rgb), layout.colour_encoding)
    writer.write(topics["image"], colour, stamp)
    depth_image = writer.image(stamp, frame, layout.depth_image(depth), layout.depth_encoding)
    writer.write(topics["depth"], depth_image, stamp)


def _tf_static(writer: RecordingWriter, camera2_from_camera1: Array, config: RecorderConfig) -> None:
    frames = [LAYOUTS[config.layout].topics(k)["frame"] for k in (1, 2)]
    writer.write(
        "/tf_static",
        writer.tf(EPOCH_NS, [(frames[0], frames[1], invert(camera2_from_camera1))]),
        EPOCH_NS,
    )


def record_session(
    folder: str | Path, category: str, seed: int, fmt: str, config: RecorderConfig, truth_path: str | Path
) -> dict[str, Any]:
    """Record one session (demonstration + calibration) of procedural object ``category``/``seed``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="oksm-record-") as workdir:  # the URDF, not beside the logs
        obj = procedural.generate(category, seed, workdir)
        return _record(folder, obj, seed, fmt, config, Path(truth_path))


def _record(
    folder: Path, obj: SimObject, seed: int, fmt: str, config: RecorderConfig, truth_path: Path
) -> dict[str, Any]:
    rng = np.random.default_rng([seed, 7])
    demo, seconds = plan_recording(obj, config, rng)
    samples = [demo.qpos[i] for i in np.linspace(0, len(demo.qpos) - 1, 7).round().astype(int)]
    vertices = np.concatenate(
        [mesh.vertices for q in samples for mesh in obj.articulation.world_meshes(q).values()]
    )
    world_from_1, world_from_2 = config.rig.poses(rng, vertices, obj.front)  # the whole motion in view
    center = (vertices.min(axis=0) + vertices.max(axis=0)) / 2
    distance = float(np.linalg.norm(world_from_1[:3, 3] - center))
    size, per_link = marker_sizing(config, distance, np.random.default_rng([seed, 13]))
    cameras = (world_from_1, world_from_2)
    drawn = size
    focal, least = config.rig.focal, config.min_marker_px
    markers, size = place_decodable(obj, cameras, samples, size, per_link, focal=focal, min_side_px=least)
    if size > drawn:
        log.warning(
            "%s: markers printed at %.0f mm, not %.0f mm: smaller ones would not decode",
            folder.name,
            size * 1e3,
            drawn * 1e3,
        )
    scene = RecorderScene(config.rig)
    scene.load(obj, markers, config.dictionary)
    if config.room:  # its own draws: the rest of the session does not depend on it
        scene.add_room(vertices, obj.front, obj.lowest_z(), np.random.default_rng([seed, 11]), config.clutter)
    true_extrinsics = relative(world_from_1, world_from_2)
    wrong = config.rig.wrong_extrinsics(rng, true_extrinsics)
    jitter = config.rig.stamp_jitter_ms * 1e6
    camera1_from_world = invert(world_from_1)
    frames_truth = []
    with RecordingWriter(folder / f"demo{SUFFIX[fmt]}", fmt) as writer:
        _tf_static(writer, wrong, config)
        for f, (qpos, t) in enumerate(zip(demo.qpos, seconds, strict=True)):
            operation = obj.operations[demo.held[f]]
            poses = obj.articulation.link_poses(qpos)
            hand = poses[operation.contact.link] @ contact_frame(operation.contact)
            stamps = [EPOCH_NS + int(t * 1e9), EPOCH_NS + int(t * 1e9 + rng.uniform(-jitter, jitter))]
            for k, (rgb, depth) in enumerate(scene.render(qpos, hand, (world_from_1, world_from_2)), start=1):
                image, millimetres = _noisy(rgb, depth, config.rig, rng)
                _write_frame(writer, k, stamps[k - 1], image, millimetres, config)
            frames_truth.append(
                {
                    "stamp_ns": stamps,
                    "link_poses": {
                        link: (camera1_from_world @ pose).tolist() for link, pose in poses.items()
                    },
                    "hand": (camera1_from_world @ hand).tolist(),
                }
            )
    _record_calibration(
        folder / f"calibration{SUFFIX[fmt]}",
        fmt,
        scene,
        config,
        rng,
        (world_from_1, world_from_2),
        center,
        wrong,
    )
    rig_info = {
        "category": obj.category,
        "dictionary": config.dictionary,
        "marker_size_m": size,
        "base": "base",
        "markers": {str(m.marker_id): m.link for m in markers},
        "board": asdict(config.board),
        "format": fmt,
    }
    atomic_write_text(folder / "rig.json", json.dumps(rig_info, indent=2) + "\n")
    oksm = camera_oksm(obj, demo, world_from_1)
    truth = {
        "object_id": obj.object_id,
        "category": obj.category,
        "layout": config.layout,
        "camera2_from_camera1": true_extrinsics.tolist(),
        "markers": {
            str(m.marker_id): {"link": m.link, "label": m.label, "corners_link": m.corners.tolist()}
            for m in markers
        },
        "frames": frames_truth,
        "oksm": oksm_to_dict(oksm),
        "order": list(obj.order),
    }
    atomic_write_text(truth_path, json.dumps(truth) + "\n")
    return {
        "session": folder.name,
        "frames": len(frames_truth),
        "markers": len(markers),
        "marker_size_m": size,
    }


def _record_calibration(
    path: Path,
    fmt: str,
    scene: RecorderScene,
    config: RecorderConfig,
    rng: np.random.Generator,
    cameras: tuple[Array, Array],
    center: Array,
    wrong: Array,
) -> None:
    """The board held at ``calibration_views`` poses in front of both cameras, three frames each."""
    spec = config.board
    width, height = spec.squares_x * spec.square_length, spec.squares_y * spec.square_length
    board = scene.add_board(
        np.asarray(cv2.cvtColor(spec.image(120), cv2.COLOR_GRAY2RGBA), np.uint8), width, height
    )
    eye = (cameras[0][:3, 3] + cameras[1][:3, 3]) / 2
    forward = center - eye
    distance = float(np.linalg.norm(forward))
    base = cameras[0][:3, :3]
    with RecordingWriter(path, fmt) as writer:
        _tf_static(writer, wrong, config)
        frame = 0
        for _view in range(config.calibration_views):
            depth = rng.uniform(0.45, 0.8) * distance
            middle = (
                eye
                + forward / distance * depth
                + base @ np.array([rng.uniform(-0.1, 0.1), rng.uniform(-0.08, 0.08), 0])
            )
            tilt = Rotation.from_euler("xyz", rng.uniform(-25, 25, 3) * [1, 1, 0.4], degrees=True).as_matrix()
            rotation = base @ tilt  # board x right, y down, z away from the cameras
            pose = make_transform(rotation, middle - rotation @ np.array([width / 2, height / 2, 0]))
            import sapien

            board.set_pose(sapien.Pose(pose.astype(np.float32)))
            images = scene.render(None, None, cameras)
            for _ in range(3):
                stamp = EPOCH_NS + int(frame / config.rig.rate_hz * 1e9)
                for k, (rgb, depth_image) in enumerate(images, start=1):
                    image, millimetres = _noisy(rgb, depth_image, config.rig, rng)
                    _write_frame(writer, k, stamp, image, millimetres, config)
                frame += 1
    import sapien

    board.set_pose(sapien.Pose([0, 0, -100]))


__all__ = ["Marker", "RecorderConfig", "marker_sizing", "plan_recording", "record_session"]
