"""One simulated sample: build the object, plan the demonstration, place the camera, render, label."""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pipeline.clouds.sampling import farthest_point_sample
from pipeline.geometry.front import sequence_front_yaw
from pipeline.oksm import oksm_to_dict
from pipeline.sim import demonstration, partnet, procedural
from pipeline.sim.camera import CameraConfig
from pipeline.sim.hand import contact_frame
from pipeline.sim.labels import camera_oksm
from pipeline.sim.objects import SimObject
from pipeline.sim.render.base import RenderedFrame, Renderer
from pipeline.sim.sampling import NoiseConfig, object_points
from pipeline.sim.sim_error import SimError

#: Seed step between two draws of the same sample (``render_sample``): above any PartNet
#: sample's own seed offset, so a redraw never takes another sample's seed.
ATTEMPT_SEED_STEP = 10**8


class NotInViewError(SimError):
    """No camera pose tried shows the object, and each moving part, well enough."""


@dataclass(frozen=True)
class SampleTask:
    """What to render: one sample of one object."""

    sample_id: str
    """Unique id in the dataset."""
    category: str
    """Category (procedural generator name, or the PartNet object's)."""
    source: str
    """``procedural`` or ``partnet``."""
    seed: int
    """Seed of everything random in this sample (object, demonstration, camera, noise)."""
    split: str
    """train, val or test."""
    folder: str = ""
    """PartNet-Mobility object folder (partnet samples only)."""


@dataclass(frozen=True)
class SampleSettings:
    """How every sample is rendered."""

    frames: int = 12
    """Frames per demonstration."""
    points: int = 1024
    """Points per frame after farthest-point sampling."""
    presample: int = 4096
    """Random subset size before farthest-point sampling."""
    camera: CameraConfig = field(default_factory=CameraConfig)
    """Image size and camera pose ranges."""
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    """Depth-noise model."""
    min_opening: float = 0.4
    """Smallest target opening as a share of a joint's range."""
    max_joints: int = 3
    """Most joints operated in one demonstration (PartNet objects may have more)."""
    min_visible: int = 200
    """Fewest object points a frame must show; otherwise another camera pose is drawn."""
    camera_attempts: int = 8
    """Camera poses tried before the sample is given up."""
    object_attempts: int = 4
    """Draws of a PartNet object's joints and order tried before a sample is given up (``render_sample``)."""
    min_part_share: float = 0.02
    """Least share of the object's pixels each operated part must cover in the frames where it
    is moved; a camera pose that shows a moving part less is rejected and another one drawn."""
    real_size: bool = True
    """PartNet-Mobility objects scaled to a real size for their category (``real_size``)."""
    hand_in_cloud: bool = True
    """The hand proxy's points stay in the clouds, labelled -1: a recording's clouds hold the
    demonstrator's hand, and a model that never saw one took its forearm for the part."""


@dataclass
class Timings:
    """Seconds spent in each part of a sample."""

    build: float = 0.0
    render: float = 0.0
    sample: float = 0.0
    rejected_views: int = 0
    """Camera poses rejected: too few object points, or a moving part barely in view."""


@dataclass
class RenderedSample:
    """A finished sample: its shard row, the raw frames, the object, timings."""

    row: dict[str, Any]
    """The ``sequence`` row."""
    frames: list[RenderedFrame]
    """Every rendered frame, before noise and sampling."""
    obj: SimObject
    """The object shown."""
    demonstration: demonstration.Demonstration
    """Its joint values per frame."""
    timings: Timings
    """Where the time went."""


def _rng(task: SampleTask, stream: int) -> np.random.Generator:
    return np.random.default_rng([task.seed, stream, sum(map(ord, task.category))])


def build_object(task: SampleTask, workdir: Path, max_joints: int = 3, real_size: bool = True) -> SimObject:
    """The object of ``task`` (procedural URDFs, and PartNet ones at their real size, are
    written under ``workdir``)."""
    if task.source == "procedural":
        return procedural.generate(task.category, task.seed, workdir)
    if task.source == "partnet":
        return partnet.load_object(task.folder, _rng(task, 0), max_joints, workdir if real_size else None)
    raise SimError(task.sample_id, f"unknown source {task.source!r}")


