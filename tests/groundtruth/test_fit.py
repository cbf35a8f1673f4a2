"""The ground-truth fit on part tracks: joints that stand, and joints too weakly evidenced."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pipeline.geometry import make_transform
from pipeline.groundtruth.fit import JointEvidence, ground_truth_oksm
from pipeline.groundtruth.links import PartTrack
from pipeline.oksm import oksm_to_dict

FRAMES = 40
LAYOUT = {0: np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.05, 0.05, 0.0], [0.0, 0.05, 0.0]])}


def _track(name: str, poses: list[np.ndarray]) -> PartTrack:
    track = PartTrack(name, dict(LAYOUT))
    track.poses = list(poses)
    return track


def _tracks(part: list[np.ndarray]) -> dict[str, PartTrack]:
    base = [make_transform(np.eye(3), [0.0, 0.0, 1.5])] * FRAMES
    return {"base": _track("base", base), "door": _track("door", part)}


def _door(rng: np.random.Generator, sweep_deg: float = 70.0) -> list[np.ndarray]:
    """A door 0.4 m from its hinge (vertical, at x = 0) opening by ``sweep_deg``, small noise."""
    poses = []
    for angle in np.radians(np.linspace(0.0, sweep_deg, FRAMES)):
        turn = Rotation.from_rotvec([0.0, angle, 0.0])
        centre = turn.apply([0.4, 0.0, 0.0]) + rng.normal(0.0, 0.001, 3)
        noise = Rotation.from_rotvec(rng.normal(0.0, np.radians(0.3), 3))
        poses.append(make_transform(noise * turn, centre + np.array([0.0, 0.0, 1.5])))
    return poses


def _slider(rng: np.random.Generator, travel_m: float) -> list[np.ndarray]:
    return [
        make_transform(np.eye(3), np.array([0.0, 0.0, 1.5 - d]) + rng.normal(0.0, 0.001, 3))
        for d in np.linspace(0.0, travel_m, FRAMES)
    ]


def test_a_well_seen_door_stands() -> None:
    oksm, fits = ground_truth_oksm(_tracks(_door(np.random.default_rng(0))), "base", "s", "microwave")
    assert [joint.type.value for joint in oksm.joints] == ["revolute"]
    assert fits[0].uncertain == ""


def test_a_joint_short_of_the_type_margin_is_uncertain_not_guessed() -> None:
    tracks = _tracks(_door(np.random.default_rng(0)))
    oksm, fits = ground_truth_oksm(tracks, "base", "s", "microwave", evidence=JointEvidence(1e12))
    assert oksm.joints == ()
    assert fits[0].part == "door" and "leads prismatic by" in fits[0].uncertain


def test_a_slider_travelling_metres_is_uncertain() -> None:
    rng = np.random.default_rng(1)
    _, short = ground_truth_oksm(_tracks(_slider(rng, 0.3)), "base", "s", "drawer")
    oksm, long = ground_truth_oksm(_tracks(_slider(rng, 2.5)), "base", "s", "drawer")
    assert short[0].model == "prismatic" and short[0].uncertain == ""
    assert oksm.joints == () and "travelling 2.50 m" in long[0].uncertain


def test_a_track_mostly_of_wild_poses_is_uncertain() -> None:
    rng = np.random.default_rng(2)
    poses = _door(rng)
    for k in rng.choice(FRAMES, size=FRAMES // 2, replace=False):  # pose jumps of PnP flips
        jump = rng.uniform(-1.0, 1.0, 3) + np.array([0.0, 0.0, 1.5])
        poses[k] = make_transform(Rotation.random(random_state=int(k)), jump)
    oksm, fits = ground_truth_oksm(_tracks(poses), "base", "s", "microwave")
    assert oksm.joints == ()
    assert "of the frames" in fits[0].uncertain


def test_a_base_never_seen_is_named() -> None:
    tracks = _tracks(_door(np.random.default_rng(3)))
    tracks["base"].poses = [None] * FRAMES
    with pytest.raises(ValueError, match=r"the base part 'base' is never seen"):
        ground_truth_oksm(tracks, "base", "s", "microwave")


def test_the_session_picture_names_an_uncertain_part_in_red(tmp_path: Path) -> None:
    import matplotlib.image

    from pipeline.groundtruth.session_pictures import plot_session

    tracks = _tracks(_slider(np.random.default_rng(4), 2.5))
    oksm, fits = ground_truth_oksm(tracks, "base", "s", "drawer")
    result = {
        "session": "s",
        "oksm": oksm_to_dict(oksm),
        "parts": [vars(fit) for fit in fits],
        "uncertain": {fit.part: fit.uncertain for fit in fits if fit.uncertain},
        "corners": [{}, {}],
        "extrinsics": {"source": "charuco"},
        "markers_per_frame": 0.0,
    }
    image = np.zeros((48, 64, 3), np.uint8)
    K = np.array([[60.0, 0.0, 32.0], [0.0, 60.0, 24.0], [0.0, 0.0, 1.0]])
    for name, uncertain in (("certain.png", {}), ("uncertain.png", result["uncertain"])):
        plot_session((image, image), K, {**result, "uncertain": uncertain}, tmp_path / name)
    firebrick = np.array([0.698, 0.133, 0.133])
    pixels = [matplotlib.image.imread(tmp_path / name)[..., :3] for name in ("certain.png", "uncertain.png")]
    red = [int((np.abs(p - firebrick) < 0.05).all(axis=-1).sum()) for p in pixels]
    assert red[0] == 0 and red[1] > 50


def _axis_error_deg(tracks: dict[str, PartTrack]) -> float:
    oksm, _ = ground_truth_oksm(tracks, "base", "s", "microwave")
    (joint,) = oksm.joints
    return float(np.degrees(np.arccos(min(1.0, abs(float(joint.direction @ [0.0, 1.0, 0.0]))))))


def test_a_static_base_seen_through_one_small_marker_is_averaged() -> None:
    """One 5 cm marker's pose turns by 5 degrees a frame while its corners stay within millimetres:
    the cameras stand still, and the door's axis comes from the base's mean pose."""
    rng = np.random.default_rng(1)
    tracks = _tracks(_door(rng))
    noisy = [
        make_transform(Rotation.from_rotvec(rng.normal(0.0, np.radians(3.0), 3)).as_matrix(), [0.0, 0.0, 1.5])
        for _ in range(FRAMES)
    ]
    tracks["base"] = _track("base", noisy)
    assert _axis_error_deg(tracks) < 1.0


def test_cameras_that_move_keep_the_base_pose_of_each_frame() -> None:
    """The whole rig drifts 20 cm and turns 10 degrees: the base's markers stray far past the
    static spread, and the door's motion relative to the base stays right."""
    rng = np.random.default_rng(2)
    tracks = _tracks(_door(rng))
    drift = [
        make_transform(
            Rotation.from_rotvec([0.0, 0.0, np.radians(10.0) * k / FRAMES]).as_matrix(),
            [0.2 * k / FRAMES, 0, 0],
        )
        for k in range(FRAMES)
    ]
    for track in tracks.values():
        track.poses = [None if p is None else move @ p for move, p in zip(drift, track.poses, strict=True)]
    assert _axis_error_deg(tracks) < 1.0
