"""Where ArUco markers go: flat on the box faces of each link that both cameras see, and on
cards standing off its panels (``tabs``).

Markers are placed on a grid over every box face whose outward normal faces both cameras
throughout the demonstration, away from handles, the best-seen spots first. A moving panel
(a door, a lid, a drawer front) may also carry tabs and wings. A lid's top turns away from
cameras in front of it after a few tens of degrees and its inside only faces them far
later; a tab on its front edge stays in view in between, and ties the two sets of markers
into one layout. A lower drawer's front is hidden by the opened drawer above it; its wings,
beside the cabinet, are not. The base may carry tabs standing up from its top panel, as one
props a card on a cabinet: a rig low enough to see under an opened drawer sees the top
itself edge-on. Each marker keeps its corners in its link's frame, in OpenCV order
(top-left, top-right, bottom-right, bottom-left seen from outside, "up" as close to the
world's up as the face allows). A spot counts as seen only where its image is large enough in
both cameras to be decoded (``MIN_SIDE_PX``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import open3d as o3d
from numpy.typing import NDArray

from pipeline.geometry import invert, transform_points, unit
from pipeline.sim.objects import SimObject
from pipeline.simrig.tabs import card_grid, crosses_sight, stays_clear, tab_spots, wing_spots

Array = NDArray[np.float64]
#: Distance (m) from a handle within which the demonstrator's hand would hide a tab.
HAND_CLEARANCE = 0.05
#: Shortest edge (px) of a marker's image that OpenCV still decodes reliably under the rig's
#: blur and noise; a tilted card's foreshortened edge counts (reports/experiments.md).
MIN_SIDE_PX = 20.0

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
    tab: bool = False
    """True for a card standing off a panel's edge (both sides can be seen; its back is blank)."""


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
    *,
    focal: float,
    min_side_px: float = MIN_SIDE_PX,
    min_facing: float = 0.45,
    tabs: bool = True,
) -> list[Marker]:
    """Markers of side ``size`` on the base and on every operated link (ids from 0, base first).

    A spot qualifies in a configuration when its face turns at least ``min_facing`` (cosine)
    toward both cameras and its image's shortest edge spans ``min_side_px`` in both (cameras
    of ``focal`` px). Spots are taken greedily: the one that adds the most configurations
    still covered by fewer than two markers, then the best-facing, spread over the link. With
    ``tabs``, moving panels offer tabs and wings, and the base's top panel upright tabs (see
    ``tabs``); such a card is chosen only where it adds coverage or faces the cameras better
    than the faces do. Links are served last-moved first, and a card that would hide one already
    chosen from either camera is not offered (the upper drawer's wings would hide the lower's).
    """
    articulation = obj.articulation
    labels = articulation.moved_by(obj.order)
    poses = [articulation.link_poses(q) for q in configurations]
    scenes = [_occluders(obj, q) for q in configurations]
    closed = articulation.link_poses(obj.closed_qpos())  # tabs stand out away from the middle
    middle, _ = obj.bounds()
    context = _TabContext(closed, poses, scenes, middle, obj.lowest_z())
    eyes = np.array([camera[:3, 3] for camera in cameras])
    chosen: dict[int, list[_Spot]] = {}
    for label in reversed(range(len(obj.order) + 1)):
        placed = [c for cards in chosen.values() for c in cards]
        targets = _sight_targets(placed, poses, min_facing)
        candidates = []
        for link in (name for name, k in labels.items() if k == label):
            for spot in _link_spots(obj, link, size, context if tabs else None, base=label == 0):
                square = _corners(poses[0][link], spot.center, spot.normal, spot.side)
                spot.facing = np.array(
                    [
                        _seen(scene, pose, spot, square, cameras, placed)
                        if _decodable(pose[link], square, cameras, focal, min_side_px)
                        else -1.0
                        for pose, scene in zip(poses, scenes, strict=True)
                    ]
                )
                if (spot.facing >= min_facing).any() and not _hides(spot, targets, poses, eyes):
                    candidates.append(spot)
        chosen[label] = _choose(candidates, per_link, min_facing)
    markers: list[Marker] = []
    for label in sorted(chosen):
        for spot in chosen[label]:
            corners = _corners(poses[0][spot.link], spot.center, spot.normal, spot.side)
            markers.append(Marker(len(markers), spot.link, label, corners, spot.normal, spot.tab))
    return markers


