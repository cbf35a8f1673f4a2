"""The recorder's rig framing and marker placement (no rendering needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.distance import cdist

from pipeline.geometry import invert, transform_points
from pipeline.sim import procedural
from pipeline.sim.objects import SimObject
from pipeline.simrig.markers import MIN_SIDE_PX, Marker, place_decodable, place_markers
from pipeline.simrig.rig import RigConfig
from pipeline.simrig.session_recorder import RecorderConfig, plan_recording
from pipeline.simrig.tabs import crosses_sight


def _pixels(rig: RigConfig, world_from_camera: np.ndarray, points: np.ndarray) -> np.ndarray:
    camera = transform_points(invert(world_from_camera), points)
    return camera[:, :2] / camera[:, 2:] * rig.focal + np.array([rig.width, rig.height]) / 2


def test_the_rig_frames_every_point_from_the_nearest_distance() -> None:
    rig = RigConfig()
    points = np.random.default_rng(0).uniform([-0.4, -0.3, 0.0], [0.4, 0.3, 0.9], (500, 3))
    first, second = rig.poses(np.random.default_rng(1), points, np.array([1.0, 0.0, 0.0]))
    border = np.array([rig.width, rig.height])
    largest = 0.0
    for pose in (first, second):
        pixels = _pixels(rig, pose, points)
        assert (pixels > 0.05 * border).all() and (pixels < 0.95 * border).all()
        largest = max(largest, float(np.abs(pixels / border - 0.5).max()))
    assert largest > 0.43  # nearest: some point sits at the 6 % margin, none far inside it
    assert np.isclose(np.linalg.norm(first[:3, 3] - second[:3, 3]), rig.baseline)


def _placed(
    category: str, seed: int, folder: Path, size: float = 0.06
) -> tuple[SimObject, list[Marker], list[np.ndarray]]:
    """A recorder's object, its markers for the default rig and 7 configurations of its demonstration."""
    obj = procedural.generate(category, seed, folder)
    config = RecorderConfig()
    rng = np.random.default_rng([seed, 7])
    demo, _ = plan_recording(obj, config, rng)
    samples = [demo.qpos[i] for i in np.linspace(0, len(demo.qpos) - 1, 7).round().astype(int)]
    vertices = np.concatenate(
        [m.vertices for q in samples for m in obj.articulation.world_meshes(q).values()]
    )
    cameras = config.rig.poses(rng, vertices, obj.front)
    markers, _ = place_decodable(obj, cameras, samples, size, focal=config.rig.focal)  # as the recorder does
    return obj, markers, samples


def _shortest_edges(
    obj: SimObject, marker: Marker, q: np.ndarray, cameras: tuple[np.ndarray, np.ndarray]
) -> list[float]:
    rig = RigConfig()
    world = transform_points(obj.articulation.link_poses(q)[marker.link], marker.corners)
    edges = []
    for camera in cameras:
        pixels = _pixels(rig, camera, world)
        edges.append(float(np.linalg.norm(pixels - np.roll(pixels, 1, axis=0), axis=1).min()))
    return edges


def test_small_markers_go_only_where_both_cameras_can_decode_them(tmp_path: Path) -> None:
    """4 cm markers on a box 1.4 m away: the base has no spot both cameras would decode (its
    faces are oblique to one of them), so they are printed larger; each marker's image then
    spans MIN_SIDE_PX in both cameras somewhere in the demonstration."""
    obj = procedural.generate("box", 7, tmp_path)
    config = RecorderConfig()
    rng = np.random.default_rng([7, 7])
    demo, _ = plan_recording(obj, config, rng)
    samples = [demo.qpos[i] for i in np.linspace(0, len(demo.qpos) - 1, 7).round().astype(int)]
    vertices = np.concatenate(
        [m.vertices for q in samples for m in obj.articulation.world_meshes(q).values()]
    )
    cameras = config.rig.poses(rng, vertices, obj.front)
    assert {m.label for m in place_markers(obj, cameras, samples, 0.04, 4, focal=config.rig.focal)} == {1}
    markers, size = place_decodable(obj, cameras, samples, 0.04, 4, focal=config.rig.focal)
    assert {m.label for m in markers} == {0, 1}
    assert 0.04 < size < 0.08
    for marker in markers:
        best = max(min(_shortest_edges(obj, marker, q, cameras)) for q in samples)
        assert best >= MIN_SIDE_PX, f"marker {marker.marker_id} spans {best:.1f} px at most"
    sharp = place_markers(obj, cameras, samples, 0.04, 4, focal=config.rig.focal, min_side_px=1e4)
    assert sharp == []
    with pytest.raises(ValueError, match=r"box-7: no spot on the base.*printed at \d+ mm"):
        place_decodable(obj, cameras, samples, 0.01, 4, focal=config.rig.focal, tries=2)


