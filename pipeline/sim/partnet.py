"""PartNet-Mobility objects (SAPIEN's URDF format) as demonstrable ``SimObject``s.

Handles the quirks of real PartNet-Mobility folders: the Y-up meshes under a root fixed joint
with ``rpy="1.5708 0 -1.5708"`` (forward kinematics carries it), gaps in joint names (joints
are matched to ``mobility_v2.json`` by their child link ``link_<id>``), ``continuous`` joints
without limits, ``-0.0`` limits, several visuals per link sharing one name, and handles that
are separate links fixed to a door.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pipeline.geometry import invert, nearest_point_on_line, transform_points, unit
from pipeline.sim.articulation import CONTINUOUS_RANGE, Articulation
from pipeline.sim.objects import Contact, Operation, SimObject
from pipeline.sim.real_size import draw_scale, write_scaled_urdf
from pipeline.sim.sim_error import SimError

Array = NDArray[np.float64]

#: PartNet-Mobility ``model_cat`` to this project's category names (PartNet's meaning kept:
#: ``storage_furniture`` is not the procedural ``furniture``).
CATEGORY_NAMES = {
    "StorageFurniture": "storage_furniture",
    "Refrigerator": "fridge",
    "WashingMachine": "washing_machine",
}
#: PartNet-Mobility part labels (``semantics.txt``) a person opens in a demonstration; knobs,
#: buttons, wheels and casters turn or press in place and are not demonstrated.
OPENABLE_PARTS = frozenset(
    {"door", "rotation_door", "drawer", "lid", "rotation_lid", "rotation_tray", "shelf"}
)
#: Smallest part demonstrated: its mesh's diagonal as a share of the object's largest side (a
#: door's handle, 9 % of the door, cannot be seen moving in a cloud of the whole door).
MIN_PART_SHARE = 0.15
#: How far a continuous joint (no limits) is opened, radians.
CONTINUOUS_OPENING = math.pi / 2


@dataclass(frozen=True)
class Annotation:
    """A movable part's entry in ``mobility_v2.json`` (its original PartNet annotation)."""

    link: str
    """URDF link of the part (``link_<id>``)."""
    joint: str
    """``hinge`` or ``slider``."""
    direction: Array
    """Axis direction in the Y-up mesh frame."""
    origin: Array
    """A point on the axis in the Y-up mesh frame."""


def find_objects(folders: list[str | Path]) -> list[Path]:
    """Every folder holding a ``mobility.urdf`` under ``folders``, symbolic links followed
    (sorted, missing folders ignored)."""
    found: set[Path] = set()
    for folder in map(Path, folders):
        if folder.is_dir():
            for root, _folders, files in os.walk(folder, followlinks=True):
                if "mobility.urdf" in files:
                    found.add(Path(root))
    return sorted(found)


def category_of(folder: Path) -> str:
    """The project's category name of a PartNet-Mobility folder (from ``meta.json``)."""
    meta = folder / "meta.json"
    if not meta.is_file():
        return "unknown"
    raw = str(json.loads(meta.read_text()).get("model_cat", "unknown"))
    return CATEGORY_NAMES.get(raw, raw.lower())


def mobility_annotations(folder: Path) -> dict[str, Annotation]:
    """The movable parts of ``mobility_v2.json`` by URDF link name (empty if the file is absent)."""
    path = folder / "mobility_v2.json"
    if not path.is_file():
        return {}
    entries: list[dict[str, Any]] = json.loads(path.read_text())
    found = {}
    for entry in entries:
        axis = (entry.get("jointData") or {}).get("axis")
        if entry.get("joint") in ("hinge", "slider") and axis:
            found[f"link_{entry['id']}"] = Annotation(
                f"link_{entry['id']}",
                entry["joint"],
                unit(axis["direction"]),
                np.asarray(axis["origin"], float),
            )
    return found


