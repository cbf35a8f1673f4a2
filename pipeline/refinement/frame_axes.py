"""Predicted directions put on the object frame's axes where they are near one.

Kitchen hinges and slides lie along gravity or the object's front: the true axes of the
PartNet-Mobility test objects are 0.04° from the estimated object frame's on average
(``frame_axes`` reference). The network's direction shrink pulls its outputs toward those axes
but leaves a hedge between them a hedge; ``snapped_to_frame`` puts every direction within
``snap_deg`` of an axis on it, and a direction farther from all three is kept as predicted.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from pipeline.oksm import OKSM

Array = NDArray[np.float64]

#: Default ``Refinement.snap_deg``: a direction this near one axis is more than 60° from the
#: other two, so only hedges between two axes (about 45° from each) stay as predicted.
SNAP_DEG = 30.0


def nearest_frame_axis(direction: Array, frame: Array) -> Array:
    """The axis of ``frame`` ((3, 3), camera to object) nearest ``direction`` (camera frame,
    unit), signed as ``direction`` and given in the camera frame."""
    local = frame @ direction
    axis = int(np.argmax(np.abs(local)))
    snapped = np.zeros(3)
    snapped[axis] = 1.0 if local[axis] >= 0 else -1.0
    result: Array = frame.T @ snapped
    return result


def snapped_to_frame(oksm: OKSM, frame: Array, snap_deg: float) -> OKSM:
    """``oksm`` (camera frame) with each joint direction within ``snap_deg`` degrees of an axis
    of ``frame`` ((3, 3), camera to object) put on that axis, in the same sense; positions,
    states and types kept. ``snap_deg`` 0 snaps nothing."""
    joints = []
    for joint in oksm.joints:
        axis = nearest_frame_axis(joint.direction, frame)
        off = np.degrees(np.arccos(min(abs(float(axis @ joint.direction)), 1.0)))
        joints.append(replace(joint, direction=axis) if off < snap_deg else joint)
    return replace(oksm, joints=tuple(joints))
