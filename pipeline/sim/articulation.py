"""An articulated object read from URDF: links, movable joints, forward kinematics, meshes.

Parsing and forward kinematics are yourdfpy's; meshes are trimesh's. The same model feeds
both render back-ends and the labels, so what is drawn and what is labelled cannot disagree.
World frame: the URDF's root frame (Z up for SAPIEN-style URDFs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache
from pathlib import Path

import numpy as np
import trimesh
import yourdfpy
from numpy.typing import NDArray

from pipeline.sim.sim_error import SimError

#: Opening range given to a ``continuous`` joint, which has no limits in its URDF.
CONTINUOUS_RANGE = (-math.pi, math.pi)

Array = NDArray[np.float64]


@dataclass(frozen=True)
class MovableJoint:
    """A revolute, continuous or prismatic URDF joint."""

    name: str
    """URDF joint name."""
    type: str
    """``revolute`` (continuous joints included) or ``prismatic``."""
    parent: str
    """Parent link name."""
    child: str
    """Child (moving) link name."""
    axis: Array
    """Unit axis in the joint frame, as the URDF writes it (it fixes the sign of the state)."""
    limits: tuple[float, float]
    """Lower and upper joint value (rad or m); ``CONTINUOUS_RANGE`` for continuous joints."""


@lru_cache(maxsize=512)
def _read_mesh(file: Path, modified_ns: int) -> trimesh.Trimesh | None:
    """A mesh file read once per process and file version (None: no faces); callers copy it."""
    loaded = trimesh.load(file, force="mesh", skip_materials=True, process=False)
    if not isinstance(loaded, trimesh.Trimesh) or not len(loaded.faces):
        return None
    return loaded


class Articulation:
    """A URDF's kinematic tree with forward kinematics and per-link triangle meshes."""

    def __init__(self, urdf_path: str | Path, object_id: str = "") -> None:
        self.path = Path(urdf_path)
        self.object_id = object_id or self.path.parent.name
        if not self.path.is_file():
            raise SimError(self.object_id, "URDF file not found", str(self.path))
        try:
            self.urdf = yourdfpy.URDF.load(str(self.path), load_meshes=False, build_scene_graph=True)
        except Exception as error:  # yourdfpy raises lxml, KeyError, ValueError... for bad files
            raise SimError(self.object_id, f"cannot parse URDF: {error}", str(self.path)) from error
        self.joints: dict[str, MovableJoint] = {}
        for joint in self.urdf.robot.joints:
            if joint.type not in ("revolute", "continuous", "prismatic"):
                continue
            axis = np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), dtype=np.float64)
            if joint.type == "continuous" or joint.limit is None or joint.limit.lower is None:
                limits = CONTINUOUS_RANGE
            else:
                limits = (float(joint.limit.lower) + 0.0, float(joint.limit.upper))  # "-0.0" -> 0.0
            if limits[0] > limits[1]:
                raise SimError(self.object_id, f"joint {joint.name}: lower limit above upper", str(self.path))
            self.joints[joint.name] = MovableJoint(
                name=joint.name,
                type="prismatic" if joint.type == "prismatic" else "revolute",
                parent=joint.parent,
                child=joint.child,
                axis=axis / np.linalg.norm(axis),
                limits=limits,
            )
        self.actuated = tuple(self.urdf.actuated_joint_names)
        self.parent_of = {joint.child: (joint.parent, joint.name) for joint in self.urdf.robot.joints}
        self.links = tuple(link.name for link in self.urdf.robot.links)

    def qpos(self, values: dict[str, float]) -> Array:
        """A configuration vector in yourdfpy's order; joints not named stay at 0 (clipped to limits)."""
        vector = []
        for name in self.actuated:
            joint = self.joints[name]
            vector.append(float(np.clip(values.get(name, 0.0), *joint.limits)))
        return np.asarray(vector)

    def link_poses(self, q: Array) -> dict[str, Array]:
        """world_from_link of every link at configuration ``q``."""
        self.urdf.update_cfg(q)
        return {name: np.asarray(self.urdf.get_transform(name), dtype=np.float64) for name in self.links}

    def joint_frame(self, name: str, q: Array) -> tuple[Array, Array]:
        """Axis direction and the joint origin in the world at ``q`` (the child frame's origin)."""
        joint = self.joints[name]
        self.urdf.update_cfg(q)
        pose = np.asarray(self.urdf.get_transform(joint.child), dtype=np.float64)
        return pose[:3, :3] @ joint.axis, pose[:3, 3].copy()

    def moved_by(self, joints: tuple[str, ...]) -> dict[str, int]:
        """Per link: 1-based index in ``joints`` of the nearest listed joint above it, else 0."""
        index = {self.joints[name].child: k + 1 for k, name in enumerate(joints)}
        labels: dict[str, int] = {}
        for link in self.links:
            current = link
            while current not in index and current in self.parent_of:
                current = self.parent_of[current][0]
            labels[link] = index.get(current, 0)
        return labels

    @cached_property
    def link_meshes(self) -> dict[str, trimesh.Trimesh]:
        """Every link's visual geometry merged into one mesh in the link frame (empty links left out)."""
        meshes: dict[str, trimesh.Trimesh] = {}
        for link in self.urdf.robot.links:
            parts = [self._visual_mesh(visual) for visual in link.visuals]
            parts = [part for part in parts if part is not None and len(part.faces)]
            if parts:
                meshes[link.name] = trimesh.util.concatenate(parts)
        if not meshes:
            raise SimError(self.object_id, "no visual geometry in any link", str(self.path))
        return meshes

    def _visual_mesh(self, visual: yourdfpy.Visual) -> trimesh.Trimesh | None:
        geometry = visual.geometry
        origin = visual.origin if visual.origin is not None else np.eye(4)
        if geometry.box is not None:
            mesh = trimesh.creation.box(extents=geometry.box.size)
        elif geometry.cylinder is not None:
            mesh = trimesh.creation.cylinder(radius=geometry.cylinder.radius, height=geometry.cylinder.length)
        elif geometry.sphere is not None:
            mesh = trimesh.creation.icosphere(radius=geometry.sphere.radius, subdivisions=2)
        elif geometry.mesh is not None:
            file = self.path.parent / geometry.mesh.filename.removeprefix("package://")
            if not file.is_file():
                raise SimError(self.object_id, f"mesh file missing: {geometry.mesh.filename}", str(file))
            try:
                loaded = _read_mesh(file.resolve(), file.stat().st_mtime_ns)
            except Exception as error:  # trimesh raises many kinds for corrupt files
                raise SimError(self.object_id, f"cannot read mesh: {error}", str(file)) from error
            if loaded is None:
                return None
            mesh = loaded.copy()
            if geometry.mesh.scale is not None:
                mesh.apply_scale(geometry.mesh.scale)
        else:
            return None
        mesh.apply_transform(origin)
        return mesh

    def visual_meshes(self, link: str, name_contains: str) -> list[trimesh.Trimesh]:
        """Meshes (link frame) of ``link``'s visuals whose name contains ``name_contains``."""
        visuals = self.urdf.link_map[link].visuals
        meshes = [self._visual_mesh(v) for v in visuals if name_contains in (v.name or "").lower()]
        return [mesh for mesh in meshes if mesh is not None and len(mesh.faces)]

    def mesh_files(self) -> list[Path]:
        """Every mesh file the URDF's visuals reference (for error checks and provenance)."""
        files = []
        for link in self.urdf.robot.links:
            for visual in link.visuals:
                if visual.geometry.mesh is not None:
                    files.append(self.path.parent / visual.geometry.mesh.filename.removeprefix("package://"))
        return files

    def world_meshes(self, q: Array) -> dict[str, trimesh.Trimesh]:
        """Every link's mesh placed in the world at ``q``."""
        poses = self.link_poses(q)
        return {name: mesh.copy().apply_transform(poses[name]) for name, mesh in self.link_meshes.items()}