def test_a_lid_carries_tabs_and_the_base_only_upright_ones(tmp_path: Path) -> None:
    obj, markers, _ = _placed("box", 1, tmp_path)
    lid = [m for m in markers if m.link == "lid"]
    assert lid and all(m.label == 1 for m in lid)
    assert any(m.tab for m in lid)
    closed = obj.articulation.link_poses(obj.closed_qpos())
    center = obj.bounds()[0]
    for marker in (m for m in lid if m.tab):  # a tab stands off the object, not into it
        world = transform_points(closed["lid"], marker.corners.mean(axis=0))
        assert np.linalg.norm(world - center) > 0.1
    top = max(
        float(m.vertices[:, 2].max())
        for link, m in obj.articulation.world_meshes(obj.closed_qpos()).items()
        if link == "base"
    )
    for marker in (m for m in markers if m.link == "base" and m.tab):  # propped up on the top
        world = transform_points(closed["base"], marker.corners)
        assert world[:, 2].min() > top
        assert abs((closed["base"][:3, :3] @ marker.normal)[2]) < 1e-6


def test_lower_drawers_carry_wings_and_every_card_stays_clear(tmp_path: Path) -> None:
    """Seed 4 is the default cabinet whose top drawer, opened first, hides the fronts below it."""
    obj, markers, samples = _placed("drawer", 4, tmp_path)
    closed = obj.articulation.link_poses(obj.closed_qpos())
    first = obj.articulation.moved_by(obj.order)
    lower = [link for link, label in first.items() if label > 1]
    for link in lower:  # a wing faces where the drawer's front does; a tab faces along its edge
        facing = [closed[link][:3, :3] @ m.normal for m in markers if m.link == link and m.tab]
        assert any(normal @ obj.front > 0.99 for normal in facing), f"{link} carries no wing"
    low = min(
        float(m.vertices[:, 2].min()) for m in obj.articulation.world_meshes(obj.closed_qpos()).values()
    )
    for q in samples:  # every card keeps clear of the object and the floor all the way
        poses = obj.articulation.link_poses(q)
        meshes = obj.articulation.world_meshes(q)
        for marker in (m for m in markers if m.tab):
            world = transform_points(poses[marker.link], marker.corners)
            assert world[:, 2].min() > low
            others = np.concatenate([m.vertices for name, m in meshes.items() if name != marker.link])
            assert cdist(world, others).min() > 0.003


def test_a_card_between_an_eye_and_a_target_crosses_its_sight() -> None:
    square = np.array([[-0.05, 0.05, 0.5], [0.05, 0.05, 0.5], [0.05, -0.05, 0.5], [-0.05, -0.05, 0.5]])
    eyes = np.zeros((1, 3))
    assert crosses_sight(square, np.array([[0.0, 0.0, 1.0]]), eyes)
    assert crosses_sight(square, np.array([[0.14, 0.0, 1.0]]), eyes)  # through the quiet zone
    assert not crosses_sight(square, np.array([[0.2, 0.0, 1.0]]), eyes)  # beside it
    assert not crosses_sight(square, np.array([[0.0, 0.0, 0.4]]), eyes)  # in front of it
