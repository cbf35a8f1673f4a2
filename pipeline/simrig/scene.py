"""The rig's SAPIEN scene: the object, its markers as textured quads, the hand, lights, floor,
and two RGB-D cameras. Markers and the calibration board are separate kinematic entities
posed every frame from their link's pose (a textured quad renders the right way round;
``add_plane_visual`` mirrors textures)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pipeline.calibration.aruco import marker_image
from pipeline.sim.hand import HAND_BOXES
from pipeline.sim.objects import SimObject
from pipeline.sim.render.sapien_camera import add_camera, depth_picture
from pipeline.sim.render.sapien_renderer import OPENCV_FROM_SAPIEN
from pipeline.sim.sim_error import SimError
from pipeline.simrig.markers import Marker
from pipeline.simrig.rig import RigConfig

Array = NDArray[np.float64]
#: White margin around each printed marker, as a share of the marker's side.
QUIET_ZONE = 0.25


def _pose(matrix: Array) -> Any:
    import sapien

    return sapien.Pose(matrix.astype(np.float32))


def _quad(corners: Array, normal: Array, texture: NDArray[np.uint8]) -> Any:
    """A textured quad over ``corners`` (TL, TR, BR, BL seen from the front)."""
    import sapien

    rgba = (
        np.dstack([texture] * 3 + [np.full(texture.shape, 255, np.uint8)]) if texture.ndim == 2 else texture
    )
    material = sapien.render.RenderMaterial(base_color=[1.0, 1.0, 1.0, 1.0], roughness=0.9)
    material.base_color_texture = sapien.render.RenderTexture2D(
        np.ascontiguousarray(rgba), "R8G8B8A8Unorm", filter_mode="linear"
    )
    uvs = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=np.float32)
    normals = np.repeat(normal[None].astype(np.float32), 4, axis=0)
    triangles = np.array([[0, 2, 1], [0, 3, 2]], dtype=np.uint32)
    if np.cross(corners[1] - corners[0], corners[2] - corners[0]) @ normal > 0:
        triangles = triangles[:, [0, 2, 1]]
    return sapien.render.RenderShapeTriangleMesh(
        corners.astype(np.float32), triangles, normals, uvs, material
    )


def printed_marker(dictionary: str, marker_id: int, pixels: int = 120) -> NDArray[np.uint8]:
    """A marker with its white quiet zone, as printed on a card."""
    image = marker_image(dictionary, marker_id, pixels)
    margin = round(pixels * QUIET_ZONE)
    return np.pad(image, margin, constant_values=255)


def card_corners(marker: Marker) -> Array:
    """Corners of a marker's card (marker plus quiet zone), link frame."""
    center = marker.corners.mean(axis=0)
    return center + (marker.corners - center) * (1 + 2 * QUIET_ZONE)


def _downsample(
    colour: NDArray[np.float32], depth: NDArray[np.float32], scale: int
) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
    """Average ``scale`` x ``scale`` blocks: colour (RGB of an RGBA picture, clipped to [0, 1])
    over all samples; depth where every sample is valid, else 0. Sums the blocks' strided
    samples, one pass over the picture: five times faster than a mean over reshaped axes."""
    height, width = colour.shape[0] // scale, colour.shape[1] // scale
    rgb = np.zeros((height, width, 3), np.float32)
    total = np.zeros((height, width), np.float32)
    valid = np.zeros((height, width), np.int32)
    for i in range(scale):
        for j in range(scale):
            rgb += colour[i::scale, j::scale, :3]
            samples = depth[i::scale, j::scale]
            total += samples
            valid += samples > 0
    blocks = scale * scale
    rgb8 = (np.clip(rgb / blocks, 0.0, 1.0) * 255 + 0.5).astype(np.uint8)
    return rgb8, np.where(valid == blocks, total / blocks, 0.0).astype(np.float32)


