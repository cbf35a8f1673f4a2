"""Model outputs back to OKSMs in the camera frame (metres), joints in predicted order."""

from __future__ import annotations

import numpy as np

from pipeline.models.networks import Prediction
from pipeline.models.targets import TYPES, Batch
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
                    direction=direction,
                    position=center[b] + scale[b] * positions[b, k],
                    states=value,
                    limits=(float(value.min()), float(value.max())),
                )
            )
        oksms.append(OKSM(object_ids[b], categories[b], sources[b], frames, tuple(joints)))
    return oksms
