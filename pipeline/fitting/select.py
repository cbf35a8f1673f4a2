"""Joint fitting by model selection: rigid, prismatic or revolute, whichever has the lowest BIC."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from pipeline.fitting import points as point_models
from pipeline.fitting import poses as pose_models
from pipeline.fitting.result import FitConfig, JointFit
from pipeline.geometry import make_transform

Array = NDArray[np.float64]

#: Fewest frames a track needs for the revolute model's minimal sample and a fair BIC.
MIN_FRAMES = 4


class TrackError(ValueError):
    """A track cannot be fitted (wrong shape, too short, NaN)."""


def _checked(track: ArrayLike, tail: tuple[int, ...], name: str) -> Array:
    array = np.asarray(track, dtype=np.float64)
    if array.ndim != 1 + len(tail) or array.shape[1:] != tail:
        raise TrackError(f"{name}: expected shape (N, {', '.join(map(str, tail))}), got {array.shape}")
    if len(array) < MIN_FRAMES:
        raise TrackError(f"{name}: needs at least {MIN_FRAMES} frames, got {len(array)}")
    if not np.all(np.isfinite(array)):
        raise TrackError(f"{name}: contains NaN or inf")
    return array


def fit_point_track(points: ArrayLike, config: FitConfig | None = None) -> JointFit:
    """Fit the three models to one point's track (N, 3) in the parent's frame."""
    config = config or FitConfig()
    track = _checked(points, (3,), "point track")
    rng = np.random.default_rng(config.seed)
    revolute = point_models.fit_revolute(track, config, rng)
    if np.degrees(np.ptp(revolute.states)) < config.min_revolute_sweep_deg:
        revolute = replace(revolute, admissible=False)
    return JointFit(
        fits={
            "rigid": point_models.fit_rigid(track, config),
            "prismatic": point_models.fit_prismatic(track, config, rng),
            "revolute": revolute,
        }
    )


def fit_pose_track(poses: ArrayLike, config: FitConfig | None = None) -> JointFit:
    """Fit the three models to a link's poses (N, 4, 4) relative to its parent."""
    config = config or FitConfig()
    track = _checked(poses, (4, 4), "pose track")
    rng = np.random.default_rng(config.seed)
    return JointFit(
        fits={
            "rigid": pose_models.fit_rigid(track, config),
            "prismatic": pose_models.fit_prismatic(track, config, rng),
            "revolute": pose_models.fit_revolute(track, config, rng),
        }
    )


def poses_from_point_tracks(tracks: ArrayLike) -> Array:
    """Poses (N, 4, 4) of a rigid body from the tracks (N, M >= 3, 3) of points on it.

    Each frame's pose maps frame 0's points onto that frame's (Kabsch, scipy's
    ``Rotation.align_vectors``), composed so that the body frame sits at frame 0's centroid.
    """
    array = np.asarray(tracks, dtype=np.float64)
    if array.ndim != 3 or array.shape[2] != 3 or array.shape[1] < 3:
        raise TrackError(f"point tracks: expected shape (N, M >= 3, 3), got {array.shape}")
    centroids = array.mean(axis=1)
    reference = array[0] - centroids[0]
    rotations = [
        Rotation.align_vectors(frame - c, reference)[0] for frame, c in zip(array, centroids, strict=True)
    ]
    return make_transform(Rotation.concatenate(rotations), centroids)


def fit_track(track: ArrayLike, config: FitConfig | None = None) -> JointFit:
    """Fit a track of any supported form: poses (N,4,4), one point (N,3), or points (N,M>=3,3)."""
    array = np.asarray(track, dtype=np.float64)
    if array.ndim == 3 and array.shape[1:] == (4, 4):
        return fit_pose_track(array, config)
    if array.ndim == 2:
        return fit_point_track(array, config)
    if array.ndim == 3 and array.shape[1] == 1:
        return fit_point_track(array[:, 0], config)
    if array.ndim == 3:
        return fit_pose_track(poses_from_point_tracks(array), config)
    raise TrackError(f"track: unsupported shape {array.shape}")
