"""An object's front from its depth clouds: the yaw of the face its doors and drawers are on.

Cabinets, fridges, microwaves, drawers and boxes are boxes: their visible vertical faces are
perpendicular to each other. The horizontal components of the surface normals (open3d, from
the points' neighbourhoods) therefore cluster at four yaws 90° apart, which a circular mean of
four times each normal's yaw finds without choosing a face first; that mean is then taken
again over the normals within a few degrees of it (edges and corners, whose normals lie
between two faces, would pull it off). Of the two faces turned towards the camera:
- where a lid opened (points new in the last frame rise above frame 0's top, which doors and
  drawers never make), the front is the face whose normal the lid's normals share, so that
  a lid's hinge comes out along the frame's y whichever side the camera saw the box from
  (the face facing the camera most directly is a quarter turn off beyond 45°);
- else motion tells where it can: the face along which the most frame-0 points move away
  during the demonstration (doors and drawers are on the front);
- else the face most directly facing the camera is taken.
A first frame without vertical faces (a closed laptop is a flat slab) leaves the faces to
the middle or last frame, where the opened lid stands up.
"""

from __future__ import annotations

import math

import numpy as np
import open3d as o3d
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from pipeline.geometry.transforms import gravity_frame

Array = NDArray[np.float64]

#: Half-widths (degrees of yaw) of the windows that refine the faces' yaw one after another:
#: the normals within each of the estimate so far are averaged again, so that those of edges,
#: corners, handles and noise, which lie between the faces, stop pulling it. The yaw of the
#: true axes of the test split's laptops, drawers and boxes in the frame found (the labels'
#: floor): means 0.53°, 0.32° and 0.17° before, 0.14°, 0.07° and 0.03° with every point.
REFINE_WINDOWS_DEG = (8.0, 4.0, 2.0)


def front_yaw(
    sequence: ArrayLike,
    neighbours: int = 16,
    max_tilt: float = 0.5,
    moved_share: float = 0.08,
    decisive_share: float = 0.3,
    max_points: int = 1024,
) -> float | None:
    """The yaw (radians, about z) of the outward front normal of the object seen in
    ``sequence`` (T, N, 3) or one cloud (N, 3), in a gravity-aligned frame (z up) whose origin
    is the camera; None when no frame looked at has enough near-horizontal normals
    (|n_z| < ``max_tilt``): frame 0, else the middle frame, else the last.

    A frame-0 point has moved when no later frame has a point within ``moved_share`` of the
    object's radius; motion picks the face when the moved points along it are more than
    ``decisive_share`` of all moved points and twice those along the other candidate. Faces
    found on a later frame are not tested by motion: the face nearest the camera is taken.
    Clouds of more than ``max_points`` are strided down to about that many. The shards'
    1024-point clouds are taken whole: strided to 512, a laptop's thin faces keep too few
    normals."""
    clouds = np.asarray(sequence, np.float64)
    clouds = clouds.reshape((1, *clouds.shape) if clouds.ndim == 2 else clouds.shape)
    clouds = clouds[:, :: max(1, clouds.shape[1] // max_points)]
    yaw = _front(clouds, neighbours, max_tilt, moved_share, decisive_share)
    return None if yaw is None else float(math.remainder(yaw, 2 * math.pi))


def _front(
    clouds: Array, neighbours: int, max_tilt: float, moved_share: float, decisive_share: float
) -> float | None:
    """``front_yaw`` of (T, N, 3) ``clouds``, not yet wrapped to (-pi, pi]."""
    first = _finite(clouds[0])
    # The middle and last frames: the joints open one after another and stay open.
    later = [len(clouds) // 2, len(clouds) - 1] if len(clouds) > 1 else []
    last = _finite(clouds[-1])
    faces = _faces(first, neighbours, max_tilt)
    if faces is None:
        found = (_faces(_finite(clouds[index]), neighbours, max_tilt) for index in dict.fromkeys(later))
        faces = next(filter(None, found), None)
        if faces is None:
            return None
        lid = _lid_face(first, last, faces[0], faces[1], neighbours, moved_share)
        return faces[0] if lid is None else lid
    nearest, beside, normals = faces
    if not later:
        return nearest
    lid = _lid_face(first, last, nearest, beside, neighbours, moved_share)
    if lid is not None:
        return lid
    moved = _moved(first, clouds[later], moved_share)
    along = [
        int((moved & (np.abs(normals[:, :2] @ [math.cos(c), math.sin(c)]) > 0.9)).sum())
        for c in (nearest, beside)
    ]
    if along[1] > 2 * along[0] and along[1] > decisive_share * moved.sum():
        return beside
    return nearest


def _finite(cloud: Array) -> Array:
    """The points of ``cloud`` (N, 3) without a NaN or infinite coordinate."""
    return cloud[np.isfinite(cloud).all(axis=1)]


def _faces(cloud: Array, neighbours: int, max_tilt: float) -> tuple[float, float, Array] | None:
    """The yaws of the two vertical faces of ``cloud`` turned most towards the camera (the
    origin), nearest first, and the cloud's normals; None with too few near-horizontal ones."""
    if len(cloud) < neighbours:
        return None
    surface = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud))
    surface.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(neighbours))
    normals = np.asarray(surface.normals)
    horizontal = np.abs(normals[:, 2]) < max_tilt
    if horizontal.sum() < neighbours:
        return None
    flat = normals[horizontal, :2]
    # Four times the yaw maps the four faces (and both signs of each normal) onto one angle.
    quadruple = 4 * np.arctan2(flat[:, 1], flat[:, 0])
    weights = np.linalg.norm(flat, axis=1)
    centre = float(np.angle((weights * np.exp(1j * quadruple)).sum()))
    centre = _refined(centre, quadruple, weights, neighbours)
    candidates = centre / 4 + np.arange(4) * (math.pi / 2)
    towards_camera = -cloud.mean(axis=0)[:2]
    facing = np.cos(candidates) * towards_camera[0] + np.sin(candidates) * towards_camera[1]
    nearest, beside = candidates[np.argsort(-facing)[:2]]
    return float(nearest), float(beside), normals


