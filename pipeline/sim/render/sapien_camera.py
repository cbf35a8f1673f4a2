"""SAPIEN cameras with a chosen shader, and the depth and points read from their pictures.

Two of SAPIEN's rasterising shaders are offered. ``default`` is SAPIEN's deferred PBR pipeline;
its ``Position`` picture gives camera-frame xyz directly. ``minimal`` is SAPIEN's one-pass
forward shader: the same materials, textures and lights (no environment map, so what no surface
covers is black rather than grey); on lavapipe a picture renders 3-4x faster (a whole simulated
sequence 1.74x, a recorder session 1.35x: ``benchmarks/``), and its pictures are
``Color``, ``GbufferDepth`` (the depth buffer) and ``PositionSegmentation``. Depth comes from
the depth buffer through the projection's near and far planes, points from depth through the
camera's intrinsics; both agree with ``default``'s ``Position`` to about 0.1 mm per metre.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pipeline.sim.camera import check_shader

#: OpenGL camera axes (the ``Position`` picture's) to OpenCV axes.
OPENCV_FROM_OPENGL = np.array([1.0, -1.0, -1.0], dtype=np.float32)


def add_camera(
    scene: Any, name: str, width: int, height: int, fovy: float, near: float, far: float, shader: str
) -> Any:
    """A camera on its own entity in ``scene`` (posed through ``camera.entity``), vertical field
    of view ``fovy`` radians, rendering with ``shader`` (one of ``pipeline.sim.camera.SHADERS``)."""
    import sapien

    check_shader(shader)
    folder = Path(sapien.__file__).parent / "vulkan_shader" / shader  # shipped with SAPIEN
    camera = sapien.render.RenderCameraComponent(width, height, str(folder))
    camera.set_fovy(fovy, compute_x=True)
    camera.near, camera.far = near, far
    mount = sapien.Entity()
    mount.name = camera.name = name
    mount.add_component(camera)
    scene.add_entity(mount)
    return camera


def depth_picture(camera: Any, shader: str) -> NDArray[np.float32]:
    """Depth along the optical axis, metres, 0 where nothing was hit (after ``take_picture``)."""
    if shader == "default":
        position = camera.get_picture("Position")
        return np.where(position[..., 3] < 1.0, -position[..., 2], 0.0).astype(np.float32)
    buffer = camera.get_picture("GbufferDepth")  # (height, width), 1 where nothing was hit
    near, far = float(camera.near), float(camera.far)
    depth = near * far / (far - buffer * (far - near))  # inverts the perspective depth mapping
    return np.where(buffer < 1.0, depth, 0.0).astype(np.float32)


def segmentation_picture(camera: Any, shader: str) -> NDArray[np.int32]:
    """Per-pixel id of the entity seen (SAPIEN's per-scene id), 0 where nothing was hit."""
    if shader == "default":
        return np.asarray(camera.get_picture("Segmentation")[..., 1], dtype=np.int32)
    return np.asarray(camera.get_picture("PositionSegmentation")[..., 3], dtype=np.int32)


def points_picture(camera: Any, shader: str) -> NDArray[np.float32]:
    """Camera-frame xyz per pixel in OpenCV axes (x right, y down, z forward), metres; all
    zero where nothing was hit."""
    if shader == "default":
        position = camera.get_picture("Position")
        xyz = position[..., :3] * OPENCV_FROM_OPENGL
        xyz[position[..., 3] >= 1.0] = 0.0
        return xyz
    depth = depth_picture(camera, shader)
    intrinsics = camera.get_intrinsic_matrix()  # pixel (u, v) has its centre at (u + 0.5, v + 0.5)
    height, width = depth.shape
    u = (np.arange(width, dtype=np.float32) + 0.5 - intrinsics[0, 2]) / intrinsics[0, 0]
    v = (np.arange(height, dtype=np.float32) + 0.5 - intrinsics[1, 2]) / intrinsics[1, 1]
    xyz = np.empty((height, width, 3), dtype=np.float32)
    xyz[..., 0] = depth * u[None, :]
    xyz[..., 1] = depth * v[:, None]
    xyz[..., 2] = depth
    return xyz
