"""Open3D back-end: CPU ray casting of the same meshes, for machines where no Vulkan device works.

One ray per pixel through its centre (OpenCV convention), cast against the links' meshes
placed by forward kinematics, the hand's boxes and the floor.
"""

from __future__ import annotations

import numpy as np
import open3d as o3d
import trimesh
from numpy.typing import NDArray

from pipeline.geometry import transform_points
from pipeline.sim.camera import CameraConfig
from pipeline.sim.hand import HAND_BOXES
from pipeline.sim.objects import SimObject
from pipeline.sim.render.base import BACKGROUND, HAND, RenderedFrame


def _tensor_mesh(vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> o3d.t.geometry.TriangleMesh:
    mesh = o3d.t.geometry.TriangleMesh()
    mesh.vertex.positions = o3d.core.Tensor.from_numpy(np.ascontiguousarray(vertices, dtype=np.float32))
    mesh.triangle.indices = o3d.core.Tensor.from_numpy(np.ascontiguousarray(faces, dtype=np.uint32))
    return mesh


class Open3DRenderer:
    """Renders by ray casting with ``open3d.t.geometry.RaycastingScene``."""

    name = "open3d"

    def load(self, obj: SimObject, camera: CameraConfig) -> None:
        self._obj = obj
        self._links = [
            (k, name) for k, name in enumerate(obj.articulation.links) if name in obj.articulation.link_meshes
        ]
        meshes = obj.articulation.link_meshes  # loads (and checks) every mesh now
        low = obj.lowest_z()
        self._floor = trimesh.creation.box(extents=(200.0, 200.0, 0.01))
        self._floor.apply_translation((0.0, 0.0, low - 0.002 - 0.005))
        self._hand = trimesh.util.concatenate(
            [
                trimesh.creation.box(extents=2 * np.asarray(half)).apply_translation(center)
                for half, center in HAND_BOXES
            ]
        )
        self._meshes = meshes
        v, u = np.mgrid[0 : camera.height, 0 : camera.width]
        pixels = np.stack([u, v, np.ones_like(u)], axis=-1).reshape(-1, 3).astype(np.float64)
        self._rays_camera = pixels @ np.linalg.inv(camera.intrinsics()).T  # z = 1: t_hit is the depth
        self._shape = (camera.height, camera.width)

    def render(
        self,
        qpos: NDArray[np.float64],
        world_from_hand: NDArray[np.float64] | None,
        world_from_camera: NDArray[np.float64],
    ) -> RenderedFrame:
        poses = self._obj.articulation.link_poses(qpos)
        scene = o3d.t.geometry.RaycastingScene()
        ids: dict[int, int] = {}
        for k, name in self._links:
            mesh = self._meshes[name]
            ids[
                scene.add_triangles(_tensor_mesh(transform_points(poses[name], mesh.vertices), mesh.faces))
            ] = k
        if world_from_hand is not None:
            ids[
                scene.add_triangles(
                    _tensor_mesh(transform_points(world_from_hand, self._hand.vertices), self._hand.faces)
                )
            ] = HAND
        scene.add_triangles(_tensor_mesh(self._floor.vertices, self._floor.faces))
        rotation, origin = world_from_camera[:3, :3], world_from_camera[:3, 3]
        rays = np.concatenate(
            [np.broadcast_to(origin, self._rays_camera.shape), self._rays_camera @ rotation.T], axis=1
        )
        hits = scene.cast_rays(o3d.core.Tensor.from_numpy(rays.astype(np.float32)))
        depth = hits["t_hit"].numpy()
        geometry = hits["geometry_ids"].numpy().astype(np.int64)
        hit = np.isfinite(depth)
        lookup = np.vectorize(lambda g: ids.get(int(g), BACKGROUND), otypes=[np.int32])
        link = np.full(depth.shape, BACKGROUND, dtype=np.int32)
        if hit.any():
            link[hit] = lookup(geometry[hit])
        xyz = np.where(hit[:, None], self._rays_camera * np.where(hit, depth, 0.0)[:, None], 0.0)
        height, width = self._shape
        return RenderedFrame(xyz.reshape(height, width, 3).astype(np.float32), link.reshape(height, width))

    def unload(self) -> None:
        self._meshes = {}
