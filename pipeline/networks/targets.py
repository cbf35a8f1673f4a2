"""Sequence rows to model inputs and targets, in a frame normalised per sample.

Input normalisation (documented choice): every sequence is turned into the object's own
frame as far as the clouds tell it: z up (gravity), x the outward normal of the object's
front (``geometry.front_yaw``: its faces from the surface normals, the front from an opened
lid's normal, else from where the parts move, else from the camera; estimated once when a
row is written, its ``front_yaw``),
centred on the centroid of its frame-0 points and scaled by their largest distance from it.
Objects from a laptop to a fridge then fill the same unit ball, hinges are vertical and
drawers slide along x whatever the camera's pose, which leaves the network the mechanism
rather than the viewpoint to learn. Gravity comes from the row's ``camera_pose`` (world z up:
the simulator's world; for recordings, the floor plane); without one, the camera's -y is
taken as up. Directions and positions are turned alike, positions and prismatic states
scaled, and predictions are mapped back to the camera frame.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from pipeline.geometry import gravity_frame
from pipeline.geometry.front import sequence_front_yaw, yaw_rotation
from pipeline.networks.nearest import gather_nearest, nearest_indices

#: Joint slots per sample: joints beyond these are not predicted.
SLOTS = 3
#: Share of a joint's range it must pass for its motion to have started (onset target).
ONSET_SHARE = 0.05
TYPES = ("revolute", "prismatic")


@dataclass
class Batch:
    """A batch of normalised inputs and targets (B samples, T frames, N points, K slots)."""

    points: torch.Tensor
    """(B, T, N, 3) points, normalised."""
    center: torch.Tensor
    """(B, 3) centroid of frame 0 (camera frame, metres)."""
    rotation: torch.Tensor
    """(B, 3, 3) gravity-aligned frame from camera frame (``canonical = rotation @ camera``)."""
    scale: torch.Tensor
    """(B,) radius of frame 0 about the centroid, metres."""
    mask: torch.Tensor
    """(B, K) 1 where the slot holds a joint."""
    dof: torch.Tensor
    """(B,) joint count minus one (class index)."""
    types: torch.Tensor
    """(B, K) 0 revolute, 1 prismatic (0 where absent)."""
    directions: torch.Tensor
    """(B, K, 3) unit directions."""
    positions: torch.Tensor
    """(B, K, 3) reference points, normalised."""
    states: torch.Tensor
    """(B, K, T) states: radians, or normalised lengths for prismatic joints."""
    onsets: torch.Tensor
    """(B, K) frame where each joint starts to move, divided by T - 1."""
    point_link: torch.Tensor | None = None
    """(B, T, N) segmentation labels when the shards carry them (the analytic reference)."""
    nearest: torch.Tensor | None = None
    """(B, T, N, C) for each point and motion cue, where the nearest point of its reference
    frame lies among ``points`` (``nearest.nearest_indices``): ``take_points`` makes the
    subset's ``anchors`` of it."""
    anchors: torch.Tensor | None = None
    """(B, T, N, C, 3) for each point and motion cue, the nearest point of the whole reference
    frame, normalised: what the cues are measured against (``with_motion``)."""

    def to(self, device: torch.device | str) -> Batch:
        """The batch on ``device``."""
        moved = {k: v.to(device) if isinstance(v, torch.Tensor) else v for k, v in vars(self).items()}
        return Batch(**moved)


def onset(states: np.ndarray) -> float:
    """The first frame (share of the sequence) where ``states`` passes ONSET_SHARE of its range."""
    span = float(np.abs(states).max())
    if span == 0:
        return 0.0
    moving = np.flatnonzero(np.abs(states) > ONSET_SHARE * span)
    return float(moving[0]) / max(len(states) - 1, 1) if moving.size else 1.0


def object_frame(
    world_from_camera: np.ndarray | None, sequence: np.ndarray, yaw: float | None = None
) -> np.ndarray:
    """(3, 3) rotation from the camera frame to the object's frame: ``gravity_frame`` turned
    about z so that x is the front's outward normal at ``yaw`` (the row's stored
    ``front_yaw``; estimated from ``sequence``, (T, N, 3) camera-frame points, when None); the
    gravity frame alone where the front cannot be told (NaN)."""
    if yaw is None:
        yaw = sequence_front_yaw(sequence, world_from_camera)
    return yaw_rotation(0.0 if math.isnan(yaw) else yaw) @ gravity_frame(world_from_camera)


