"""The axis refined on marker corners: a flap whose seen markers change, and a drawer."""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from pipeline.fitting import FitConfig, fit_pose_track
from pipeline.geometry import axis_angle_deg, make_transform, point_line_distance, rigid_fit
from pipeline.groundtruth.corner_fit import observations, refine_axis
from pipeline.groundtruth.fit import JointEvidence, ground_truth_oksm
from pipeline.groundtruth.links import PartTrack

SQUARE = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.05, 0.05, 0.0], [0.0, 0.05, 0.0]])
HINGE_DIRECTION = np.array([1.0, 0.0, 0.0])
HINGE_POINT = np.array([0.27, 0.3, 1.2])
"""The hinge's point nearest the markers' centroid, where the position error is measured."""
FRAMES = 60
CONFIG = FitConfig(sigma_position=0.003, sigma_rotation=math.radians(1.5))


def _flap_corners(seed: int) -> list[dict[int, np.ndarray]]:
    """Three markers on a flap turning 80° about the hinge; two leave the view at frame 20."""
    rng = np.random.default_rng(seed)
    offsets = {3: [0.1, 0.32, 1.1], 4: [0.25, 0.34, 1.1], 5: [0.4, 0.33, 1.12]}
    markers = {marker: SQUARE + np.array(offset) for marker, offset in offsets.items()}
    frames = []
    for t, angle in enumerate(np.radians(np.linspace(0.0, 80.0, FRAMES))):
        turn = Rotation.from_rotvec(angle * HINGE_DIRECTION)
        frames.append(
            {
                marker: turn.apply(corners - HINGE_POINT) + HINGE_POINT + rng.normal(0.0, 0.0012, (4, 3))
                for marker, corners in markers.items()
                if marker == 3 or t < 20
            }
        )
    return frames


def _flap_track(corners: list[dict[int, np.ndarray]]) -> PartTrack:
    """Poses as the tracker makes them: Kabsch of the first frame's layout to what is seen."""
    track = PartTrack("flap", {marker: c.copy() for marker, c in corners[0].items()})
    for seen in corners:
        layout = np.concatenate([track.layout[m] for m in seen])
        track.poses.append(rigid_fit(layout, np.concatenate(list(seen.values())))[0])
        track.corners.append(seen)
        track.sources.append("stereo")
    return track


def _hinge_error(direction: np.ndarray, point: np.ndarray) -> tuple[float, float]:
    """Direction (deg) and the true hinge point's distance from the line (mm)."""
    return float(axis_angle_deg(direction, HINGE_DIRECTION)), 1000 * float(
        point_line_distance(HINGE_POINT, point, direction)
    )


def test_a_flap_losing_markers_gets_its_hinge_from_the_corners() -> None:
    for seed in range(5):
        corners = _flap_corners(seed)
        fit = fit_pose_track(np.stack(_flap_track(corners).poses), CONFIG).best
        assert fit.direction is not None and fit.position is not None
        direction, point = refine_axis(
            "revolute", fit.direction, fit.position, fit.states - fit.states[0], observations(corners)
        )
        pose_degrees, pose_mm = _hinge_error(fit.direction, fit.position)
        degrees, mm = _hinge_error(direction, point)
        assert mm < 1.5 and mm < 0.5 * pose_mm, (seed, pose_mm, mm)
        assert degrees < 0.5, (seed, pose_degrees, degrees)


def test_the_ground_truth_uses_the_refined_hinge() -> None:
    corners = _flap_corners(0)
    base = PartTrack("base", {0: SQUARE.copy()}, [make_transform(np.eye(3), [0.0, 0.0, 0.0])] * FRAMES)
    base.corners = [{} for _ in range(FRAMES)]
    tracks = {"base": base, "flap": _flap_track(corners)}
    lenient = JointEvidence(min_inlier_share=0.0)  # the set's switch makes outliers of 40 % of the poses
    refined, _ = ground_truth_oksm(tracks, "base", "s", "box", CONFIG, evidence=lenient)
    kept, _ = ground_truth_oksm(tracks, "base", "s", "box", CONFIG, evidence=lenient, corner_scale_m=None)
    refined_mm = _hinge_error(refined.joints[0].direction, refined.joints[0].position)[1]
    kept_mm = _hinge_error(kept.joints[0].direction, kept.joints[0].position)[1]
    assert refined_mm < 1.0 < kept_mm


def test_a_drawer_keeps_its_direction_and_a_single_frame_changes_nothing() -> None:
    rng = np.random.default_rng(4)
    pull = np.array([0.0, 0.0, -1.0])
    start = SQUARE + np.array([0.1, 0.0, 1.0])
    corners = [{7: start + d * pull + rng.normal(0.0, 0.001, (4, 3))} for d in np.linspace(0.0, 0.3, 30)]
    tilted = np.array([0.05, 0.0, -1.0]) / np.linalg.norm([0.05, 0.0, -1.0])  # 2.9° off
    states = np.linspace(0.0, 0.3, 30)
    direction, point = refine_axis("prismatic", tilted, start[0], states, observations(corners))
    assert float(axis_angle_deg(direction, pull)) < 0.3
    assert np.array_equal(point, start[0])
    alone = refine_axis("prismatic", tilted, start[0], states, observations(corners[:1] + [{}] * 29))
    assert np.array_equal(alone[0], tilted)
