"""Points on a recorded object's true surface, from the recorder's truth file (scoring only)."""

from __future__ import annotations

import tempfile
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from pipeline.geometry import invert, transform_points
from pipeline.sim import procedural
from pipeline.sim.hand import HAND_BOXES

Array = NDArray[np.float64]
#: A card reaches this far past its printed square (its quiet zone), as a multiple of the square.
CARD_SCALE = 1.6


def true_surface(truth: dict[str, Any], frame: int = 0, per_link: int = 20000) -> Array:
    """Points on the object's meshes and marker cards in camera 1's frame at ``frame`` of the
    session whose ``truth`` (the recorder's truth file) this is."""
    poses = {link: np.asarray(pose) for link, pose in truth["frames"][frame]["link_poses"].items()}
    category, seed = truth["object_id"].rsplit("-", 1)
    rng = np.random.default_rng(0)
    surface = []
    with tempfile.TemporaryDirectory(prefix="oksm-truth-") as folder:
        obj = procedural.generate(category, int(seed), folder)
        for link, mesh in obj.articulation.link_meshes.items():
            surface.append(np.asarray(mesh.copy().apply_transform(poses[link]).sample(per_link)))
    for marker in truth["markers"].values():
        corners = np.asarray(marker["corners_link"])
        centre = corners.mean(axis=0)
        card = centre + (corners - centre) * CARD_SCALE
        uv = rng.uniform(0, 1, (400, 2))
        spots = card[0] + uv[:, :1] * (card[1] - card[0]) + uv[:, 1:] * (card[3] - card[0])
        pose = poses[marker["link"]]
        surface.append(spots @ pose[:3, :3].T + pose[:3, 3])
    return np.concatenate(surface)


def in_hand(points: Array, truth: dict[str, Any], frame: int = 0, reach: float = 0.015) -> NDArray[np.bool_]:
    """Which ``points`` (camera 1) lie within ``reach`` of the hand proxy's boxes at ``frame``
    (False for all where the truth file holds no hand pose)."""
    pose = truth["frames"][frame].get("hand")
    if pose is None:
        return np.zeros(len(points), bool)
    local = transform_points(invert(np.asarray(pose)), points)
    inside = np.zeros(len(points), bool)
    for half, centre in HAND_BOXES:
        inside |= np.all(np.abs(local - np.asarray(centre)) <= np.asarray(half) + reach, axis=1)
    return inside


def crop_scores(
    scene: Array, kept: Array, surface: Array, reach: float = 0.015
) -> tuple[float, float, float]:
    """IoU, precision and recall of the ``kept`` points as the object's among ``scene`` (the
    points the crop chose from): a scene point is the object's within ``reach`` of the true
    ``surface``."""
    on_object = cKDTree(surface).query(scene)[0] < reach
    in_crop = cKDTree(kept).query(scene)[0] < 1e-9
    both = float((on_object & in_crop).sum())
    return (
        both / max(1, (on_object | in_crop).sum()),
        both / max(1, in_crop.sum()),
        both / max(1, on_object.sum()),
    )
