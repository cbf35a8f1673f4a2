"""Joint fitting: which joint a link's motion shows (rigid / prismatic / revolute) and its axis."""

from pipeline.fitting.result import MODELS, FitConfig, JointFit, ModelFit
from pipeline.fitting.select import (
    TrackError,
    fit_point_track,
    fit_pose_track,
    fit_track,
    poses_from_point_tracks,
)

__all__ = [
    "MODELS",
    "FitConfig",
    "JointFit",
    "ModelFit",
    "TrackError",
    "fit_point_track",
    "fit_pose_track",
    "fit_track",
    "poses_from_point_tracks",
]
