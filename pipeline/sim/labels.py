"""The OKSM of a simulated demonstration, in the camera frame.

Directions point the way the part opens (so opening states are positive); the position is
the axis point nearest the moving part's surface centroid in frame 0 (SPEC's reference point).
"""

from __future__ import annotations

import numpy as np
import trimesh
from numpy.typing import NDArray

from pipeline.geometry import invert, nearest_point_on_line, transform_points
from pipeline.oksm import OKSM, Joint
from pipeline.sim.demonstration import Demonstration
from pipeline.sim.hand import contact_frame
from pipeline.sim.objects import SimObject

Array = NDArray[np.float64]


def moving_centroid(obj: SimObject, index: int, qpos: Array) -> Array:
    """Area-weighted surface centroid (world) of the links operation ``index`` moves, at ``qpos``."""
    labels = obj.articulation.moved_by(obj.order)
    meshes = obj.articulation.world_meshes(qpos)
    parts = [mesh for name, mesh in meshes.items() if labels[name] == index + 1]
    if not parts:
        child = obj.articulation.joints[obj.order[index]].child
        return obj.articulation.link_poses(qpos)[child][:3, 3]
    return _surface_centroid(parts)


def _surface_centroid(meshes: list[trimesh.Trimesh]) -> Array:
    areas = np.concatenate([mesh.area_faces for mesh in meshes])
    centers = np.concatenate([mesh.triangles_center for mesh in meshes])
    return (centers * areas[:, None]).sum(axis=0) / areas.sum()


def camera_oksm(obj: SimObject, demo: Demonstration, world_from_camera: Array) -> OKSM:
    """Labels of ``demo`` seen from ``world_from_camera``."""
    camera_from_world = invert(world_from_camera)
    rotation = camera_from_world[:3, :3]
    q0 = demo.qpos[0]
    poses = obj.articulation.link_poses(q0)
    joints = []
    for k, operation in enumerate(obj.operations):
        sign = 1.0 if operation.open_limit >= operation.closed else -1.0
        direction, origin = obj.articulation.joint_frame(operation.joint, q0)
        direction = sign * direction / np.linalg.norm(direction)
        joint_type = obj.articulation.joints[operation.joint].type
        position = nearest_point_on_line(moving_centroid(obj, k, q0), origin, direction)
        states = sign * (demo.values[:, k] - demo.values[0, k])
        contact = poses[operation.contact.link] @ contact_frame(operation.contact)
        joints.append(
            Joint.with_unit_direction(
                type=joint_type,
                direction=rotation @ direction,
                position=transform_points(camera_from_world, position),
                states=states,
                limits=(float(states.min()), float(states.max())),
                contact_pose=camera_from_world @ contact,
                link=obj.articulation.joints[operation.joint].child,
            )
        )
    return OKSM(obj.object_id, obj.category, obj.source, demo.frames, tuple(joints))
