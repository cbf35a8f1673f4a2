"""Synthetic checks of the joint fitting: noise 1 mm / 0.5 deg, a sweep of axes."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pipeline.fitting import FitConfig, TrackError, fit_point_track, fit_pose_track, fit_track
from pipeline.geometry import (
    axis_angle_deg,
    make_transform,
    nearest_point_on_line,
    point_line_distance,
    rotation_about_axis,
)

NOISE_M = 0.001
NOISE_RAD = np.radians(0.5)


def _noisy(poses: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    noisy = poses.copy()
    noisy[:, :3, 3] += rng.normal(scale=NOISE_M, size=(len(poses), 3))
    turn = Rotation.from_rotvec(rng.normal(scale=NOISE_RAD / np.sqrt(3), size=(len(poses), 3)))
    noisy[:, :3, :3] = (turn * Rotation.from_matrix(poses[:, :3, :3])).as_matrix()
    return noisy


def _scene(seed: int, kind: str, frames: int = 60) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """True poses of a link moving about/along a random axis, its direction, point and states."""
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    point = rng.uniform(-0.5, 0.5, 3) + np.array([0.0, 0.0, 1.5])
    start = make_transform(Rotation.random(random_state=seed), point + rng.uniform(-0.4, 0.4, 3))
    if kind == "revolute":
        states = np.linspace(0.0, rng.uniform(np.radians(30), np.radians(110)), frames)
        poses = rotation_about_axis(direction, point, states) @ start
    else:
        states = np.linspace(0.0, rng.uniform(0.1, 0.5), frames)
        poses = np.repeat(start[None], frames, axis=0)
        poses[:, :3, 3] += states[:, None] * direction
    return poses, direction, nearest_point_on_line(start[:3, 3], point, direction), states


@pytest.mark.parametrize("kind", ["revolute", "prismatic"])
def test_pose_fit_sweep_of_axes(kind: str) -> None:
    worst_direction, worst_position = 0.0, 0.0
    for seed in range(12):
        poses, direction, reference, states = _scene(seed, kind)
        fit = fit_pose_track(_noisy(poses, np.random.default_rng(100 + seed)))
        assert fit.model == kind, f"seed {seed}: {fit.scores}"
        best = fit.best
        assert best.direction is not None and best.position is not None
        worst_direction = max(worst_direction, float(axis_angle_deg(best.direction, direction)))
        if kind == "revolute":
            worst_position = max(
                worst_position, float(point_line_distance(reference, best.position, best.direction))
            )
        # States are relative to frame 0, whose own noise (1 mm a side) they all carry.
        np.testing.assert_allclose(best.states, states, atol=np.radians(2) if kind == "revolute" else 0.008)
    print(f"{kind}: worst direction {worst_direction:.3f} deg, worst position {worst_position * 1000:.2f} mm")
    assert worst_direction < 1.0
    assert worst_position < 0.005


def test_rigid_link_is_rigid() -> None:
    poses, *_ = _scene(3, "prismatic")
    still = np.repeat(poses[:1], 40, axis=0)
    fit = fit_pose_track(_noisy(still, np.random.default_rng(0)))
    assert fit.model == "rigid"
    with pytest.raises(ValueError, match="rigid"):
        fit.to_joint(anchor=np.zeros(3))


def test_point_tracks_of_several_points_go_through_kabsch() -> None:
    poses, direction, reference, _ = _scene(5, "revolute")
    body = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]])
    tracks = np.einsum("nij,mj->nmi", poses[:, :3, :3], body) + poses[:, None, :3, 3]
    tracks += np.random.default_rng(1).normal(scale=NOISE_M, size=tracks.shape)
    fit = fit_track(tracks)
    assert fit.model == "revolute"
    joint = fit.to_joint(anchor=tracks[0].mean(axis=0))
    assert axis_angle_deg(joint.direction, direction) < 1.0
    assert point_line_distance(reference, joint.position, joint.direction) < 0.005


def test_single_point_circle_robust_to_outliers() -> None:
    rng = np.random.default_rng(2)
    angles = np.linspace(0, np.radians(90), 200)
    centre, radius = np.array([0.3, -0.2, 1.2]), 0.4
    points = centre + radius * np.stack([np.cos(angles), np.zeros_like(angles), np.sin(angles)], axis=1)
    points += rng.normal(scale=NOISE_M, size=points.shape)
    outliers = rng.choice(len(points), size=20, replace=False)
    points[outliers] += rng.uniform(-0.3, 0.3, size=(20, 3))
    fit = fit_point_track(points)
    assert fit.model == "revolute"
    best = fit.best
    assert best.direction is not None and best.position is not None
    assert axis_angle_deg(best.direction, [0.0, 1.0, 0.0]) < 1.0
    assert point_line_distance(centre, best.position, best.direction) < 0.005
    assert (~best.inliers[outliers]).mean() > 0.8  # most planted outliers are flagged
    assert np.degrees(best.states[-1]) == pytest.approx(90.0, abs=2.0)


def test_straight_point_track_is_prismatic() -> None:
    rng = np.random.default_rng(3)
    points = np.outer(np.linspace(0, 0.4, 100), [0.6, 0.0, 0.8]) + np.array([0.1, 0.2, 1.0])
    fit = fit_point_track(points + rng.normal(scale=NOISE_M, size=points.shape))
    assert fit.model == "prismatic"
    assert fit.best.states[-1] == pytest.approx(0.4, abs=0.005)
    assert set(fit.scores) == {"rigid", "prismatic", "revolute"}


def test_short_arc_is_not_taken_for_a_hinge_without_orientation() -> None:
    # 15 deg of a 1.5 m circle: a 13 mm bow, clear of the 5 mm noise floor, yet short.
    angles = np.linspace(0, np.radians(15), 100)
    points = 1.5 * np.stack([np.cos(angles), np.zeros_like(angles), np.sin(angles)], axis=1)
    fit = fit_point_track(points, FitConfig(min_revolute_sweep_deg=20.0))
    assert not fit.fits["revolute"].admissible
    assert fit.model == "prismatic"
    assert fit_point_track(points, FitConfig(min_revolute_sweep_deg=0.0)).model == "revolute"


@pytest.mark.parametrize(
    ("track", "words"),
    [
        (np.zeros((2, 3)), "at least 4 frames"),
        (np.full((10, 3), np.nan), "NaN"),
        (np.zeros((10, 2, 3)), "M >= 3"),
    ],
)
def test_bad_tracks_are_refused(track: np.ndarray, words: str) -> None:
    with pytest.raises(TrackError, match=words):
        fit_track(track)
