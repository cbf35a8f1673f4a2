"""SAPIEN 3 back-end: the URDF loaded as an articulation, rendered by SAPIEN's Vulkan renderer.

Reads camera-frame points and per-entity ids (so that floor, hand and each link are told
apart) from the pictures of the shader the ``CameraConfig`` names (see ``sapien_camera``).
On a machine without a GPU driver SAPIEN runs on Mesa's lavapipe (see scripts/setup.sh).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from pipeline.sim.camera import CameraConfig
from pipeline.sim.hand import HAND_BOXES
from pipeline.sim.objects import SimObject
from pipeline.sim.render.base import BACKGROUND, HAND, RenderedFrame
from pipeline.sim.render.sapien_camera import add_camera, points_picture, segmentation_picture
from pipeline.sim.sim_error import SimError

#: SAPIEN's camera axes (x forward, y left, z up) expressed in OpenCV camera axes.
OPENCV_FROM_SAPIEN = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])


def entity_lookup(labels: dict[int, int]) -> NDArray[np.int32]:
    """Label of every per-scene entity id up to the largest of ``labels`` (id -> label), the
    others ``BACKGROUND``, one past it too, where the segmentation's larger ids are clamped.
    A scene that outlives its objects hands out ever larger ids: thousands of loads pass 4096."""
    lookup = np.full(max(labels, default=0) + 2, BACKGROUND, dtype=np.int32)
    for entity, label in labels.items():
        lookup[entity] = label
    return lookup


def _pose(matrix: NDArray[np.float64]) -> Any:
    import sapien

    return sapien.Pose(matrix.astype(np.float32))


class SapienRenderer:
    """Renders with SAPIEN. One scene, camera, floor and hand live as long as the renderer (a new
    scene costs seconds of pipeline set-up on lavapipe); each object's articulation is added to
    it by ``load`` and removed by ``unload``."""

    name = "sapien"

    def __init__(self) -> None:
        import sapien

        self._sapien = sapien
        self._scene: Any = None
        self._camera: Any = None
        self._size: tuple[int, int, float, str] | None = None
        self._shader = "default"
        self._articulation: Any = None

    def _ensure_scene(self, camera: CameraConfig) -> None:
        sapien = self._sapien
        if self._scene is None:
            scene = sapien.Scene()
            floor = scene.create_actor_builder()
            floor.add_box_visual(sapien.Pose([0.0, 0.0, -0.005]), [100.0, 100.0, 0.005])
            self._floor = floor.build_kinematic(name="floor")
            hand = scene.create_actor_builder()
            for half, center in HAND_BOXES:
                hand.add_box_visual(sapien.Pose(center), half)
            self._hand = hand.build_kinematic(name="hand")
            self._scene = scene
        size = (camera.width, camera.height, camera.fovy_deg, camera.shader)
        if self._size != size:
            if self._camera is not None:
                self._scene.remove_entity(self._camera.entity)
            self._camera = add_camera(
                self._scene,
                "camera",
                camera.width,
                camera.height,
                float(np.radians(camera.fovy_deg)),
                camera.near,
                camera.far,
                camera.shader,
            )
            self._size, self._shader = size, camera.shader

    def load(self, obj: SimObject, camera: CameraConfig) -> None:
        sapien = self._sapien
        self.unload()
        self._ensure_scene(camera)
        loader = self._scene.create_urdf_loader()
        loader.fix_root_link = True
        try:
            articulation = loader.load(str(obj.urdf))
        except Exception as error:  # SAPIEN raises RuntimeError with the loader's message
            raise SimError(obj.object_id, f"SAPIEN cannot load the URDF: {error}", str(obj.urdf)) from error
        if articulation is None:
            raise SimError(obj.object_id, "SAPIEN loaded no articulation", str(obj.urdf))
        low = obj.lowest_z()
        self._floor.set_pose(sapien.Pose([0.0, 0.0, low - 0.002]))
        link_index = {name: k for k, name in enumerate(obj.articulation.links)}
        labels = {link.entity.per_scene_id: link_index[link.name] for link in articulation.get_links()}
        lookup = entity_lookup({**labels, self._hand.per_scene_id: HAND})
        active = [joint.name for joint in articulation.get_active_joints()]
        self._order = [obj.articulation.actuated.index(name) for name in active]
        self._articulation, self._lookup = articulation, lookup

    def render(
        self,
        qpos: NDArray[np.float64],
        world_from_hand: NDArray[np.float64] | None,
        world_from_camera: NDArray[np.float64],
    ) -> RenderedFrame:
        if self._articulation is None:
            raise RuntimeError("render() before load()")
        self._articulation.set_qpos(np.asarray(qpos, dtype=np.float32)[self._order])
        far_away = np.eye(4)
        far_away[:3, 3] = 1e3
        self._hand.set_pose(_pose(world_from_hand if world_from_hand is not None else far_away))
        pose = world_from_camera.copy()
        pose[:3, :3] = world_from_camera[:3, :3] @ OPENCV_FROM_SAPIEN
        self._camera.entity.set_pose(_pose(pose))
        self._scene.update_render()
        self._camera.take_picture()
        xyz = points_picture(self._camera, self._shader)  # zero where nothing was hit
        segmentation = segmentation_picture(self._camera, self._shader)
        link = self._lookup[np.minimum(segmentation, len(self._lookup) - 1)]  # id 0 (nothing) -> BACKGROUND
        return RenderedFrame(xyz, link)

    def unload(self) -> None:
        if self._articulation is not None:
            self._scene.remove_articulation(self._articulation)
            self._articulation = None