def place_decodable(
    obj: SimObject,
    cameras: tuple[Array, Array],
    configurations: list[Array],
    size: float,
    per_link: int = 6,
    *,
    focal: float,
    min_side_px: float = MIN_SIDE_PX,
    grow: float = 1.15,
    tries: int = 8,
) -> tuple[list[Marker], float]:
    """``place_markers`` at ``size``, printed ``grow`` times larger (up to ``tries`` times) while
    some part has no spot both cameras could decode: what one does on finding a part's markers
    too small. Returns the markers and the printed side (m); a ValueError names the parts
    still bare at the largest size."""
    parts = set(range(len(obj.order) + 1))
    for attempt in range(tries):
        markers = place_markers(
            obj, cameras, configurations, size, per_link, focal=focal, min_side_px=min_side_px
        )
        if {m.label for m in markers} == parts:
            return markers, size
        if attempt < tries - 1:
            size *= grow
    bare = sorted(parts - {m.label for m in markers})
    names = ["the base" if k == 0 else f"the link of joint {obj.order[k - 1]!r}" for k in bare]
    raise ValueError(
        f"{obj.object_id}: no spot on {', '.join(names)} that both cameras decode (shortest edge"
        f" {min_side_px:g} px at focal {focal:g} px), even with markers printed at {size * 1e3:.0f} mm"
    )


@dataclass(frozen=True)
class _TabContext:
    """What tab and wing spots are checked against."""

    closed: dict[str, Array]
    """world_from_link of the closed object: a panel's outward side points away from its middle."""
    poses: list[dict[str, Array]]
    """world_from_link in every configuration of the demonstration."""
    scenes: list[o3d.t.geometry.RaycastingScene]
    """The object's surfaces in each of those configurations."""
    middle: Array
    """Centre of the closed object's bounding box, world."""
    floor: float
    """Height of the floor (the closed object's lowest point), world z."""


@dataclass
class _Spot:
    """A place a marker could go, and how well both cameras see it in each configuration."""

    link: str
    center: Array
    normal: Array
    side: float
    tab: bool
    facing: Array = field(default_factory=lambda: np.empty(0))


def _link_spots(
    obj: SimObject,
    link: str,
    size: float,
    tabs: _TabContext | None,
    base: bool = False,
) -> list[_Spot]:
    """Every face spot of a link's boxes, away from its handles; with ``tabs``, the tabs and (on
    a moving link) the wings that stay clear of the object and the floor all the way. On the
    ``base`` only the tabs standing up from a horizontal panel, where a card props up."""
    visuals = obj.articulation.urdf.link_map[link].visuals
    handles = [
        (v.origin[:3, 3], np.asarray(v.geometry.box.size) / 2)
        for v in visuals
        if v.geometry.box is not None and "handle" in (v.name or "")
    ]
    spots = []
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
                if not any(np.all(np.abs(center - h) < 0.75 * side + half) for h, half in handles):
                    spots.append(_Spot(link, center, normal, side, tab=False))
        if tabs is not None:
            thin = int(np.argmin(box))
            world_from_box = tabs.closed[link] @ origin
            outward = np.sign((world_from_box[:3, 3] - tabs.middle) @ world_from_box[:3, thin]) or 1.0
            if base and outward * world_from_box[2, thin] < 0.9:
                continue
            in_plane = np.arange(3) != thin  # the hand holding a handle hides the tabs beside it
            link_poses = [pose[link] for pose in tabs.poses]
            for place in (tab_spots,) if base else (tab_spots, wing_spots):
                for center, normal in place(box, origin, size, float(outward)):
                    if any(
                        np.linalg.norm((center - h)[in_plane]) < size + half.max() + HAND_CLEARANCE
                        for h, half in handles
                    ):
                        continue
                    if not stays_clear(card_grid(center, normal, size), link_poses, tabs.scenes, tabs.floor):
                        continue
                    spots.append(_Spot(link, center, normal, size, tab=True))
    return spots


def _sight_targets(chosen: list[_Spot], poses: list[dict[str, Array]], min_facing: float) -> list[Array]:
    """Per configuration, the world centres and corners of the ``chosen`` markers seen in it."""
    targets = []
    for k, pose in enumerate(poses):
        points = [
            transform_points(
                pose[c.link], np.vstack([c.center, _corners(np.eye(4), c.center, c.normal, c.side)])
            )
            for c in chosen
            if c.facing[k] >= min_facing
        ]
        targets.append(np.concatenate(points) if points else np.empty((0, 3)))
    return targets


