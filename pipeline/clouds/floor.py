"""The floor under an object, found in a cloud, and the gravity-aligned pose it gives."""

from __future__ import annotations

import numpy as np
import open3d as o3d
from numpy.typing import NDArray

from pipeline.geometry import gravity_rotation
from pipeline.geometry.planes import dominant_plane

Array = NDArray[np.float64]


def floor_plane(cloud: Array, threshold: float = 0.012) -> Array | None:
    """The floor: the dominant plane (RANSAC on a 1 cm voxel grid) when it holds a fifth of the
    points and faces camera y (cameras look at objects with little roll); (a, b, c, d) with
    the normal pointing up (towards -y), or None."""
    sparse = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud)).voxel_down_sample(0.01)
    plane, inliers = dominant_plane(np.asarray(sparse.points), threshold, 300)
    if inliers.sum() < 0.2 * len(sparse.points) or abs(plane[1]) < 0.5:
        return None
    return -plane if plane[1] > 0 else plane


def gravity_pose(up: Array) -> Array:
    """A world_from_camera rotation (4x4, no translation) whose world z is ``up`` (camera
    frame), world x the camera's x made horizontal."""
    pose = np.eye(4)
    pose[:3, :3] = gravity_rotation(up)
    return pose