def _access_order(articulation: Articulation, joints: list[str], rng: np.random.Generator) -> list[str]:
    """A random order where a joint mounted on a part moved by another joint comes after it."""

    def depth(name: str) -> int:
        link, steps = articulation.joints[name].parent, 0
        while link in articulation.parent_of:
            parent, joint = articulation.parent_of[link]
            steps += joint in joints
            link = parent
        return steps

    shuffled = [joints[i] for i in rng.permutation(len(joints))]
    return sorted(shuffled, key=depth)  # stable: random within a depth


def _operation(articulation: Articulation, name: str, closed_q: Array) -> Operation:
    joint = articulation.joints[name]
    lower, upper = joint.limits
    closed = float(np.clip(0.0, lower, upper))
    if joint.limits == CONTINUOUS_RANGE:
        open_limit = closed + CONTINUOUS_OPENING
    else:
        open_limit = upper if upper - closed >= closed - lower else lower
    if open_limit == closed:
        raise SimError(articulation.object_id, f"joint {name} has no range to open", str(articulation.path))
    direction, origin = articulation.joint_frame(name, closed_q)
    direction = direction * np.sign(open_limit - closed)
    subtree = [link for link, k in articulation.moved_by((name,)).items() if k == 1]
    poses = articulation.link_poses(closed_q)
    handles = [(link, mesh) for link in subtree for mesh in articulation.visual_meshes(link, "handle")]
    if not handles:
        meshes = articulation.link_meshes
        handles = [(link, meshes[link]) for link in subtree if link in meshes]
    if not handles:
        raise SimError(articulation.object_id, f"joint {name} moves no visible part", str(articulation.path))
    links = [link for link, mesh in handles for _ in range(len(mesh.vertices))]
    vertices = np.concatenate([transform_points(poses[link], mesh.vertices) for link, mesh in handles])
    if joint.type == "revolute":
        radius = vertices - nearest_point_on_line(vertices, origin, direction)
        score = np.linalg.norm(radius, axis=1)  # a hand pulls where the lever is longest
    else:
        score = vertices @ direction  # ... or on the front-most part of a drawer
    near_best = score >= score.max() - 0.01
    pick = int(
        np.flatnonzero(near_best)[
            np.argmin(np.linalg.norm(vertices[near_best] - vertices[near_best].mean(0), axis=1))
        ]
    )
    point = vertices[pick]
    if joint.type == "revolute":
        pull = np.cross(direction, point - nearest_point_on_line(point, origin, direction))
    else:
        pull = direction
    link_from_world = invert(poses[links[pick]])
    contact = Contact(
        links[pick], transform_points(link_from_world, point), link_from_world[:3, :3] @ unit(pull)
    )
    return Operation(name, closed, open_limit, contact)


@lru_cache(maxsize=32)
def _articulation(urdf: Path, modified_ns: int) -> Articulation:
    """Parsed once per process and file version: its meshes are the slow part of a sample."""
    return Articulation(urdf, urdf.parent.name)


def part_labels(folder: Path) -> dict[str, str]:
    """Link name -> part label of ``semantics.txt`` (``link_0 hinge door``); empty if the file is absent."""
    path = folder / "semantics.txt"
    if not path.is_file():
        return {}
    rows = (line.split() for line in path.read_text().splitlines())
    return {row[0]: row[2] for row in rows if len(row) >= 3}


def openable_joints(articulation: Articulation, labels: dict[str, str], side: float) -> list[str]:
    """The movable joints whose part opens (``OPENABLE_PARTS``; a part ``labels`` do not name,
    as in edited objects whose links were renamed, counts as one) and is large enough to be
    seen moving (``MIN_PART_SHARE`` of the object's largest ``side``)."""
    meshes = articulation.link_meshes

    def seen(link: str) -> bool:
        return link in meshes and float(np.linalg.norm(meshes[link].extents)) >= MIN_PART_SHARE * side

    return [
        name
        for name, joint in articulation.joints.items()
        if (joint.child not in labels or labels[joint.child] in OPENABLE_PARTS) and seen(joint.child)
    ]


@dataclass(frozen=True)
class _Checked:
    """A folder's object as written, once checked: what loading it needs."""

    articulation: Articulation
    openable: list[str]
    """``openable_joints``: the same names at any scale."""
    side: float
    """``largest_side`` of the object as written."""