def _frame_shows(
    frame: RenderedFrame, link_labels: NDArray[np.int16], moving: int, settings: SampleSettings
) -> bool:
    """Whether ``frame`` shows enough of the object, and of the part joint ``moving`` (1-based) moves."""
    on_object = frame.link >= 0
    shown = int(on_object.sum())
    if shown < settings.min_visible:
        return False
    part = int((link_labels[frame.link[on_object]] == moving).sum())
    return part >= settings.min_part_share * shown


def render_sample(
    task: SampleTask, settings: SampleSettings, renderer: Renderer, workdir: Path
) -> RenderedSample:
    """Render ``task``; raises ``SimError`` naming the object when it cannot be done.

    A PartNet-Mobility object whose drawn joints and order leave a moving part out of every
    camera pose tried (a tray turned with the door shut, a drawer behind a closed door) is
    drawn again from the next seed, ``object_attempts`` times at most: the demonstrations
    are those a person could make and a camera could see. The row keeps the seed it used."""
    attempts = settings.object_attempts if task.source == "partnet" else 1
    timings = Timings()
    for attempt in range(attempts):
        try:
            return _render(
                replace(task, seed=task.seed + attempt * ATTEMPT_SEED_STEP),
                settings,
                renderer,
                workdir,
                timings,
            )
        except NotInViewError:
            if attempt == attempts - 1:
                raise
    raise AssertionError("unreachable")


def _render(
    task: SampleTask, settings: SampleSettings, renderer: Renderer, workdir: Path, timings: Timings
) -> RenderedSample:
    start = time.perf_counter()
    obj = build_object(task, workdir, settings.max_joints, settings.real_size)
    demo = demonstration.plan(obj, settings.frames, _rng(task, 1), settings.min_opening)
    center, radius = obj.bounds()
    moved_by = obj.articulation.moved_by(obj.order)
    link_labels = np.array([moved_by[name] for name in obj.articulation.links], np.int16)
    hands = []
    for f in range(demo.frames):
        operation = obj.operations[demo.held[f]]
        poses = obj.articulation.link_poses(demo.qpos[f])
        hands.append(poses[operation.contact.link] @ contact_frame(operation.contact))
    renderer.load(obj, settings.camera)
    timings.build += time.perf_counter() - start
    camera_rng, noise_rng = _rng(task, 2), _rng(task, 3)
    try:
        for _attempt in range(settings.camera_attempts):
            world_from_camera = settings.camera.sample_pose(camera_rng, center, radius, obj.front)
            start = time.perf_counter()
            frames = []
            for f in range(demo.frames):
                frame = renderer.render(demo.qpos[f], hands[f], world_from_camera)
                if not _frame_shows(frame, link_labels, int(demo.held[f]) + 1, settings):
                    break
                frames.append(frame)
            timings.render += time.perf_counter() - start
            if len(frames) == demo.frames:
                break
            timings.rejected_views += 1
        else:
            raise NotInViewError(
                obj.object_id,
                f"no camera pose of {settings.camera_attempts} shows {settings.min_visible} object points "
                f"with each moving part on {settings.min_part_share:.0%} of them",
            )
    finally:
        renderer.unload()
    start = time.perf_counter()
    points = np.empty((demo.frames, settings.points, 3), np.float32)
    point_link = np.empty((demo.frames, settings.points), np.int16)
    for f, frame in enumerate(frames):
        xyz, labels, _ = object_points(frame, link_labels, settings.noise, noise_rng, settings.hand_in_cloud)
        points[f], point_link[f] = farthest_point_sample(
            xyz, labels, settings.points, noise_rng, settings.presample
        )
    oksm = camera_oksm(obj, demo, world_from_camera)
    camera_pose = world_from_camera.astype(np.float32)
    front = sequence_front_yaw(points, camera_pose)  # from the stored values, as a reader would
    timings.sample += time.perf_counter() - start
    row = {
        "sample_id": task.sample_id,
        "object_id": obj.object_id,
        "category": obj.category,
        "source": obj.source,
        "split": task.split,
        "seed": task.seed,
        "dof": oksm.dof,
        "points": points,
        "point_link": point_link,
        "camera_intrinsics": settings.camera.intrinsics().astype(np.float32),
        "image_size": np.array([settings.camera.width, settings.camera.height], np.int32),
        "camera_pose": camera_pose,
        "front_yaw": front,
        "oksm": oksm_to_dict(oksm),
    }
    return RenderedSample(row, frames, obj, demo, timings)