#: The ``sequence`` columns ``make_batch`` reads: all that training and validation stream
#: (the ids, ``point_link`` and the strings would cost decoding time and feed no model).
BATCH_COLUMNS = ["points", "oksm", "camera_pose", "front_yaw"]


@functools.lru_cache(maxsize=1 << 16)
def _stored_frame(pose: bytes | None, yaw: float) -> np.ndarray:
    """``object_frame`` of a row whose front was stored: the same few (pose, yaw) pairs come
    back every epoch, and the frame took a third of ``make_batch``'s time (0.7 ms a sample)."""
    world_from_camera = None if pose is None else np.frombuffer(pose, np.float64).reshape(4, 4)
    return object_frame(world_from_camera, np.empty((0, 0, 3)), yaw)


def _frame(pose: Any, points: torch.Tensor, yaw: Any) -> np.ndarray:
    """The row's ``object_frame``, memoised where its front was stored (``front_yaw``)."""
    if yaw is None:
        return object_frame(None if pose is None else np.asarray(pose), points.numpy(), None)
    stored = None if pose is None else np.ascontiguousarray(pose, np.float64).tobytes()
    return _stored_frame(stored, 0.0 if math.isnan(float(yaw)) else float(yaw))  # NaN: as object_frame


def make_batch(rows: dict[str, Any]) -> Batch:
    """A ``Batch`` from a ShardStream batch (``points`` tensor, ``oksm`` dicts and, when
    present, ``camera_pose`` for gravity and ``front_yaw``, the front estimated when the
    shards were written; without it each front is estimated here, a few ms per sample)."""
    points = rows["points"].to(torch.float32)
    B, T = points.shape[:2]
    poses, yaws = rows.get("camera_pose"), rows.get("front_yaw")
    frames = [
        _frame(None if poses is None else poses[b], points[b], None if yaws is None else yaws[b])
        for b in range(B)
    ]
    rotation = torch.as_tensor(np.stack(frames), dtype=torch.float32)
    points = torch.einsum("bij,btnj->btni", rotation, points)
    center = points[:, 0].mean(dim=1)
    scale = (points[:, 0] - center[:, None]).norm(dim=-1).amax(dim=1).clamp_min(1e-3)
    normalised = (points - center[:, None, None]) / scale[:, None, None, None]
    # The labels, gathered in the camera frame, then turned and scaled for the whole batch at once.
    mask = np.zeros((B, SLOTS))
    types = np.zeros((B, SLOTS), np.int64)
    directions = np.zeros((B, SLOTS, 3))
    positions = np.zeros((B, SLOTS, 3))
    states = np.zeros((B, SLOTS, T))
    onsets = np.zeros((B, SLOTS))
    dof = np.zeros(B, np.int64)
    for b, oksm in enumerate(rows["oksm"]):
        joints = list(oksm["joints"])[:SLOTS]
        dof[b] = max(len(joints), 1) - 1
        for k, joint in enumerate(joints):
            mask[b, k] = 1.0
            types[b, k] = int(joint["type"] == "prismatic")
            directions[b, k] = joint["direction"]
            positions[b, k] = joint["position"]
            states[b, k] = joint["states"]
            onsets[b, k] = onset(states[b, k])
    turn = rotation.double().numpy()
    present = mask[..., None] > 0
    scale_64 = scale.double().numpy()
    directions = np.where(present, np.einsum("bij,bkj->bki", turn, directions), [0.0, 0.0, 1.0])
    positions = np.einsum("bij,bkj->bki", turn, positions) - center.double().numpy()[:, None]
    positions = np.where(present, positions / scale_64[:, None, None], 0.0)
    states = np.where(types[..., None] == 1, states / scale_64[:, None, None], states)
    link = rows.get("point_link")
    nearest = rows.get("nearest")  # found per sample when the stream decoded it (``with_nearest``)
    return Batch(
        normalised,
        center,
        rotation,
        scale,
        torch.as_tensor(mask, dtype=torch.float32),
        torch.as_tensor(dof),
        torch.as_tensor(types),
        torch.as_tensor(directions, dtype=torch.float32),
        torch.as_tensor(positions, dtype=torch.float32),
        torch.as_tensor(states, dtype=torch.float32),
        torch.as_tensor(onsets, dtype=torch.float32),
        link,
        None if nearest is None else torch.as_tensor(nearest),
    )


