"""Where ArUco markers go: flat on the box faces of each link that both cameras see.

Markers are placed on a grid over every box face whose outward normal faces both cameras
throughout the demonstration, away from handles, the best-seen spots first. Each marker
keeps its corners in its link's frame, in OpenCV order (top-left, top-right, bottom-right,
bottom-left seen from outside, "up" as close to the world's up as the face allows).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d
from numpy.typing import NDArray

from pipeline.geometry import transform_points, unit
from pipeline.sim.objects import SimObject

Array = NDArray[np.float64]

#: Face normals of a box in its own frame.
_FACES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)


@dataclass(frozen=True)
class Marker:
    """One marker on a link."""

    marker_id: int
    """ArUco id."""
    link: str
    """URDF link it is stuck to."""
    label: int
    """0 for the base, k for the link moved by joint k (manipulation order)."""
    corners: Array
    """(4, 3) corners of the black square in the link frame, OpenCV order."""
    normal: Array
    """Outward normal in the link frame."""


def _face_spots(size: Array, origin: Array, face: Array, marker: float) -> list[tuple[Array, Array]]:
    """(centre, outward normal) of the grid spots on one face of a box, link frame."""
    axis = int(np.argmax(np.abs(face)))
    others = [i for i in range(3) if i != axis]
    pitch = marker * (1 + 2 * 0.25) * 1.05  # card with quiet zone, plus a gap
    counts = [int(size[i] // pitch) for i in others]
    spots = []
    for i in range(counts[0]):
        for j in range(counts[1]):
            local = np.zeros(3)
            local[axis] = face[axis] * (size[axis] / 2 + 0.001)
            local[others[0]] = (i - (counts[0] - 1) / 2) * pitch
            local[others[1]] = (j - (counts[1] - 1) / 2) * pitch
            spots.append((transform_points(origin, local), origin[:3, :3] @ face))
    return spots


def place_markers(
    obj: SimObject,
    cameras: tuple[Array, Array],
    configurations: list[Array],
    size: float,
    per_link: int = 6,
    min_facing: float = 0.45,
) -> list[Marker]:
    """Markers of side ``size`` on the base and on every operated link (ids from 0, base first).

    A spot qualifies in a configuration when its face turns at least ``min_facing`` (cosine)
    toward both cameras. Spots are taken greedily: the one that adds the most configurations
    still covered by fewer than two markers, then the best-facing, spread over the link.
    """
    articulation = obj.articulation
    labels = articulation.moved_by(obj.order)
    poses = [articulation.link_poses(q) for q in configurations]
    scenes = [_occluders(obj, q) for q in configurations]
    markers: list[Marker] = []
    for label in range(len(obj.order) + 1):
        candidates = []
        for link in (name for name, k in labels.items() if k == label):
            visuals = articulation.urdf.link_map[link].visuals
            handles = [
                (v.origin[:3, 3], np.asarray(v.geometry.box.size) / 2)
                for v in visuals
                if v.geometry.box is not None and "handle" in (v.name or "")
            ]
            for visual in visuals:
                if visual.geometry.box is None or "handle" in (visual.name or ""):
                    continue
                box = np.asarray(visual.geometry.box.size, float)
                origin = visual.origin if visual.origin is not None else np.eye(4)
                for face in _FACES:
                    dims = [box[i] for i in range(3) if face[i] == 0]
                    side = min(size, min(dims) / (1.5 * 1.05))  # a smaller card where the face is small
                    if side < 0.6 * size:
                        continue
                    for center, normal in _face_spots(box, origin, face, side):
                        if any(np.all(np.abs(center - h) < 0.75 * side + half) for h, half in handles):
                            continue  # under a handle
                        facing = np.array(
                            [
                                _seen(
                                    scene,
                                    transform_points(pose[link], center),
                                    pose[link][:3, :3] @ normal,
                                    cameras,
                                )
                                for pose, scene in zip(poses, scenes, strict=True)
                            ]
                        )
                        if (facing >= min_facing).any():
                            candidates.append((facing, link, center, normal, side))
        coverage = np.zeros(len(configurations))
        chosen: list[tuple[Array, str, Array, Array, float]] = []
        while candidates and len(chosen) < per_link:

            def gain(
                candidate: tuple[Array, str, Array, Array, float],
                chosen: list[tuple[Array, str, Array, Array, float]] = chosen,
                coverage: Array = coverage,
            ) -> tuple[float, float]:
                seen = candidate[0] >= min_facing
                spread = min(
                    (np.linalg.norm(candidate[2] - c[2]) for c in chosen if c[1] == candidate[1]), default=1.0
                )
                return float((seen & (coverage < 2)).sum()), float(candidate[0].mean()) + float(
                    min(spread, 0.5)
                )

            best = max(candidates, key=gain)
            candidates = [
                c
                for c in candidates
                if np.linalg.norm(c[2] - best[2]) > 0.8 * (c[4] + best[4]) or c[1] != best[1]
            ]
            chosen.append(best)
            coverage += best[0] >= min_facing
        for _, link, center, normal, side in chosen:
            corners = _corners(poses[0][link], center, normal, side)
            markers.append(Marker(len(markers), link, label, corners, normal))
    return markers


def _occluders(obj: SimObject, qpos: Array) -> o3d.t.geometry.RaycastingScene:
    scene = o3d.t.geometry.RaycastingScene()
    for mesh in obj.articulation.world_meshes(qpos).values():
        scene.add_triangles(
            o3d.core.Tensor.from_numpy(mesh.vertices.astype(np.float32)),
            o3d.core.Tensor.from_numpy(mesh.faces.astype(np.uint32)),
        )
    return scene


def _seen(
    scene: o3d.t.geometry.RaycastingScene, point: Array, normal: Array, cameras: tuple[Array, Array]
) -> float:
    """How squarely both cameras see ``point`` (the smaller cosine), or -1 when either view is blocked."""
    worst = 1.0
    for camera in cameras:
        offset = camera[:3, 3] - point
        distance = float(np.linalg.norm(offset))
        cosine = float(offset / distance @ normal)
        if cosine <= 0:
            return -1.0
        ray = np.concatenate([point + normal * 0.003, offset / distance]).astype(np.float32)[None]
        hit = float(scene.cast_rays(o3d.core.Tensor.from_numpy(ray))["t_hit"].numpy()[0])
        if hit < distance - 0.01:
            return -1.0
        worst = min(worst, cosine)
    return worst


def _corners(world_from_link: Array, center: Array, normal: Array, size: float) -> Array:
    """Corners in the link frame, "up" along the world's up (or its forward) projected on the face."""
    rotation = world_from_link[:3, :3]
    up_world = np.array([0.0, 0.0, 1.0])
    up = rotation.T @ up_world
    up = up - (up @ normal) * normal
    if np.linalg.norm(up) < 0.3:  # a horizontal face: "up" points away from the viewer side (-x)
        up = rotation.T @ np.array([-1.0, 0.0, 0.0])
        up = up - (up @ normal) * normal
    up = unit(up)
    right = np.cross(up, normal)
    half = size / 2
    return np.stack(
        [
            center - right * half + up * half,
            center + right * half + up * half,
            center + right * half - up * half,
            center - right * half - up * half,
        ]
    )
