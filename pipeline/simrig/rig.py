"""The recording rig: two RGB-D cameras side by side in front of the object."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pipeline.geometry import invert, make_transform, transform_points
from pipeline.sim.camera import check_shader, look_at

Array = NDArray[np.float64]


@dataclass(frozen=True)
class RigConfig:
    """Cameras, rates and sensor noise of the simulated rig."""

    width: int = 640
    """Image width, pixels (both cameras)."""
    height: int = 480
    """Image height, pixels."""
    focal: float = 600.0
    """Focal length, pixels (square pixels, principal point at the image centre)."""
    baseline: float = 0.3
    """Distance between the two cameras, metres."""
    distance_scale: float = 1.0
    """Distance to the object's centre, as a multiple of the nearest one at which both cameras
    see the whole object over its whole motion."""
    azimuth_deg: tuple[float, float] = (10.0, 30.0)
    """Range of the rig's horizontal angle from the object's front (camera 1 on the positive side)."""
    elevation_deg: tuple[float, float] = (30.0, 45.0)
    """Range of the rig's angle above the horizontal."""
    supersample: int = 2
    """Render at this many times the resolution and average down: edges come out anti-aliased,
    as a real lens makes them (an aliased edge costs ArUco corners about half a pixel)."""
    shader: str = "minimal"
    """SAPIEN camera shader, ``minimal`` (fast) or ``default`` (SAPIEN's PBR; see ``sapien_camera``)."""
    rate_hz: float = 15.0
    """Frame rate of both cameras."""
    stamp_jitter_ms: float = 3.0
    """Camera 2's timestamps differ from camera 1's by up to this much (uniform)."""
    depth_sigma: tuple[float, float] = (0.0012, 0.0019)
    """Depth noise: sigma(z) = a + b (z - 0.4)^2, metres; depth is then quantised to 1 mm."""
    image_sigma: float = 2.0
    """Standard deviation of image noise, in 8-bit levels."""
    blur_sigma: float = 0.6
    """Gaussian blur of the images, pixels (optics and motion)."""
    tf_error: tuple[float, float] = (0.01, 1.0)
    """Error put into the /tf_static extrinsics on purpose: metres and degrees."""

    def __post_init__(self) -> None:
        check_shader(self.shader)

    def intrinsics(self) -> Array:
        """Both cameras' K (OpenCV convention)."""
        return np.array(
            [[self.focal, 0, self.width / 2 - 0.5], [0, self.focal, self.height / 2 - 0.5], [0, 0, 1.0]]
        )

    def poses(
        self, rng: np.random.Generator, points: Array, front: Array, margin: float = 0.06
    ) -> tuple[Array, Array]:
        """world_from_camera1 and world_from_camera2 (OpenCV axes), looking at the centre of
        ``points`` (world, e.g. the object's vertices over its whole motion) from the nearest
        distance at which both cameras see all of them, ``margin`` (share of the image) off
        the borders, times ``distance_scale``."""
        low, high = points.min(axis=0), points.max(axis=0)
        center = (low + high) / 2
        azimuth = math.radians(rng.uniform(*self.azimuth_deg)) + math.atan2(front[1], front[0])
        elevation = math.radians(rng.uniform(*self.elevation_deg))
        direction = np.array(
            [
                math.cos(elevation) * math.cos(azimuth),
                math.cos(elevation) * math.sin(azimuth),
                math.sin(elevation),
            ]
        )
        sideways = np.array([-math.sin(azimuth), math.cos(azimuth), 0.0])

        def rig(distance: float) -> tuple[Array, Array]:
            middle = center + distance * direction
            return (
                look_at(middle + sideways * self.baseline / 2, center),
                look_at(middle - sideways * self.baseline / 2, center),
            )

        def fits(distance: float) -> bool:
            for world_from_camera in rig(distance):
                camera = transform_points(invert(world_from_camera), points)
                if (camera[:, 2] <= 0.05).any():
                    return False
                pixels = camera[:, :2] / camera[:, 2:] * self.focal
                if (np.abs(pixels) > np.array([self.width, self.height]) * (0.5 - margin)).any():
                    return False
            return True

        near, far = 0.1, float(np.linalg.norm(high - low)) + 0.3
        while not fits(far):
            far *= 1.5
        for _ in range(30):  # bisection on the nearest distance that frames every point
            near, far = (near, (near + far) / 2) if fits((near + far) / 2) else ((near + far) / 2, far)
        return rig(far * self.distance_scale)

    def wrong_extrinsics(self, rng: np.random.Generator, camera2_from_camera1: Array) -> Array:
        """The extrinsics with the deliberate /tf_static error (a random offset and turn)."""
        from scipy.spatial.transform import Rotation

        offset = rng.normal(size=3)
        axis = rng.normal(size=3)
        error = make_transform(
            Rotation.from_rotvec(axis / np.linalg.norm(axis) * math.radians(self.tf_error[1])),
            offset / np.linalg.norm(offset) * self.tf_error[0],
        )
        return error @ camera2_from_camera1


def relative(world_from_a: Array, world_from_b: Array) -> Array:
    """b_from_a."""
    return invert(world_from_b) @ world_from_a
