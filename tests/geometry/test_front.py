"""The object's front from its clouds: faces from normals, the front from motion or the camera."""

from __future__ import annotations

import math

import numpy as np
import pytest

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


def test_no_vertical_faces_gives_none() -> None:
    rng = np.random.default_rng(0)
    flat = np.column_stack([rng.uniform(-0.5, 0.5, (500, 2)), np.full(500, -1.0)])
    assert front_yaw(flat) is None


def _laptop(front_yaw_deg: float, lid_deg: float, seed: int = 0) -> np.ndarray:
    """Points of a 0.3 m laptop seen from 20° off its front (camera at the origin): the base's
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
    view = math.radians(20.0)
    eye = 1.5 * np.array([math.cos(view), math.sin(view), 0.8])
    cloud = np.concatenate([base, lid]) - eye
    return cloud @ yaw_rotation(-math.radians(front_yaw_deg)).T


def test_a_closed_laptop_takes_its_front_from_the_opened_lid() -> None:
    """Frame 0 is a flat slab: no vertical face tells the front there, so a later frame's lid,
    standing up, gives the faces, and the one towards the camera is the front."""
    front = 60.0
    sequence = np.stack([_laptop(front, lid, seed=t) for t, lid in enumerate([0.0, 45.0, 95.0])])
    assert front_yaw(sequence[0]) is None
    assert _error_deg(front_yaw(sequence), front) < 3.0
    assert front_yaw(sequence[[0, 0, 0]]) is None  # never opened: nothing tells the faces
