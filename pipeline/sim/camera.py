"""The demonstration camera: pinhole intrinsics and a random pose looking at the object.

Poses are ``world_from_camera`` in OpenCV axes (x right, y down, z forward); intrinsics
follow OpenCV, pixel centres at integer coordinates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from pipeline.geometry import make_transform, unit

Array = NDArray[np.float64]
#: SAPIEN camera shaders a config may name, fastest first (``pipeline/sim/render/sapien_camera.py``).
SHADERS = ("minimal", "default")


def check_shader(shader: str) -> None:
    """Refuse a shader name that SAPIEN's cameras here do not offer."""
    if shader not in SHADERS:
        raise ValueError(f"unknown camera shader {shader!r} (known: {', '.join(SHADERS)})")


@dataclass(frozen=True)
class CameraConfig:
    """Image geometry and the ranges camera poses are drawn from."""

    width: int = 320
    """Image width in pixels."""
    height: int = 240
    """Image height in pixels."""
    fovy_deg: float = 50.0
    """Vertical field of view, degrees."""
    distance_scale: tuple[float, float] = (1.05, 1.5)
    """Distance as a multiple of the one at which the object's bounding sphere fills the image height."""
    azimuth_deg: tuple[float, float] = (-60.0, 60.0)
    """Horizontal angle from the object's front, degrees."""
    elevation_deg: tuple[float, float] = (5.0, 45.0)
    """Angle above the horizontal through the object's centre, degrees."""
    roll_deg: float = 5.0
    """Largest roll about the viewing axis either way, degrees."""
    target_jitter: float = 0.1
    """Look-at point jitter as a fraction of the bounding radius."""
    near: float = 0.05
    """Near clipping plane, metres."""
    far: float = 20.0
    """Far clipping plane, metres."""
    shader: str = "minimal"
    """SAPIEN camera shader, ``minimal`` (fast) or ``default`` (SAPIEN's PBR; see ``sapien_camera``)."""

    def __post_init__(self) -> None:
        check_shader(self.shader)

    @property
    def focal(self) -> float:
        """Focal length in pixels (square pixels)."""
        return (self.height / 2) / math.tan(math.radians(self.fovy_deg) / 2)

    def intrinsics(self) -> Array:
        """The 3x3 pinhole matrix, OpenCV convention."""
        f = self.focal
        return np.array([[f, 0.0, self.width / 2 - 0.5], [0.0, f, self.height / 2 - 0.5], [0.0, 0.0, 1.0]])

    def sample_pose(self, rng: np.random.Generator, center: Array, radius: float, front: Array) -> Array:
        """A random ``world_from_camera`` that sees the sphere (``center``, ``radius``) from the front."""
        azimuth = math.radians(rng.uniform(*self.azimuth_deg)) + math.atan2(front[1], front[0])
        elevation = math.radians(rng.uniform(*self.elevation_deg))
        distance = rng.uniform(*self.distance_scale) * radius / math.sin(math.radians(self.fovy_deg) / 2)
        target = center + rng.uniform(-1.0, 1.0, 3) * self.target_jitter * radius
        eye = center + distance * np.array(
            [
                math.cos(elevation) * math.cos(azimuth),
                math.cos(elevation) * math.sin(azimuth),
                math.sin(elevation),
            ]
        )
        roll = math.radians(rng.uniform(-self.roll_deg, self.roll_deg))
        return look_at(eye, target, roll)


def look_at(eye: Array, target: Array, roll: float = 0.0) -> Array:
    """``world_from_camera`` (OpenCV axes) of a camera at ``eye`` looking at ``target``, Z up."""
    forward = unit(np.asarray(target, float) - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right = unit(right if np.linalg.norm(right) > 1e-6 else np.cross(forward, [0.0, 1.0, 0.0]))
    down = np.cross(forward, right)
    rotation = np.column_stack([right, down, forward]) @ Rotation.from_rotvec([0.0, 0.0, roll]).as_matrix()
    return make_transform(rotation, eye)