def with_nearest(cues: Sequence[str]) -> Callable[[dict[str, Any]], dict[str, Any]]:
    """What a ShardStream applies to each row group it decodes (``derive``): the ``nearest``
    column, for each point and cue the nearest point of its whole reference frame
    (``nearest_indices``), which ``make_batch`` turns into the batch's ``anchors``. Found
    once per row group and cached with it, not in every training step."""
    names = tuple(cues)

    def derive(rows: dict[str, Any]) -> dict[str, Any]:
        clouds = np.asarray(rows["points"], np.float32)
        found = np.zeros((*clouds.shape[:3], len(names)), np.int32)
        for row, cloud in enumerate(clouds):
            found[row] = nearest_indices(cloud, names)
        return {**rows, "nearest": torch.from_numpy(found)}

    return derive


def prepared(cues: Sequence[str] = ()) -> Callable[[dict[str, Any]], dict[str, Any]]:
    """What a training stream applies to each row group it decodes (``derive``): the group
    made into one ``Batch`` (``make_batch``; a sample's frame, normalisation and labels do
    not depend on its batch), with ``nearest`` for ``cues`` (``with_nearest``), as columns that
    the cache keeps in place of the rows and ``from_prepared`` makes batches of. Made once per
    row group, not in every step."""
    find = with_nearest(cues) if cues else None

    def derive(rows: dict[str, Any]) -> dict[str, Any]:
        batch = make_batch(rows if find is None else find(rows))
        return {name: value for name, value in vars(batch).items() if value is not None}

    return derive


def from_prepared(rows: dict[str, Any]) -> Batch:
    """The ``Batch`` of rows that ``prepared`` made."""
    return Batch(**rows)


def concat_batches(first: Batch, second: Batch) -> Batch:
    """One batch of both (same frames and points per frame); labels only where both carry them."""
    optional = ("point_link", "nearest", "anchors")
    joined = {
        name: torch.cat([value, getattr(second, name)])
        for name, value in vars(first).items()
        if name not in optional
    }
    link = None
    if first.point_link is not None and second.point_link is not None:
        link = torch.cat([first.point_link, second.point_link])
    nearest = anchors = None
    if first.nearest is not None and second.nearest is not None:
        nearest = torch.cat([first.nearest, second.nearest])
    if first.anchors is not None and second.anchors is not None:
        anchors = torch.cat([first.anchors, second.anchors])
    return Batch(**joined, point_link=link, nearest=nearest, anchors=anchors)


def take_points(batch: Batch, count: int, generator: torch.Generator) -> Batch:
    """The batch with ``count`` points per frame, a random subset drawn from ``generator``
    (the shards' clouds are already farthest-point sampled, so any subset stays spread out),
    and with ``nearest`` the subset's ``anchors``: the nearest points of the whole frames."""
    B, T, N, _ = batch.points.shape
    if count >= N:
        return batch
    # The ``count`` smallest of N uniform keys: a uniform subset in random order, 2.6x faster
    # than a full sort (3.5 against 8.9 ms for 16 x 12 clouds of 1024).
    index = torch.topk(torch.rand(B, T, N, generator=generator), count, dim=-1, largest=False).indices
    points = torch.gather(batch.points, 2, index.unsqueeze(-1).expand(B, T, count, 3))
    link = None if batch.point_link is None else torch.gather(batch.point_link, 2, index)
    anchors = batch.anchors
    if batch.nearest is not None:
        C = batch.nearest.shape[3]
        chosen = torch.gather(batch.nearest, 2, index.unsqueeze(-1).expand(B, T, count, C))
        anchors = gather_nearest(batch.points, chosen)
    elif anchors is not None:
        anchors = torch.gather(anchors, 2, index[..., None, None].expand(B, T, count, *anchors.shape[3:]))
    subset = {"points": points, "point_link": link, "nearest": None, "anchors": anchors}
    return Batch(**{**vars(batch), **subset})
