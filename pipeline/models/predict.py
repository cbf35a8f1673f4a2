"""Model outputs back to OKSMs in the camera frame (metres), joints in predicted order."""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from pipeline.models.networks import Prediction
from pipeline.models.targets import TYPES, Batch, make_batch, take_points
from pipeline.oksm import OKSM, Joint


def to_oksms(
    prediction: Prediction, batch: Batch, object_ids: list[str], categories: list[str], sources: list[str]
) -> list[OKSM]:
    """One OKSM per sample: the predicted joint count, slots sorted by predicted onset."""
    dof = prediction.dof_logits.argmax(dim=-1).cpu().numpy() + 1
    types = prediction.type_logits.argmax(dim=-1).cpu().numpy()
    directions = prediction.directions.detach().cpu().double().numpy()
    positions = prediction.positions.detach().cpu().double().numpy()
    states = prediction.states.detach().cpu().double().numpy()
    onsets = prediction.onsets.detach().cpu().numpy()
    center, scale = batch.center.cpu().double().numpy(), batch.scale.cpu().double().numpy()
    rotation = batch.rotation.cpu().double().numpy()  # canonical_from_camera
    frames = states.shape[-1]
    oksms = []
    for b in range(len(dof)):
        joints = []
        for k in np.argsort(onsets[b, : int(dof[b])], kind="stable"):  # the predicted order
            kind = TYPES[int(types[b, k])]
            value = states[b, k] * (scale[b] if kind == "prismatic" else 1.0)
            direction = directions[b, k] if np.linalg.norm(directions[b, k]) > 0 else np.array([0, 0, 1.0])
            joints.append(
                Joint.with_unit_direction(
                    type=kind,
                    direction=rotation[b].T @ direction,
                    position=rotation[b].T @ (center[b] + scale[b] * positions[b, k]),
                    states=value,
                    limits=(float(value.min()), float(value.max())),
                )
            )
        oksms.append(OKSM(object_ids[b], categories[b], sources[b], frames, tuple(joints)))
    return oksms


def predict(
    model: nn.Module,
    points: np.ndarray,
    object_ids: list[str],
    categories: list[str],
    sources: list[str],
    count: int = 256,
    generator: torch.Generator | None = None,
    camera_poses: np.ndarray | None = None,
    front_yaws: np.ndarray | None = None,
) -> list[OKSM]:
    """OKSMs (camera frame) of point sequences ``points`` (B, T, N, 3), camera frame, metres:
    ``count`` points per frame drawn from ``generator`` (seed 0 when None), the model in eval
    mode; ``camera_poses`` (B, 4, 4) give gravity (world z up; None: the camera's -y is up),
    ``front_yaws`` (B,) the fronts stored with shard rows (None: estimated here)."""
    tensor = torch.from_numpy(np.ascontiguousarray(points, np.float32))
    rows: dict[str, object] = {"points": tensor, "oksm": [{"joints": []}] * len(tensor)}
    if camera_poses is not None:
        rows["camera_pose"] = np.asarray(camera_poses)
    if front_yaws is not None:
        rows["front_yaw"] = np.asarray(front_yaws, np.float64)
    batch = make_batch(rows)
    batch = take_points(batch, count, generator or torch.Generator().manual_seed(0))
    device = next(model.parameters()).device
    model.eval()
    with torch.no_grad():
        prediction = model(batch.points.to(device))
    return to_oksms(prediction, batch, object_ids, categories, sources)
