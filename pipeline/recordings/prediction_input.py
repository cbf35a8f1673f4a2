"""A new recording to Pokenet's input, with no ground truth: ingest, cut the object, sample.

Nothing here reads markers or truth. The object is found in camera 1's first frame (the
cameras stand still): the floor and the walls (``clouds.floor``) are removed, the rest is
clustered (open3d DBSCAN, 3 cm reach), and the cluster holding most of what moves during the
demonstration (depth changed between the first and the last frame) is the object, else the
one nearest the image centre. Clustered again at 1.5 cm, it keeps the piece that moves: clutter
a marker card or a part comes within 3 cm of is cut off. Its bounding box, grown by
``margin`` so that opening parts stay inside, cuts every frame, and of each frame the 1.5 cm
clusters that come within 1.5 cm of the object's frame-0 points are kept; a box wider than
``MAX_CROP_M`` is refused (walls or clutter taken for the object).
``frames`` frames evenly spread over the recording are farthest-point sampled to ``points``
points each. A hand in the scene stays in the cloud, as in the simulated samples (``hand_in_cloud``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import open3d as o3d
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from pipeline.clouds.floor import floor_plane, gravity_pose, off_walls, wall_planes
from pipeline.clouds.motion import moved_points
from pipeline.clouds.pinhole import backproject
from pipeline.clouds.sampling import farthest_point_sample
from pipeline.recordings.formats import Recording, RecordingError
from pipeline.recordings.ingest import IngestConfig, ingest_recording

Array = NDArray[np.float64]


@dataclass
class RecordingInput:
    """A recording turned into one model input."""

    points: NDArray[np.float32]
    """(T, N, 3) object points per frame, camera 1's frame, metres."""
    intrinsics: Array
    """(3, 3) camera 1's K."""
    frame_indices: NDArray[np.int64]
    """Which stereo frames of the recording were used."""
    total_frames: int
    """Stereo frames in the recording."""
    camera_pose: NDArray[np.float64]
    """(4, 4) a gravity-aligned world_from_camera (rotation only) from the floor, identity
    when no floor was found (the model then takes the camera's -y as up)."""
    crop: ObjectCrop
    """Where the object was found, and what was removed around it."""


def camera1_depths(
    path: str | Path, config: IngestConfig | None = None
) -> tuple[list[NDArray[np.uint16]], Array]:
    """Every paired frame's camera-1 depth (millimetres) and camera 1's K; ``RecordingError``
    naming the file when it cannot be read."""
    depths: list[NDArray[np.uint16]] = []
    intrinsics: list[Array] = []

    def keep(row: dict[str, Any]) -> None:
        depths.append(np.array(row["depth"][0], np.uint16))
        if not intrinsics:
            intrinsics.append(np.asarray(row["intrinsics"][0], np.float64))

    with Recording(path) as recording:
        ingest_recording(recording, config or IngestConfig(), keep, Path(path).name)
    return depths, intrinsics[0]


#: The widest object crop believed (m): more than the largest kitchen object, opened.
MAX_CROP_M = 2.5
#: DBSCAN reach (m) that finds the object: its parts stay one cluster across their gaps.
OBJECT_REACH_M = 0.03
#: DBSCAN reach (m) that cuts the object off what it touches: on the 1 cm grid, face and edge
#: neighbours only, so that clutter 2 cm from a marker card is no longer part of the object.
CUT_REACH_M = 0.015


def above_floor(cloud: Array, plane: Array | None, clearance: float = 0.015) -> Array:
    """The points more than ``clearance`` above the floor plane (all when there is none)."""
    if plane is None:
        return cloud
    return cloud[cloud @ plane[:3] + plane[3] > clearance]


@dataclass(frozen=True)
class ObjectCrop:
    """Where the object is in camera 1's frames."""

    low: Array
    """The crop box's low corner (camera 1's frame): the object's frame-0 box, grown."""
    high: Array
    """Its high corner."""
    core: Array
    """The object's frame-0 points (1 cm grid): a frame's point cluster that touches them is the object."""
    walls: list[Array]
    """The walls removed (``clouds.floor.wall_planes``)."""


def _object_crop(
    cloud: Array, moved: tuple[Array, Array], plane: Array | None, margin: float, source: Path
) -> ObjectCrop:
    """The object's cluster's box and the crop grown from it by ``margin`` of its size."""
    walls = wall_planes(cloud, plane, np.concatenate(moved))
    scene = off_walls(above_floor(cloud, plane), walls)
    if len(scene) < 100:
        raise RecordingError(source, f"camera 1 sees only {len(scene)} points off the floor and walls")
    xyz, labels = _clusters(scene)
    if (labels >= 0).sum() == 0:
        raise RecordingError(source, "no object found in front of camera 1 (no point cluster)")
    moving = off_walls(above_floor(moved[0], plane), walls)
    chosen = _moving_cluster(xyz, labels, moving)
    if chosen is None:
        off_axis = np.hypot(xyz[:, 0] / xyz[:, 2], xyz[:, 1] / xyz[:, 2])
        candidates = labels >= 0
        chosen = labels[candidates][int(np.argmin(off_axis[candidates]))]
    cluster = xyz[labels == chosen]
    fine = _grid_labels(cluster, CUT_REACH_M, 5)
    piece = _moving_cluster(cluster, fine, moving)
    if piece is not None:
        cluster = cluster[fine == piece]
    low, high = cluster.min(axis=0), cluster.max(axis=0)
    grow = margin * (high - low).max()
    span = float((high - low).max())
    if span > MAX_CROP_M:
        raise RecordingError(
            source,
            f"the object crop spans {span:.1f} m (more than {MAX_CROP_M} m): a wall or clutter was "
            f"taken for the object ({len(walls)} wall(s) found and removed)",
        )
    return ObjectCrop(low - grow, high + grow, cluster, walls)


