"""A recording as a training sample: camera 1's depth cut to the object, 12 frames, FPS, labels.

The object is cut as ``oksm predict`` cuts it (``recordings.prediction_input.object_input``:
floor, walls and clutter removed, the cluster that moves kept, the demonstrator's hand with
it), with no help from the markers: fine-tuning learns from, and the evaluation's recordings
are scored on, the clouds a user's prediction sees. Camera 1 alone is used (documented
choice: its depth is registered to the frame the OKSM is given in, and fusing camera 2 would
add its calibration error to the cloud).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pipeline.geometry.front import sequence_front_yaw
from pipeline.oksm import OKSM, Joint, oksm_to_dict
from pipeline.recordings.prediction_input import object_input

Array = NDArray[np.float64]


def subsample_oksm(oksm: OKSM, frames: NDArray[np.int64]) -> OKSM:
    """The OKSM on ``frames`` only, states relative to the first of them."""
    joints = []
    for joint in oksm.joints:
        states = joint.states[frames] - joint.states[frames[0]]
        joints.append(
            Joint(
                type=joint.type,
                direction=joint.direction,
                position=joint.position,
                states=states,
                limits=(float(states.min()), float(states.max())),
                contact_pose=joint.contact_pose,
                link=joint.link,
            )
        )
    return OKSM(oksm.object_id, oksm.category, oksm.source, len(frames), tuple(joints))


def recording_sample(
    depths: list[NDArray[np.uint16]],
    K: Array,
    oksm: OKSM,
    frames: int,
    points: int,
    rng: np.random.Generator,
    source: Path,
) -> tuple[dict[str, Any], NDArray[np.int64]]:
    """The ``sequence`` row fields of a recording (camera 1's ``depths`` in millimetres; without
    ids and split) and the frames chosen; ``RecordingError`` naming ``source`` where no object
    can be cut."""
    found = object_input(depths, K, frames, points, rng, source=source)
    labels = subsample_oksm(oksm, found.frame_indices)
    height, width = depths[0].shape
    pose = found.camera_pose.astype(np.float32)
    return {
        "dof": labels.dof,
        "points": found.points,
        "point_link": np.full((frames, points), -1, np.int16),
        "camera_intrinsics": K.astype(np.float32),
        "image_size": np.array([width, height], np.int32),
        "camera_pose": pose,
        "front_yaw": sequence_front_yaw(found.points, pose),
        "oksm": oksm_to_dict(labels),
    }, found.frame_indices