class RecorderScene:
    """Renders colour and depth from both cameras of a ``RigConfig``."""

    def __init__(self, rig: RigConfig) -> None:
        import sapien

        self.rig = rig
        self.scene = sapien.Scene()
        self.scene.set_ambient_light([0.45, 0.45, 0.45])
        self.scene.add_directional_light([0.3, 0.4, -1.0], [0.6, 0.6, 0.6])
        self.scene.add_point_light([0.0, 0.0, 3.0], [2.0, 2.0, 2.0])
        floor = self.scene.create_actor_builder()
        floor.add_box_visual(
            sapien.Pose([0, 0, -0.005]),
            [50, 50, 0.005],
            material=sapien.render.RenderMaterial(base_color=[0.35, 0.33, 0.3, 1]),
        )
        self.floor = floor.build_kinematic(name="floor")
        hand = self.scene.create_actor_builder()
        for half, center in HAND_BOXES:
            hand.add_box_visual(
                sapien.Pose(center),
                half,
                material=sapien.render.RenderMaterial(base_color=[0.85, 0.65, 0.55, 1]),
            )
        self.hand = hand.build_kinematic(name="hand")
        fovy = 2 * math.atan(rig.height / 2 / rig.focal)
        self.cameras = [
            add_camera(
                self.scene,
                f"camera{k}",
                rig.width * rig.supersample,
                rig.height * rig.supersample,
                fovy,
                0.05,
                20.0,
                rig.shader,
            )
            for k in (1, 2)
        ]
        self.articulation: Any = None
        self.cards: list[tuple[Any, str, Array]] = []

    def _entity(self, shape: Any, name: str) -> Any:
        import sapien

        entity = sapien.Entity()
        entity.set_name(name)
        body = sapien.render.RenderBodyComponent()
        body.attach(shape)
        entity.add_component(body)
        self.scene.add_entity(entity)
        return entity

    def load(self, obj: SimObject, markers: list[Marker], dictionary: str) -> None:
        """Add the object and its marker cards."""
        import sapien

        loader = self.scene.create_urdf_loader()
        loader.fix_root_link = True
        try:
            self.articulation = loader.load(str(obj.urdf))
        except Exception as error:  # SAPIEN raises RuntimeError with the loader's message
            raise SimError(obj.object_id, f"SAPIEN cannot load the URDF: {error}", str(obj.urdf)) from error
        low = obj.lowest_z()
        self.floor.set_pose(sapien.Pose([0.0, 0.0, low - 0.002]))
        self.links = {link.name: link for link in self.articulation.get_links()}
        active = [joint.name for joint in self.articulation.get_active_joints()]
        self.order = [obj.articulation.actuated.index(name) for name in active]
        for marker in markers:
            card = card_corners(marker)
            shape = _quad(card, marker.normal, printed_marker(dictionary, marker.marker_id))
            self.cards.append((self._entity(shape, f"marker{marker.marker_id}"), marker.link, np.eye(4)))
            if marker.tab:  # a tab stands free: its back is a blank card
                back = _quad(card - marker.normal * 0.0005, -marker.normal, np.full((4, 4), 235, np.uint8))
                self.cards.append((self._entity(back, f"tab{marker.marker_id}"), marker.link, np.eye(4)))

    def add_room(
        self, vertices: Array, front: Array, floor_z: float, rng: np.random.Generator, clutter: int
    ) -> None:
        """A back wall behind the object, a side wall on the side away from the cameras (they
        stand to the object's left), and ``clutter`` boxes on the floor beside it: what a rig
        in a kitchen also sees. ``vertices`` (world) span the object over its whole motion."""
        import sapien

        ahead = np.array([front[0], front[1], 0.0]) / np.hypot(front[0], front[1])
        left = np.array([-ahead[1], ahead[0], 0.0])
        up = np.array([0.0, 0.0, 1.0])
        rotation = np.stack([ahead, left, up], axis=1)
        along, across = vertices @ ahead, vertices @ left
        back = float(along.min()) - rng.uniform(0.02, 0.3)
        side = float(across.min()) - rng.uniform(0.1, 0.6)
        height = 2.4

        def box(center: Array, half: list[float], colour: list[float], name: str) -> None:
            builder = self.scene.create_actor_builder()
            builder.add_box_visual(
                sapien.Pose(), half, material=sapien.render.RenderMaterial(base_color=[*colour, 1.0])
            )
            pose = np.eye(4)
            pose[:3, :3], pose[:3, 3] = rotation, center
            builder.build_kinematic(name=name).set_pose(_pose(pose))

        middle = float(across.mean())
        box(
            back * ahead + middle * left + (floor_z + height / 2) * up,
            [0.025, 2.5, height / 2],
            [0.8, 0.79, 0.76],
            "back_wall",
        )
        box(
            (back + 1.5) * ahead + (side - 0.025) * left + (floor_z + height / 2) * up,
            [1.5, 0.025, height / 2],
            [0.74, 0.76, 0.78],
            "side_wall",
        )
        for k in range(clutter):  # between the object and the side wall, and behind it on the left
            half = rng.uniform(0.05, 0.15, 3)
            if k % 2 == 0:
                spot = (along.min() + half[0] + rng.uniform(0.0, 0.2)) * ahead + (
                    across.min() - 0.06 - half[1]
                ) * left
            else:
                spot = (back + 0.03 + half[0]) * ahead + (across.max() + 0.1 + half[1]) * left
            box(spot + (floor_z + half[2]) * up, list(half), list(rng.uniform(0.2, 0.9, 3)), f"clutter{k}")

    def add_board(self, image: NDArray[np.uint8], width: float, height: float) -> Any:
        """A flat board (e.g. ChArUco), ``width`` x ``height`` metres; returns its entity (to be posed).

        Board frame: origin at the top-left corner of the image, x right, y down, z into the board.
        """
        corners = np.array([[0, 0, 0], [width, 0, 0], [width, height, 0], [0, height, 0]], float)
        return self._entity(_quad(corners, np.array([0.0, 0.0, -1.0]), image), "board")

    def render(
        self, qpos: Array | None, world_from_hand: Array | None, world_from_cameras: tuple[Array, Array]
    ) -> list[tuple[NDArray[np.uint8], NDArray[np.float32]]]:
        """(rgb uint8, depth metres, 0 where nothing) of both cameras."""
        if qpos is not None and self.articulation is not None:
            self.articulation.set_qpos(np.asarray(qpos, np.float32)[self.order])
            for entity, link, offset in self.cards:
                entity.set_pose(self.links[link].get_entity_pose() * _pose(offset))
        far = np.eye(4)
        far[:3, 3] = 1e3
        self.hand.set_pose(_pose(world_from_hand if world_from_hand is not None else far))
        images = []
        for camera, pose in zip(self.cameras, world_from_cameras, strict=True):
            sapien_pose = pose.copy()
            sapien_pose[:3, :3] = pose[:3, :3] @ OPENCV_FROM_SAPIEN
            camera.entity.set_pose(_pose(sapien_pose))
        self.scene.update_render()
        for camera in self.cameras:
            camera.take_picture()
            colour = camera.get_picture("Color")
            depth = depth_picture(camera, self.rig.shader)
            images.append(_downsample(colour, depth, self.rig.supersample))
        return images