def _clusters(
    xyz: Array, reach: float = OBJECT_REACH_M, min_points: int = 10
) -> tuple[Array, NDArray[np.int64]]:
    """``xyz`` on a 1 cm grid and its DBSCAN labels (-1: noise)."""
    grid = np.asarray(o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz)).voxel_down_sample(0.01).points)
    return grid, _grid_labels(grid, reach, min_points)


def _grid_labels(grid: Array, reach: float, min_points: int) -> NDArray[np.int64]:
    """DBSCAN labels of points already on the 1 cm grid (open3d; -1: noise)."""
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(grid))
    return np.asarray(cloud.cluster_dbscan(eps=reach, min_points=min_points))


def touching(xyz: Array, core: Array, reach: float = CUT_REACH_M) -> Array:
    """The points of ``xyz`` in clusters (``CUT_REACH_M``) that come within ``reach`` of the
    points ``core``: the object as it opens and what holds it (a hand), without clutter."""
    grid, labels = _clusters(xyz, CUT_REACH_M, 5)
    if not len(grid):
        return xyz
    distance, _ = cKDTree(core).query(grid, distance_upper_bound=reach)
    kept = {int(label) for label in np.unique(labels[np.isfinite(distance) & (labels >= 0)])}
    if not kept:
        return xyz
    _, nearest = cKDTree(grid).query(xyz)
    return xyz[np.isin(labels[nearest], list(kept))]


def _moving_cluster(xyz: Array, labels: NDArray[np.int64], moved: Array) -> int | None:
    """The cluster label holding most of the ``moved`` points (within 2 cm), or None if none do."""
    if len(moved) < 20:
        return None
    tree = o3d.geometry.KDTreeFlann(o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz)))
    votes: dict[int, int] = {}
    for point in moved[:: max(1, len(moved) // 2000)]:
        found, index, _ = tree.search_radius_vector_3d(point, 0.02)
        if found:
            label = int(labels[index[0]])
            if label >= 0:
                votes[label] = votes.get(label, 0) + 1
    return max(votes, key=lambda label: votes[label]) if votes else None


def recording_input(
    path: str | Path,
    frames: int = 12,
    points: int = 1024,
    margin: float = 0.3,
    seed: int = 0,
    config: IngestConfig | None = None,
) -> RecordingInput:
    """The model input of the recording at ``path`` (see the module docstring)."""
    source = Path(path)
    depths, K = camera1_depths(source, config)
    return object_input(depths, K, frames, points, np.random.default_rng(seed), margin, source)


def object_input(
    depths: list[NDArray[np.uint16]],
    K: Array,
    frames: int,
    points: int,
    rng: np.random.Generator,
    margin: float = 0.3,
    source: Path = Path("recording"),
) -> RecordingInput:
    """The model input of camera 1's ``depths`` (millimetres, every frame of a recording) with
    intrinsics ``K``: the object cut as the module docstring says, ``frames`` frames of
    ``points`` points; ``RecordingError`` naming ``source`` when there is no object to cut."""
    if len(depths) < frames:
        raise RecordingError(source, f"{len(depths)} stereo frames, fewer than the {frames} a sample needs")
    chosen = np.linspace(0, len(depths) - 1, frames).round().astype(np.int64)
    metres = {int(i): depths[i].astype(np.float32) / np.float32(1000.0) for i in chosen}  # only those used
    first = backproject(metres[chosen[0]], K)
    plane = floor_plane(first)  # the cameras stand still: one floor for the whole recording
    moved = moved_points(metres[chosen[0]], metres[chosen[-1]], K)
    crop = _object_crop(first, moved, plane, margin, source)
    cloud = np.empty((frames, points, 3), np.float32)
    for k, index in enumerate(chosen):
        xyz = object_points(backproject(metres[index], K), plane, crop)
        if len(xyz) < 50:
            raise RecordingError(source, f"frame {index}: only {len(xyz)} object points")
        cloud[k], _ = farthest_point_sample(xyz, np.zeros(len(xyz), np.int16), points, rng)
    pose = gravity_pose(plane[:3]) if plane is not None else np.eye(4)
    return RecordingInput(cloud, K, chosen, len(depths), pose, crop)


def object_points(xyz: Array, plane: Array | None, crop: ObjectCrop) -> Array:
    """A frame's object points: off the floor and walls, in the crop, in clusters touching the object."""
    xyz = off_walls(above_floor(xyz, plane), crop.walls)
    return touching(xyz[np.all((xyz >= crop.low) & (xyz <= crop.high), axis=1)], crop.core)
