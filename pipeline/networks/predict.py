"""Model outputs back to OKSMs in the camera frame (metres), joints in predicted order."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import fields as dataclass_fields
from dataclasses import replace

import numpy as np
import torch
from torch import nn

from pipeline.networks.architectures import Prediction, anchored_cues
from pipeline.networks.augment import MIRROR
from pipeline.networks.nearest import nearest_points
from pipeline.networks.targets import TYPES, Batch, make_batch, take_points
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


def unmirror(prediction: Prediction) -> Prediction:
    """A prediction made on mirrored points (``MIRROR``), turned back to the points as they are.

    Axes and points on them are mirrored back. A reflection M maps a turn by θ about d to a
    turn by -θ about M d, so the states of slots predicted revolute change sign (ScrewNet's
    rotations too), and a Plücker moment p x l becomes -M m; prismatic states, the classes
    and the onsets stay as they are."""
    mirror = MIRROR.to(prediction.directions.device)
    revolute = (prediction.type_logits.argmax(dim=-1) == 0).unsqueeze(-1)
    return replace(
        prediction,
        directions=prediction.directions * mirror,
        raw_directions=None if prediction.raw_directions is None else prediction.raw_directions * mirror,
        positions=prediction.positions * mirror,
        states=torch.where(revolute, -prediction.states, prediction.states),
        moments=None if prediction.moments is None else -prediction.moments * mirror,
        rotations=None if prediction.rotations is None else -prediction.rotations,
    )


def combine_draws(predictions: Sequence[Prediction]) -> Prediction:
    """One prediction from a model's predictions of the same samples on several point draws.

    Class logits are averaged as log-probabilities, positions and onsets as they are.
    Directions are averaged after each draw's slot is turned to the first draw's sign (an axis
    and its opposite are one axis), and its states, Plücker moments and screw motions with it
    (an angle about -d is minus the angle about d), as the state loss pairs them.
    """
    if len(predictions) == 1:
        return predictions[0]
    first = predictions[0].directions
    signs = [torch.where((p.directions * first).sum(-1) < 0, -1.0, 1.0) for p in predictions]  # (B, K)

    def mean(values: list[torch.Tensor], signed: bool = False) -> torch.Tensor:
        if signed:
            values = [
                v * s.reshape(*s.shape, *[1] * (v.dim() - s.dim()))
                for v, s in zip(values, signs, strict=True)
            ]
        return torch.stack(values).mean(dim=0)

    def optional(name: str) -> torch.Tensor | None:
        values = [getattr(p, name) for p in predictions]
        return None if any(v is None for v in values) else mean(values, signed=True)

    return Prediction(
        dof_logits=mean([p.dof_logits.log_softmax(-1) for p in predictions]),
        type_logits=mean([p.type_logits.log_softmax(-1) for p in predictions]),
        directions=mean([p.directions for p in predictions], signed=True),
        positions=mean([p.positions for p in predictions]),
        states=mean([p.states for p in predictions], signed=True),
        onsets=mean([p.onsets for p in predictions]),
        moments=optional("moments"),
        rotations=optional("rotations"),
        translations=optional("translations"),
    )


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
    draws: int = 1,
    mirror: bool = False,
) -> list[OKSM]:
    """OKSMs (camera frame) of point sequences ``points`` (B, T, N, 3), camera frame, metres:
    ``count`` points per frame drawn from ``generator`` (seed 0 when None), the model in eval
    mode; ``camera_poses`` (B, 4, 4) give gravity (world z up; None: the camera's -y is up),
    ``front_yaws`` (B,) the fronts stored with shard rows (None: estimated here). With
    ``draws`` > 1 the model sees that many point subsets of each frame and its predictions are
    combined (``combine_draws``); the first subset is the one a single draw takes. With
    ``mirror`` the model also sees each subset mirrored left to right, as training does half
    the time (``augment``), and those predictions, turned back (``unmirror``), join the rest:
    errors of one side that the other does not make average out. Every view goes through the
    model in one batch."""
    if draws < 1:
        raise ValueError(f"draws must be at least 1, not {draws}")
    tensor = torch.from_numpy(np.ascontiguousarray(points, np.float32))
    rows: dict[str, object] = {"points": tensor, "oksm": [{"joints": []}] * len(tensor)}
    if camera_poses is not None:
        rows["camera_pose"] = np.asarray(camera_poses)
    if front_yaws is not None:
        rows["front_yaw"] = np.asarray(front_yaws, np.float64)
    full = make_batch(rows)
    draws = 1 if count >= full.points.shape[2] else draws  # every draw would take every point
    generator = generator or torch.Generator().manual_seed(0)
    device = next(model.parameters()).device
    model.eval()
    cues = anchored_cues(model)
    subsets = [
        take_points(full, count, generator).points for _ in range(draws)
    ]  # normalised from every point
    # The nearest points of the whole frames, every draw in one search (one k-d tree per frame).
    found = nearest_points(torch.cat(subsets, dim=2), full.points, cues).to(device).chunk(draws, dim=2)
    views, anchors = [], []
    for subset, nearest in zip(subsets, found, strict=True):
        subset = subset.to(device)
        views += [subset, subset * MIRROR.to(device)] if mirror else [subset]
        anchors += [nearest, nearest * MIRROR.to(device)] if mirror else [nearest]
    with torch.no_grad():  # every view in one pass: at batch 1, one pass of four costs little more than one
        stacked = model(torch.cat(views), torch.cat(anchors) if cues else None)
    size = len(full.points)
    predictions = [_rows(stacked, k * size, (k + 1) * size) for k in range(len(views))]
    if mirror:
        predictions = [unmirror(p) if k % 2 else p for k, p in enumerate(predictions)]
    return to_oksms(combine_draws(predictions), full, object_ids, categories, sources)


def _rows(prediction: Prediction, start: int, stop: int) -> Prediction:
    """Samples ``start:stop`` of a prediction."""
    values = {f.name: getattr(prediction, f.name) for f in dataclass_fields(prediction)}
    return replace(prediction, **{name: v[start:stop] for name, v in values.items() if v is not None})
