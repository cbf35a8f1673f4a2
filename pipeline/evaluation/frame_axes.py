"""The frame-axes reference: each true joint with its axis turned onto the nearest axis of the
sample's object frame (gravity and the stored front, as every model's input is turned).

Not a model. Most true axes lie along one of that frame's axes, and Pokenet and the GRU pull
their directions onto them (``networks.shrink_small_components``), so how far each true axis
lies from the frame's is the floor under their direction errors wherever they are exact: on
a horizontal hinge it is the front estimate's own error. Scoring this reference next to the
models shows where a model still misses and where it already sits on that floor, where no
model that reads the same frame can be told from another by its mean.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from pipeline.networks.targets import object_frame
from pipeline.oksm import OKSM
from pipeline.refinement.frame_axes import nearest_frame_axis

Array = NDArray[np.float64]


def frame_axes_oksm(
    true: OKSM, points: Array, world_from_camera: Array | None, front_yaw: float | None
) -> OKSM:
    """``true`` with every joint's direction on the nearest axis of the sample's object frame
    (``targets.object_frame`` of ``points`` (T, N, 3), the camera pose and the stored front);
    positions, states and types stay true."""
    frame = object_frame(world_from_camera, points, front_yaw)
    joints = tuple(replace(j, direction=nearest_frame_axis(j.direction, frame)) for j in true.joints)
    return replace(true, joints=joints)