def _refined(centre: float, quadruple: Array, weights: Array, least: int) -> float:
    """The four-fold mean angle ``centre`` refined over ``REFINE_WINDOWS_DEG``: each pass
    averages again only the normals (``quadruple``, four times their yaws, with ``weights``)
    within the window of the estimate so far; a window with fewer than ``least`` normals
    ends the refinement."""
    for window in REFINE_WINDOWS_DEG:
        offset = np.angle(np.exp(1j * (quadruple - centre)))
        inside = np.abs(offset) < math.radians(4 * window)
        if inside.sum() < least:
            break
        centre += float(np.angle((weights[inside] * np.exp(1j * offset[inside])).sum()))
    return centre


def sequence_front_yaw(points: ArrayLike, world_from_camera: ArrayLike | None) -> float:
    """The front yaw (radians) of a camera-frame sequence ``points`` (T, N, 3) in its gravity
    frame (``gravity_frame`` of ``world_from_camera``); NaN where the clouds do not tell it.

    This is the ``sequence`` table's ``front_yaw`` column, estimated once when a sample is
    written so that loaders need not estimate it every epoch. Pass the points and the pose
    as stored (float32) to get exactly what a reader would estimate from the row."""
    gravity = gravity_frame(world_from_camera)
    found = front_yaw(np.asarray(points, np.float64) @ gravity.T)
    return math.nan if found is None else found


def _lid_face(
    first: Array, last: Array, nearest: float, beside: float, neighbours: int, share: float
) -> float | None:
    """Where a lid opened (points new in ``last``, no point of ``first`` within ``share`` of
    the radius, rise above ``first``'s top: a door or a drawer moves within the object's
    height), the one of two face yaws along which the normals of those points above the top
    point horizontally (``nearest`` on a tie); None where no lid opened."""
    if len(first) == 0 or len(last) < neighbours:
        return None
    radius = _radius(first)
    new = cKDTree(first).query(last)[0] > share * radius
    above = new & (last[:, 2] > first[:, 2].max() + share * radius)
    if above.sum() < neighbours:
        return None
    surface = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(last))
    surface.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(neighbours))
    # Only the part above the top: below it an opened box shows its inner walls, along both faces.
    flat = np.asarray(surface.normals)[above, :2]
    length = np.linalg.norm(flat, axis=1)
    flat = flat[length > 0.3] / length[length > 0.3, None]  # a lid opened by 18° or more
    along = [int((np.abs(flat @ [math.cos(c), math.sin(c)]) > 0.9).sum()) for c in (nearest, beside)]
    return beside if along[1] > along[0] else nearest


def _moved(first: Array, later: Array, share: float) -> NDArray[np.bool_]:
    """Which points of ``first`` lack a point of some ``later`` cloud within ``share`` of the
    object's radius."""
    gap = np.zeros(len(first))
    for cloud in map(_finite, later):
        if len(cloud):
            gap = np.maximum(gap, cKDTree(cloud).query(first)[0])
    radius = _radius(first)
    return gap > share * radius


def _radius(cloud: Array) -> float:
    """The largest distance of a point of ``cloud`` from its centroid: the scale of shares."""
    return float(np.linalg.norm(cloud - cloud.mean(axis=0), axis=1).max())


def yaw_rotation(yaw: float) -> Array:
    """(3, 3) rotation turning vectors by ``-yaw`` about z, so that the direction at ``yaw``
    becomes +x."""
    return np.asarray(Rotation.from_euler("z", -yaw).as_matrix(), np.float64)