def _load_checked(folder: Path) -> _Checked:
    """The folder's articulation as written, every mesh file present, at least one part that opens."""
    urdf = folder / "mobility.urdf"
    if not urdf.is_file():
        raise SimError(folder.name, "URDF file not found", str(urdf))
    articulation = _articulation(urdf, urdf.stat().st_mtime_ns)
    for file in articulation.mesh_files():
        if not file.is_file():
            raise SimError(folder.name, "mesh file missing", str(file))
    if not articulation.joints:
        raise SimError(folder.name, "no movable joint (revolute, continuous or prismatic)", str(urdf))
    labels, side = part_labels(folder), largest_side(articulation)
    openable = openable_joints(articulation, labels, side)
    if not openable:
        moving = sorted({labels.get(joint.child, "?") for joint in articulation.joints.values()})
        raise SimError(
            folder.name,
            f"no part that opens (its joints move only: {', '.join(moving)})",
            str(folder / "semantics.txt"),
        )
    return _Checked(articulation, openable, side)


def refusal(folder: str | Path) -> str | None:
    """Why the object in ``folder`` cannot be demonstrated (the error, naming folder and file),
    or None when it can; read before any rendering, so a refused object is counted, not failed."""
    try:
        _load_checked(Path(folder))
    except SimError as error:
        return str(error)
    return None


def largest_side(articulation: Articulation) -> float:
    """Largest side of the closed object's axis-aligned bounding box (its own units)."""
    meshes = articulation.world_meshes(articulation.qpos({}))
    vertices = np.concatenate([mesh.vertices for mesh in meshes.values()])
    return float((vertices.max(axis=0) - vertices.min(axis=0)).max())


def load_object(
    folder: str | Path, rng: np.random.Generator, max_joints: int = 3, workdir: Path | None = None
) -> SimObject:
    """The PartNet-Mobility object in ``folder``, with up to ``max_joints`` of its parts that
    open (``OPENABLE_PARTS``) to operate.

    With ``workdir`` the object is given a real size for its category (``real_size``; the
    scaled URDF is written there), drawn from ``rng``; without it, PartNet's unit scale stays.
    Which joints (when it has more) and their order are drawn from ``rng``; parts mounted on
    another moving part are operated after it.
    """
    folder = Path(folder)
    checked = _load_checked(folder)
    articulation, movable, category = checked.articulation, checked.openable, category_of(folder)
    if workdir is not None:
        try:
            scale = draw_scale(category, checked.side, rng)
        except ValueError as error:
            raise SimError(folder.name, str(error), str(articulation.path)) from None
        scaled = write_scaled_urdf(articulation.path, scale, workdir / f"partnet-{folder.name}.urdf")
        articulation = Articulation(scaled, folder.name)
    chosen = sorted(rng.choice(movable, size=min(max_joints, len(movable)), replace=False).tolist())
    order = _access_order(articulation, chosen, rng)
    closed_q = articulation.qpos({})
    operations = tuple(_operation(articulation, name, closed_q) for name in order)
    obj = SimObject(folder.name, category, "partnet", articulation.path, articulation, operations)
    obj.front = _front(obj)
    return obj


def _front(obj: SimObject) -> Array:
    """The horizontal way the parts open (where a person stands), each part weighted by how far
    its grasp point travels. When that is unclear (a lid opening upward) it is -X, the side
    PartNet-Mobility objects face in SAPIEN's frame (all the doors and drawers here open that way)."""
    articulation = obj.articulation
    closed = obj.closed_qpos()
    poses = articulation.link_poses(closed)
    total = np.zeros(3)
    for op in obj.operations:
        start = transform_points(poses[op.contact.link], op.contact.point)
        opened = articulation.link_poses(articulation.qpos({op.joint: op.open_limit}))[op.contact.link]
        travel = float(np.linalg.norm(transform_points(opened, op.contact.point) - start))
        total += travel * (poses[op.contact.link][:3, :3] @ op.contact.normal)
    total[2] = 0.0
    return unit(total) if np.linalg.norm(total) > 0.05 else np.array([-1.0, 0.0, 0.0])
