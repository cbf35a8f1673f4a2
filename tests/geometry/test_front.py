"""The object's front from its clouds: faces from normals, the front from motion or the camera."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.geometry import front
from pipeline.geometry.front import front_yaw, yaw_rotation


def _cabinet(front_yaw_deg: float, camera_azimuth_deg: float, door_deg: float, seed: int = 0) -> np.ndarray:
    """Points of a 0.6 m cube's faces seen by a camera at the origin, its front facing yaw
    ``front_yaw_deg`` and the camera ``camera_azimuth_deg`` off the front; the front is a door
    hinged at its left edge, opened by ``door_deg``. Gravity-aligned frame, z up."""
    rng = np.random.default_rng(seed)
    side = 0.6
    u, v = rng.uniform(0, side, (2, 1500))
    faces = {  # object frame: front face x = +side/2, the cube centred on the origin
        "front": np.stack([np.full_like(u, side / 2), u - side / 2, v - side / 2], 1),
        "right": np.stack([u - side / 2, np.full_like(u, -side / 2), v - side / 2], 1),
        "left": np.stack([u - side / 2, np.full_like(u, side / 2), v - side / 2], 1),
        "top": np.stack([u - side / 2, v - side / 2, np.full_like(u, side / 2)], 1),
    }
    hinge = np.array([side / 2, side / 2, 0.0])
    faces["front"] = (faces["front"] - hinge) @ yaw_rotation(-math.radians(door_deg)).T + hinge
    view = math.radians(camera_azimuth_deg)
    eye = 2.0 * np.array([math.cos(view), math.sin(view), 0.4])
    normals = {
        "front": eye,
        "right": np.array([0, -1, 0]),
        "left": np.array([0, 1, 0]),
        "top": np.array([0, 0, 1]),
    }
    visible = [points for name, points in faces.items() if np.dot(normals[name], eye) > 0]
    cloud = np.concatenate(visible) - eye  # camera at the origin, still in the object's axes
    return cloud @ yaw_rotation(-math.radians(front_yaw_deg)).T  # turned to face front_yaw_deg


def _error_deg(found: float | None, true_deg: float) -> float:
    assert found is not None
    return abs(math.degrees(math.remainder(found - math.radians(true_deg), 2 * math.pi)))


@pytest.mark.parametrize("front", [-70.0, 15.0, 160.0])
def test_a_still_cabinet_seen_off_front_gives_its_front(front: float) -> None:
    assert _error_deg(front_yaw(_cabinet(front, 30.0, 0.0)), front) < 3.0


def test_motion_picks_the_front_where_the_side_faces_the_camera_more() -> None:
    """At 55° off the front the side faces the camera most directly: a still cloud takes the
    side, a door opening on the front puts it right."""
    front = 40.0
    still = _cabinet(front, 55.0, 0.0)
    assert abs(_error_deg(front_yaw(still), front) - 90.0) < 3.0
    sequence = np.stack([_cabinet(front, 55.0, door, seed=t) for t, door in enumerate([0.0, 35.0, 70.0])])
    assert _error_deg(front_yaw(sequence), front) < 3.0


def _noisy_cabinet(front: float, seed: int) -> np.ndarray:
    """A still cabinet as the shards hold it: 1024 points with 2 mm of depth-like noise."""
    rng = np.random.default_rng(seed)
    cloud = _cabinet(front, 30.0, 0.0, seed)
    return cloud[rng.choice(len(cloud), 1024, replace=False)] + rng.normal(0.0, 0.002, (1024, 3))


def test_the_refinement_reads_the_yaw_from_the_faces_not_their_edges(monkeypatch: pytest.MonkeyPatch) -> None:
    """Normals at edges and corners lie between two faces and pull a plain mean of every
    normal; averaged again within narrowing windows, ten noisy cabinets come out within
    0.15° (0.06° on average), three times closer than without the refinement."""
    refined = [_error_deg(front_yaw(_noisy_cabinet(25.0, seed)), 25.0) for seed in range(10)]
    monkeypatch.setattr(front, "REFINE_WINDOWS_DEG", ())
    plain = [_error_deg(front_yaw(_noisy_cabinet(25.0, seed)), 25.0) for seed in range(10)]
    assert max(refined) < 0.15 and np.mean(refined) < 0.1
    assert np.mean(plain) > 2 * np.mean(refined)


def test_no_vertical_faces_gives_none() -> None:
    rng = np.random.default_rng(0)
    flat = np.column_stack([rng.uniform(-0.5, 0.5, (500, 2)), np.full(500, -1.0)])
    assert front_yaw(flat) is None


def _laptop(front_yaw_deg: float, lid_deg: float, seed: int = 0, view_deg: float = 20.0) -> np.ndarray:
    """Points of a 0.3 m laptop seen from ``view_deg`` off its front (camera at the origin): the base's
    top and the lid hinged at the base's back edge, opened by ``lid_deg`` (0: closed, a flat
    slab; 90: upright, its inner face towards the front). Gravity-aligned frame, z up."""
    rng = np.random.default_rng(seed)
    side = 0.3
    u, v = rng.uniform(0, side, (2, 800))
    base = np.stack([u - side / 2, v - side / 2, np.zeros_like(u)], 1)
    lid = np.stack(
        [
            -side / 2 + u * math.cos(math.radians(lid_deg)),
            v - side / 2,
            0.002 + u * math.sin(math.radians(lid_deg)),
        ],
        1,
    )
    view = math.radians(view_deg)
    eye = 1.5 * np.array([math.cos(view), math.sin(view), 0.8])
    cloud = np.concatenate([base, lid]) - eye
    return cloud @ yaw_rotation(-math.radians(front_yaw_deg)).T


@pytest.mark.parametrize("view", [20.0, 60.0, -65.0])
def test_a_closed_laptop_takes_its_front_from_the_opened_lid(view: float) -> None:
    """Frame 0 is a flat slab: no vertical face tells the front there, so a later frame's lid,
    standing up, gives the faces, and the one its normal points along is the front, even
    where the camera faces a side more directly."""
    front = 60.0
    sequence = np.stack(
        [_laptop(front, lid, seed=t, view_deg=view) for t, lid in enumerate([0.0, 45.0, 95.0])]
    )
    assert front_yaw(sequence[0]) is None
    assert _error_deg(front_yaw(sequence), front) < 3.0
    assert front_yaw(sequence[[0, 0, 0]]) is None  # never opened: nothing tells the faces


def _lidded_box(
    front_yaw_deg: float, camera_azimuth_deg: float, lid_deg: float, hinge: str, seed: int = 0
) -> np.ndarray:
    """Points of a 0.5 m box whose top is a lid hinged along its back edge (``hinge`` "y": the
    edge along the object's y) or its left edge ("x"), opened by ``lid_deg``, seen as in
    ``_cabinet`` from ``camera_azimuth_deg`` off the face at ``front_yaw_deg``. Its walls look alike."""
    rng = np.random.default_rng(seed)
    side = 0.5
    u, v = rng.uniform(-side / 2, side / 2, (2, 1200))
    half = np.full_like(u, side / 2)
    walls = {
        (1, 0): np.stack([half, u, v], 1),
        (-1, 0): np.stack([-half, u, v], 1),
        (0, 1): np.stack([u, half, v], 1),
        (0, -1): np.stack([u, -half, v], 1),
    }
    view = math.radians(camera_azimuth_deg)
    eye = 2.0 * np.array([math.cos(view), math.sin(view), 0.6])
    visible = [points for (nx, ny), points in walls.items() if nx * eye[0] + ny * eye[1] > 0]
    # The lid: the top square turned up about its hinge edge.
    angle = math.radians(lid_deg)
    across, along = u + side / 2, v  # distance from the hinge edge, position along it
    lifted = np.stack([-side / 2 + across * math.cos(angle), along, side / 2 + across * math.sin(angle)], 1)
    if hinge == "x":  # the same lid hinged along the left edge (y = +side/2), about x
        lifted = np.stack([lifted[:, 1], -lifted[:, 0], lifted[:, 2]], 1)
    cloud = np.concatenate([*visible, lifted]) - eye
    return cloud @ yaw_rotation(-math.radians(front_yaw_deg)).T


@pytest.mark.parametrize(
    ("azimuth", "hinge"), [(20.0, "y"), (60.0, "y"), (-60.0, "y"), (20.0, "x"), (60.0, "x")]
)
def test_a_lid_puts_its_hinge_along_the_frames_y_whichever_side_the_camera_sees(
    azimuth: float, hinge: str
) -> None:
    """A box's walls look alike and its lid moves upwards, so neither the faces nor the motion
    on them tell a front; the opened lid's normal does, and the front is taken along it: the
    hinge comes out perpendicular to the front (along the frame's y) from every side."""
    front = 25.0
    sequence = np.stack(
        [_lidded_box(front, azimuth, lid, hinge, seed=t) for t, lid in enumerate([0.0, 40.0, 80.0])]
    )
    found = front_yaw(sequence)
    assert found is not None
    hinge_yaw = math.radians(front + (90.0 if hinge == "y" else 0.0))
    assert abs(math.cos(found - hinge_yaw)) < math.sin(math.radians(3.0))
