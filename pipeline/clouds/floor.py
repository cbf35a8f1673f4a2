"""The floor and walls around an object, found in a cloud, and the gravity-aligned pose the floor gives."""

from __future__ import annotations

import numpy as np
import open3d as o3d
from numpy.typing import NDArray

from pipeline.geometry import gravity_rotation
from pipeline.geometry.planes import dominant_plane

Array = NDArray[np.float64]

#: Planes tried, largest first, when looking for the floor and the walls.
MAX_PLANES = 4
#: A wall: an upright plane seen at least this wide and this high (m); a camera looking down
#: at an object sees a wall's lower half metre or so behind it.
WALL_SPAN = 0.5
WALL_HEIGHT = 0.4


def _sparse(cloud: Array) -> Array:
    """``cloud`` on a 1 cm voxel grid (RANSAC counts then weigh surface, not pixel density)."""
    voxels = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud)).voxel_down_sample(0.01)
    return np.asarray(voxels.points)


def _planes(points: Array, threshold: float, least: float) -> list[tuple[Array, Array]]:
    """(plane, its inlier points) of up to ``MAX_PLANES`` planes, each the dominant one of the
    points the planes before it left, while it holds at least ``least`` of all the points."""
    found, rest = [], points
    for _ in range(MAX_PLANES):
        if len(rest) < 3:
            break
        plane, inliers = dominant_plane(rest, threshold, 300)
        if inliers.sum() < least * len(points):
            break
        found.append((plane, rest[inliers]))
        rest = rest[~inliers]
    return found


def floor_plane(cloud: Array, threshold: float = 0.012) -> Array | None:
    """The floor, when the largest plane (RANSAC on a 1 cm voxel grid) holds a fifth of the
    points: of the planes holding a tenth each (up to ``MAX_PLANES``), those whose normal is
    within 0.1 of the one nearest camera -y (cameras look at objects with little roll; a wall
    facing a camera that looks down has its normal farther from it), and of those the lowest
    (a table or cabinet top is level too); (a, b, c, d) with the normal pointing up (towards
    -y), or None when no plane's normal is within 60° of camera -y."""
    points = _sparse(cloud)
    planes = _planes(points, threshold, 0.1)
    if not planes or len(planes[0][1]) < 0.2 * len(points):
        return None
    level = [-p if p[1] > 0 else p for p, _ in planes if abs(p[1]) >= 0.5]
    if not level:
        return None
    best = max(abs(p[1]) for p in level)
    level = [p for p in level if abs(p[1]) >= best - 0.1]
    return max(level, key=lambda p: float(np.mean(points @ p[:3] + p[3] > -threshold)))


def wall_planes(cloud: Array, floor: Array | None, moved: Array, threshold: float = 0.012) -> list[Array]:
    """Walls: planes (found as ``floor_plane`` finds the floor) upright to the floor, at least
    ``WALL_SPAN`` wide and ``WALL_HEIGHT`` high as seen, with the ``moved`` points (what moves
    during the demonstration, seen before and after) in front of them or on them, none behind.
    A face of the object has the inside its moving parts open onto behind it, so it is not
    taken for a wall.
    (a, b, c, d) each, the camera on its positive side; none without a floor or motion."""
    if floor is None or len(moved) < 20:
        return []
    walls = []
    for plane, inliers in _planes(_sparse(cloud), threshold, 0.05):
        if abs(plane[:3] @ floor[:3]) > 0.5:  # the floor, or another level surface
            continue
        across = np.cross(plane[:3], floor[:3])
        across /= np.linalg.norm(across)
        facing = plane if plane[3] > 0 else -plane  # the camera (origin) on its positive side
        wide = np.ptp(inliers @ across) >= WALL_SPAN and np.ptp(inliers @ floor[:3]) >= WALL_HEIGHT
        distance = moved @ facing[:3] + facing[3]  # on the plane: what moved in front of it later
        if wide and np.mean(distance > 2 * threshold) >= 0.5 and np.mean(distance < -2 * threshold) <= 0.02:
            walls.append(facing)
    return walls


def off_walls(cloud: Array, walls: list[Array], clearance: float = 0.02) -> Array:
    """The points more than ``clearance`` in front of every wall (on the camera's side)."""
    keep = np.ones(len(cloud), bool)
    for wall in walls:
        keep &= cloud @ wall[:3] + wall[3] > clearance
    return cloud[keep]


def gravity_pose(up: Array) -> Array:
    """A world_from_camera rotation (4x4, no translation) whose world z is ``up`` (camera
    frame), world x the camera's x made horizontal."""
    pose = np.eye(4)
    pose[:3, :3] = gravity_rotation(up)
    return pose
