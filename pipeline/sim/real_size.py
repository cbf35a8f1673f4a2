"""Real sizes for PartNet-Mobility objects, whose meshes come in a normalised unit scale.

An object is scaled uniformly (a non-uniform scale would bend its joints' frames) so that the
largest side of its closed bounding box is a size drawn from its category's range: the clouds,
camera distances and reach are then those of real rooms. The scaled object is a URDF written
beside the sample (mesh ``scale``, origins and prismatic limits multiplied), which SAPIEN and
the labels both read, so what is drawn and what is labelled stay one object.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

#: Largest side of the closed object, metres, by category: kitchen units and appliances in
#: EN 1116's coordinating sizes (600 mm modules, 850-900 mm worktops, tall units to 2.1 m),
#: interior doors by DIN 18101 (1985-2110 mm high), and the makers' ranges of countertop
#: microwaves (45-60 cm wide), built-in and freestanding ovens (60-95 cm), fridges from
#: under-counter (85 cm) to full height (1.9 m), and storage boxes.
REAL_SIZE_M: dict[str, tuple[float, float]] = {
    "storage_furniture": (0.6, 2.0),
    "table": (0.8, 1.8),
    "fridge": (0.85, 1.9),
    "oven": (0.6, 0.95),
    "dishwasher": (0.82, 0.9),
    "microwave": (0.45, 0.6),
    "box": (0.2, 0.6),
    "door": (1.95, 2.1),
}


def real_size_range(category: str) -> tuple[float, float]:
    """The size range of ``category``; a category without one is an error naming the known ones."""
    try:
        return REAL_SIZE_M[category]
    except KeyError:
        known = ", ".join(REAL_SIZE_M)
        raise ValueError(f"no real size for category {category!r} (known: {known})") from None


def draw_scale(category: str, largest_side: float, rng: np.random.Generator) -> float:
    """The factor that gives an object of ``largest_side`` a size drawn uniformly from its range."""
    low, high = real_size_range(category)
    return float(rng.uniform(low, high)) / largest_side


def _scaled(text: str | None, scale: float) -> str:
    values = [float(v) * scale for v in (text or "0 0 0").split()]
    return " ".join(f"{v:.9g}" for v in values)


def write_scaled_urdf(urdf: Path, scale: float, out: Path) -> Path:
    """A copy of ``urdf`` at ``out`` scaled by ``scale``: mesh paths absolute and scaled, boxes,
    cylinders and spheres, every origin's xyz and every prismatic joint's limits multiplied
    (rotations and revolute limits kept)."""
    tree = ET.parse(urdf)
    for mesh in tree.getroot().iter("mesh"):
        filename = mesh.get("filename", "").removeprefix("package://")
        mesh.set("filename", str((urdf.parent / filename).resolve()))
        mesh.set("scale", _scaled(mesh.get("scale") or "1 1 1", scale))
    for box in tree.getroot().iter("box"):
        box.set("size", _scaled(box.get("size"), scale))
    for shape in (*tree.getroot().iter("cylinder"), *tree.getroot().iter("sphere")):
        for key in ("radius", "length"):
            if shape.get(key) is not None:
                shape.set(key, _scaled(shape.get(key), scale))
    for origin in tree.getroot().iter("origin"):
        if origin.get("xyz") is not None:
            origin.set("xyz", _scaled(origin.get("xyz"), scale))
    for joint in tree.getroot().iter("joint"):
        limit = joint.find("limit")
        if joint.get("type") == "prismatic" and limit is not None:
            for bound in ("lower", "upper"):
                if limit.get(bound) is not None:
                    limit.set(bound, f"{float(limit.get(bound, 0)) * scale:.9g}")
    out.parent.mkdir(parents=True, exist_ok=True)
    tree.write(out, encoding="utf-8", xml_declaration=True)
    return out