def _hides(card: _Spot, targets: list[Array], poses: list[dict[str, Array]], eyes: Array) -> bool:
    """Whether ``card`` (its quiet zone included) crosses a sight line from one of the ``eyes``
    to one of the ``targets`` of a configuration (``_sight_targets``)."""
    square = _corners(np.eye(4), card.center, card.normal, card.side)
    return any(
        len(points) and crosses_sight(transform_points(pose[card.link], square), points, eyes)
        for pose, points in zip(poses, targets, strict=True)
    )


def _choose(candidates: list[_Spot], count: int, min_facing: float) -> list[_Spot]:
    """Greedy choice: most configurations still seen by fewer than two markers, then the best
    facing plus spread over the link; spots too close to a chosen one drop out."""
    coverage = np.zeros(len(candidates[0].facing)) if candidates else np.zeros(0)
    chosen: list[_Spot] = []
    while candidates and len(chosen) < count:

        def gain(
            spot: _Spot, chosen: list[_Spot] = chosen, coverage: Array = coverage
        ) -> tuple[float, float]:
            seen = spot.facing >= min_facing
            spread = min(
                (float(np.linalg.norm(spot.center - c.center)) for c in chosen if c.link == spot.link),
                default=1.0,
            )
            return float((seen & (coverage < 2)).sum()), float(spot.facing.mean()) + min(spread, 0.5)

        best = max(candidates, key=gain)
        candidates = [
            c
            for c in candidates
            if np.linalg.norm(c.center - best.center) > 0.8 * (c.side + best.side) or c.link != best.link
        ]
        chosen.append(best)
        coverage += best.facing >= min_facing
    return chosen


def _occluders(obj: SimObject, qpos: Array) -> o3d.t.geometry.RaycastingScene:
    scene = o3d.t.geometry.RaycastingScene()
    for mesh in obj.articulation.world_meshes(qpos).values():
        scene.add_triangles(
            o3d.core.Tensor.from_numpy(mesh.vertices.astype(np.float32)),
            o3d.core.Tensor.from_numpy(mesh.faces.astype(np.uint32)),
        )
    return scene


def _decodable(
    world_from_link: Array, square: Array, cameras: tuple[Array, Array], focal: float, min_side_px: float
) -> bool:
    """Whether the shortest edge of ``square`` (link frame) spans ``min_side_px`` in both cameras."""
    world = transform_points(world_from_link, square)
    for camera in cameras:
        local = transform_points(invert(camera), world)
        if (local[:, 2] <= 0).any():
            return False
        pixels = local[:, :2] / local[:, 2:] * focal
        if np.linalg.norm(pixels - np.roll(pixels, 1, axis=0), axis=1).min() < min_side_px:
            return False
    return True


def _seen(
    scene: o3d.t.geometry.RaycastingScene,
    pose: dict[str, Array],
    spot: _Spot,
    square: Array,
    cameras: tuple[Array, Array],
    placed: list[_Spot],
) -> float:
    """How squarely both cameras see the spot (the smaller cosine at its centre), or -1 when
    the object or a card already ``placed`` blocks either view of its centre or a corner of
    ``square`` (its corners, link frame)."""
    world_from_link = pose[spot.link]
    normal = world_from_link[:3, :3] @ spot.normal
    points = transform_points(world_from_link, np.vstack([spot.center, square])) + normal * 0.003
    eyes = np.array([camera[:3, 3] for camera in cameras])
    worst = 1.0
    for eye in eyes:
        offsets = eye - points
        distances = np.linalg.norm(offsets, axis=1)
        cosine = float(offsets[0] / distances[0] @ normal)
        if cosine <= 0:
            return -1.0
        rays = np.hstack([points, offsets / distances[:, None]]).astype(np.float32)
        hits = scene.cast_rays(o3d.core.Tensor.from_numpy(rays))["t_hit"].numpy()
        if (hits < distances - 0.01).any():
            return -1.0
        worst = min(worst, cosine)
    for card in placed:
        corners = _corners(np.eye(4), card.center, card.normal, card.side)
        if crosses_sight(transform_points(pose[card.link], corners), points, eyes):
            return -1.0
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
