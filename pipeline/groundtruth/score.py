"""Ground truth from markers scored against the recorder's truth file (simulated sessions only)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from pipeline.geometry import transform_points
from pipeline.groundtruth.links import PartTrack
from pipeline.groundtruth.triangulate import FrameMarkers
from pipeline.oksm import OKSM, oksm_from_dict
from pipeline.scoring.comparison import direction_error_deg, position_error_cm, state_error

Array = NDArray[np.float64]


def marker_corners_camera1(truth: dict[str, Any], frame: int) -> dict[int, Array]:
    """True corners (camera-1 frame) of every marker in frame ``frame`` of a truth file."""
    poses = truth["frames"][frame]["link_poses"]
    return {
        int(i): transform_points(np.asarray(poses[m["link"]]), np.asarray(m["corners_link"]))
        for i, m in truth["markers"].items()
    }


def corner_errors_mm(frames: list[FrameMarkers], truth: dict[str, Any]) -> Array:
    """3-D error of every triangulated corner, millimetres."""
    errors = []
    for index, frame in enumerate(frames):
        true = marker_corners_camera1(truth, index)
        for marker_id, corners in frame.points.items():
            errors.append(np.linalg.norm(corners - true[marker_id], axis=1))
    return np.concatenate(errors) * 1000 if errors else np.empty(0)


def pose_errors(tracks: dict[str, PartTrack], truth: dict[str, Any]) -> tuple[Array, Array]:
    """Per frame and part: error of its motion since its first sighting (mm at its markers, degrees).

    Parts are named after their URDF links, as the recorder's ``rig.json`` names them."""
    translation, rotation = [], []
    for name, track in tracks.items():
        first = next((i for i, p in enumerate(track.poses) if p is not None), None)
        if first is None:
            continue
        true_first = np.asarray(truth["frames"][first]["link_poses"][name])
        centroid = np.append(np.concatenate(list(track.layout.values())).mean(axis=0), 1.0)
        first_pose = track.poses[first]
        assert first_pose is not None
        point = first_pose @ centroid  # the markers' centre in camera 1 at first sight
        for index, pose in enumerate(track.poses):
            if pose is None:
                continue
            true_pose = np.asarray(truth["frames"][index]["link_poses"][name])
            estimated = pose @ np.linalg.inv(first_pose)
            actual = true_pose @ np.linalg.inv(true_first)
            translation.append(np.linalg.norm((estimated @ point)[:3] - (actual @ point)[:3]) * 1000)
            error = Rotation.from_matrix(estimated[:3, :3] @ actual[:3, :3].T)
            rotation.append(np.degrees(error.magnitude()))
    return np.asarray(translation), np.asarray(rotation)


def score_oksm(estimated: OKSM, truth: dict[str, Any]) -> dict[str, Any]:
    """Axis direction (deg), position (mm) and state errors per joint, and whether the order is right."""
    true = oksm_from_dict(truth["oksm"])
    by_link = {joint.link: joint for joint in true.joints}
    joints = []
    for joint in estimated.joints:
        reference = by_link.get(joint.link)
        if reference is None:
            joints.append({"link": joint.link, "matched": False})
            continue
        joints.append(
            {
                "link": joint.link,
                "matched": True,
                "type_right": joint.type == reference.type,
                "direction_deg": direction_error_deg(joint, reference),
                "position_mm": position_error_cm(joint, reference) * 10,
                "state_error": state_error(joint, reference),
                "state_unit": "deg" if reference.type.value == "revolute" else "cm",
            }
        )
    return {
        "joints": joints,
        "dof_right": estimated.dof == true.dof,
        "order_right": [j.link for j in estimated.joints] == [j.link for j in true.joints],
    }
