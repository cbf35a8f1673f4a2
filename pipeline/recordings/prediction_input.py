"""A new recording to Pokenet's input, with no ground truth: ingest, cut the object, sample.

Nothing here reads markers or truth. The object is the scene cluster in front of camera 1:
the floor (the dominant plane, found in frame 0: the cameras stand still) is removed, the
points are clustered (open3d DBSCAN) and the cluster nearest the image centre is kept; its
bounding box, grown by ``margin`` so that opening parts stay inside, cuts every frame.
``frames`` frames evenly spread over the recording are farthest-point sampled to ``points``
points each. A hand in the scene stays in the cloud (the simulated samples leave it out).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import open3d as o3d
from numpy.typing import NDArray

from pipeline.clouds.floor import floor_plane, gravity_pose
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


def above_floor(cloud: Array, plane: Array | None, clearance: float = 0.015) -> Array:
    """The points more than ``clearance`` above the floor plane (all when there is none)."""
    if plane is None:
        return cloud
    return cloud[cloud @ plane[:3] + plane[3] > clearance]


def _object_box(cloud: Array, plane: Array | None, margin: float, source: Path) -> tuple[Array, Array]:
    """The bounding box of the cluster nearest the optical axis, grown by ``margin`` of its size."""
    scene = above_floor(cloud, plane)
    if len(scene) < 100:
        raise RecordingError(
            source, f"camera 1 sees only {len(scene)} points off the floor in the first frame"
        )
    sparse = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(scene)).voxel_down_sample(0.01)
    xyz = np.asarray(sparse.points)
    labels = np.asarray(sparse.cluster_dbscan(eps=0.03, min_points=10))
    if (labels >= 0).sum() == 0:
        raise RecordingError(source, "no object found in front of camera 1 (no point cluster)")
    off_axis = np.hypot(xyz[:, 0] / xyz[:, 2], xyz[:, 1] / xyz[:, 2])
    candidates = labels >= 0
    nearest = labels[candidates][int(np.argmin(off_axis[candidates]))]
    chosen = xyz[labels == nearest]
    low, high = chosen.min(axis=0), chosen.max(axis=0)
    grow = margin * (high - low).max()
    return low - grow, high + grow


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
    if len(depths) < frames:
        raise RecordingError(source, f"{len(depths)} stereo frames, fewer than the {frames} a sample needs")
    chosen = np.linspace(0, len(depths) - 1, frames).round().astype(np.int64)
    first = backproject(depths[chosen[0]].astype(np.float32) / 1000.0, K)
    plane = floor_plane(first)  # the cameras stand still: one floor for the whole recording
    low, high = _object_box(first, plane, margin, source)
    rng = np.random.default_rng(seed)
    cloud = np.empty((frames, points, 3), np.float32)
    for k, index in enumerate(chosen):
        xyz = above_floor(backproject(depths[index].astype(np.float32) / 1000.0, K), plane)
        xyz = xyz[np.all((xyz >= low) & (xyz <= high), axis=1)]
        if len(xyz) < 50:
            raise RecordingError(source, f"frame {index}: only {len(xyz)} object points")
        cloud[k], _ = farthest_point_sample(xyz, np.zeros(len(xyz), np.int16), points, rng)
    pose = gravity_pose(plane[:3]) if plane is not None else np.eye(4)
    return RecordingInput(cloud, K, chosen, len(depths), pose)
