"""A recording as a training sample: camera 1's depth cut to the object, 12 frames, FPS, labels.

The object is cut from the scene by a box around every triangulated marker corner of the
recording (grown by ``margin``), and the floor (the dominant plane, by a seeded RANSAC so
that ``dvc repro`` repeats) and the walls behind the object (``clouds.floor.wall_planes``)
are removed. Camera 1 alone is used (documented choice: its depth
is registered to the frame the OKSM is given in, and fusing camera 2 would add its
calibration error to the cloud).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from pipeline.clouds.floor import floor_plane, gravity_pose, off_walls, wall_planes
from pipeline.clouds.motion import moved_points
from pipeline.clouds.pinhole import backproject
from pipeline.clouds.sampling import farthest_point_sample
from pipeline.geometry.front import sequence_front_yaw
from pipeline.geometry.planes import dominant_plane
from pipeline.oksm import OKSM, Joint, oksm_to_dict

Array = NDArray[np.float64]


def object_cloud(points: Array, low: Array, high: Array, floor_threshold: float = 0.012) -> Array:
    """Points inside the box [low, high], without the floor.

    The floor is the dominant plane (RANSAC) when it is large, roughly horizontal in
    the image (its normal near camera y: cameras look at objects with little roll) and lies
    below most of the remaining points (larger y in OpenCV axes).
    """
    inside = points[np.all((points >= low) & (points <= high), axis=1)]
    if len(inside) < 100:
        return inside
    plane, inliers = dominant_plane(inside, floor_threshold, 200)
    if inliers.sum() < 0.1 * len(inside) or abs(plane[1]) < 0.6:
        return inside
    rest = ~inliers
    if rest.any() and inside[inliers, 1].mean() > np.median(inside[rest, 1]):
        return inside[rest]
    return inside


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
    depths: list[NDArray[np.float32]],
    K: Array,
    corners: list[dict[str, Any]],
    oksm: OKSM,
    frames: int,
    points: int,
    rng: np.random.Generator,
    margin: float = 0.08,
) -> tuple[dict[str, Any], NDArray[np.int64]] | None:
    """The ``sequence`` row fields of a recording (without ids and split), or None if unseen."""
    every = np.concatenate([np.asarray(c) for frame in corners for c in frame.values()]) if corners else None
    if every is None or not len(every):
        return None
    low, high = every.reshape(-1, 3).min(axis=0) - margin, every.reshape(-1, 3).max(axis=0) + margin
    chosen = np.linspace(0, len(depths) - 1, frames).round().astype(np.int64)
    first = backproject(depths[chosen[0]], K)
    plane = floor_plane(first)  # gravity, for the model's input frame
    walls = wall_planes(first, plane, np.concatenate(moved_points(depths[chosen[0]], depths[chosen[-1]], K)))
    clouds = np.empty((frames, points, 3), np.float32)
    for k, index in enumerate(chosen):
        cloud = object_cloud(off_walls(backproject(depths[index], K), walls), low, high)
        if len(cloud) == 0:
            return None
        clouds[k], _ = farthest_point_sample(cloud, np.full(len(cloud), -1, np.int16), points, rng)
    labels = subsample_oksm(oksm, chosen)
    height, width = depths[0].shape
    pose = (gravity_pose(plane[:3]) if plane is not None else np.eye(4)).astype(np.float32)
    return {
        "dof": labels.dof,
        "points": clouds,
        "point_link": np.full((frames, points), -1, np.int16),
        "camera_intrinsics": K.astype(np.float32),
        "image_size": np.array([width, height], np.int32),
        "camera_pose": pose,
        "front_yaw": sequence_front_yaw(clouds, pose),
        "oksm": oksm_to_dict(labels),
    }, chosen
