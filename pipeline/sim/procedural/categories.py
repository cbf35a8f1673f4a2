"""The paper's seven categories as random URDF generators.

Every generator draws sizes and layout from ``rng`` within ranges of real appliances and
furniture, and returns the operated joints in an order a person could follow: a part that
sits behind another (the fridge drawer behind its door) always comes after it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from pipeline.sim.procedural.builder import (
    GAP,
    Box,
    PartJoint,
    UrdfBuilder,
    add_door,
    add_drawer,
    add_lid,
    shell,
)

Generator = Callable[[UrdfBuilder, np.random.Generator], list[PartJoint]]


def _ordered(
    rng: np.random.Generator, parts: list[PartJoint], before: dict[str, str] | None = None
) -> list[PartJoint]:
    """A random order of ``parts`` in which every ``before[b]`` (a joint name) precedes ``b``."""
    before = before or {}
    while True:
        order = [parts[i] for i in rng.permutation(len(parts))]
        names = [part.name for part in order]
        if all(names.index(first) < names.index(second) for second, first in before.items()):
            return order


def microwave(builder: UrdfBuilder, rng: np.random.Generator) -> list[PartJoint]:
    """One revolute door; a control panel beside it."""
    w, d, h, t = rng.uniform(0.45, 0.6), rng.uniform(0.32, 0.45), rng.uniform(0.26, 0.36), 0.015
    panel = rng.uniform(0.1, 0.14)
    panel_right = bool(rng.integers(2))  # seen from the front
    y_panel = w / 2 - panel / 2 if panel_right else -w / 2 + panel / 2
    boxes = [*shell(w, d, h, t), Box((0.03, panel, h), (d / 2 - 0.015, y_panel, h / 2), "control_panel")]
    builder.add_link("base", boxes)
    y_door = (-w / 2, w / 2 - panel) if panel_right else (-w / 2 + panel, w / 2)
    door = add_door(
        builder,
        rng,
        "door",
        "base",
        x_front=d / 2 + GAP,
        y_range=y_door,
        z_range=(0.0, h),
        hinge_right=not panel_right,
        max_angle_deg=(90.0, 120.0),
    )
    return [door]


def laptop(builder: UrdfBuilder, rng: np.random.Generator) -> list[PartJoint]:
    """A base slab and a lid on a hinge at its back edge."""
    w, d, hb, tl = (
        rng.uniform(0.28, 0.4),
        rng.uniform(0.2, 0.28),
        rng.uniform(0.012, 0.022),
        rng.uniform(0.005, 0.01),
    )
    builder.add_link("base", [Box((d, w, hb), (0.0, 0.0, hb / 2), "keyboard_base")])
    lid = add_lid(
        builder,
        rng,
        "lid",
        "base",
        hinge=(-d / 2, 0.0, hb + GAP),
        length=d,
        width=w,
        thickness=tl,
        toward="+x",
        max_angle_deg=(95.0, 135.0),
    )
    return [lid]


def washing_machine(builder: UrdfBuilder, rng: np.random.Generator) -> list[PartJoint]:
    """A cabinet with a front-loading door on a vertical hinge."""
    w, d, h = rng.uniform(0.55, 0.65), rng.uniform(0.5, 0.62), rng.uniform(0.8, 0.9)
    s = rng.uniform(0.32, 0.42)
    z0 = rng.uniform(0.3, 0.42) * h
    builder.add_link(
        "base",
        [
            Box((d, w, h), (0.0, 0.0, h / 2), "body"),
            Box((0.04, w * 0.9, 0.12), (d / 2, 0.0, h - 0.07), "control_panel"),
        ],
    )
    y0 = rng.uniform(-0.05, 0.05) - s / 2
    door = add_door(
        builder,
        rng,
        "door",
        "base",
        x_front=d / 2 + GAP,
        y_range=(y0, y0 + s),
        z_range=(z0, z0 + s),
        hinge_right=bool(rng.integers(2)),
        max_angle_deg=(90.0, 135.0),
        thickness=0.05,
    )
    return [door]


def fridge(builder: UrdfBuilder, rng: np.random.Generator) -> list[PartJoint]:
    """One or two doors and an inner drawer that can only be reached once its door is open."""
    w, d, h, t = rng.uniform(0.6, 0.9), rng.uniform(0.6, 0.72), rng.uniform(1.5, 1.9), 0.04
    builder.add_link("base", shell(w, d, h, t))
    x_front = d / 2 + GAP
    layout = rng.choice(["single", "side_by_side", "freezer_top"])
    doors: list[PartJoint] = []
    if layout == "single":
        doors.append(
            add_door(
                builder,
                rng,
                "door",
                "base",
                x_front=x_front,
                y_range=(-w / 2, w / 2),
                z_range=(0.0, h),
                hinge_right=bool(rng.integers(2)),
            )
        )
        cover, drawer_y = doors[0], (-w / 2 + t, w / 2 - t)
    elif layout == "side_by_side":
        doors.append(
            add_door(
                builder,
                rng,
                "left_door",
                "base",
                x_front=x_front,
                y_range=(-w / 2, 0.0),
                z_range=(0.0, h),
                hinge_right=False,
            )
        )
        doors.append(
            add_door(
                builder,
                rng,
                "right_door",
                "base",
                x_front=x_front,
                y_range=(0.0, w / 2),
                z_range=(0.0, h),
                hinge_right=True,
            )
        )
        left = bool(rng.integers(2))
        cover = doors[0] if left else doors[1]
        drawer_y = (-w / 2 + t, -0.01) if left else (0.01, w / 2 - t)
    else:
        split = h * rng.uniform(0.62, 0.72)
        hinge_right = bool(rng.integers(2))
        doors.append(
            add_door(
                builder,
                rng,
                "door",
                "base",
                x_front=x_front,
                y_range=(-w / 2, w / 2),
                z_range=(0.0, split),
                hinge_right=hinge_right,
            )
        )
        doors.append(
            add_door(
                builder,
                rng,
                "freezer_door",
                "base",
                x_front=x_front,
                y_range=(-w / 2, w / 2),
                z_range=(split, h),
                hinge_right=hinge_right,
            )
        )
        cover, drawer_y = doors[0], (-w / 2 + t, w / 2 - t)
    drawer_h = rng.uniform(0.18, 0.26)
    drawer = add_drawer(
        builder,
        rng,
        "crisper_drawer",
        "base",
        x_front=d / 2 - 0.05,
        y_range=drawer_y,
        z_range=(t, t + drawer_h),
        depth=d - t - 0.1,
        front=False,
    )
    return _ordered(rng, [*doors, drawer], before={drawer.name: cover.name})


def drawer(builder: UrdfBuilder, rng: np.random.Generator) -> list[PartJoint]:
    """A cabinet with one to three drawers stacked."""
    w, d, t = rng.uniform(0.4, 0.9), rng.uniform(0.4, 0.6), 0.018
    count = int(rng.integers(1, 4))
    h = count * rng.uniform(0.15, 0.3) + 2 * t
    builder.add_link("base", shell(w, d, h, t))
    edges = np.linspace(t, h - t, count + 1)
    parts = [
        add_drawer(
            builder,
            rng,
            f"drawer_{k + 1}",
            "base",
            x_front=d / 2 + GAP,
            y_range=(-w / 2 + t, w / 2 - t),
            z_range=(float(edges[k]), float(edges[k + 1])),
            depth=d - 2 * t,
        )
        for k in range(count)
    ]
    return _ordered(rng, parts)


def box(builder: UrdfBuilder, rng: np.random.Generator) -> list[PartJoint]:
    """An open-top box with one lid hinged at the back or two flaps hinged at the sides."""
    w, d, h, t = rng.uniform(0.25, 0.6), rng.uniform(0.2, 0.5), rng.uniform(0.15, 0.4), 0.01
    body = shell(w, d, h, t, top=False)
    body.append(Box((t, w, h), (d / 2 - t / 2, 0.0, h / 2), "front"))
    builder.add_link("base", body)
    z = h + GAP
    if rng.integers(2):
        return [
            add_lid(
                builder,
                rng,
                "lid",
                "base",
                hinge=(-d / 2, 0.0, z),
                length=d,
                width=w,
                thickness=t,
                toward="+x",
                max_angle_deg=(95.0, 150.0),
            )
        ]
    flaps = [
        add_lid(
            builder,
            rng,
            "left_flap",
            "base",
            hinge=(0.0, -w / 2, z),
            length=w / 2 - GAP,
            width=d,
            thickness=t,
            toward="+y",
            max_angle_deg=(100.0, 180.0),
        ),
        add_lid(
            builder,
            rng,
            "right_flap",
            "base",
            hinge=(0.0, w / 2, z),
            length=w / 2 - GAP,
            width=d,
            thickness=t,
            toward="-y",
            max_angle_deg=(100.0, 180.0),
        ),
    ]
    return _ordered(rng, flaps)


def furniture(builder: UrdfBuilder, rng: np.random.Generator) -> list[PartJoint]:
    """A cabinet of two or three stacked sections, doors and drawers mixed (held out of training)."""
    w, d, t = rng.uniform(0.5, 1.1), rng.uniform(0.4, 0.6), 0.02
    count = int(rng.integers(2, 4))
    kinds = ["door", "drawer", *rng.choice(["door", "drawer"], size=count - 2)]
    kinds = [kinds[i] for i in rng.permutation(count)]
    heights = [rng.uniform(0.35, 0.7) if kind == "door" else rng.uniform(0.15, 0.28) for kind in kinds]
    h = sum(heights) + 2 * t
    builder.add_link("base", shell(w, d, h, t))
    parts, z = [], t
    for k, (kind, height) in enumerate(zip(kinds, heights, strict=True)):
        z_range = (z, z + height)
        if kind == "door":
            parts.append(
                add_door(
                    builder,
                    rng,
                    f"door_{k + 1}",
                    "base",
                    x_front=d / 2 + GAP,
                    y_range=(-w / 2, w / 2),
                    z_range=z_range,
                    hinge_right=bool(rng.integers(2)),
                )
            )
        else:
            parts.append(
                add_drawer(
                    builder,
                    rng,
                    f"drawer_{k + 1}",
                    "base",
                    x_front=d / 2 + GAP,
                    y_range=(-w / 2 + t, w / 2 - t),
                    z_range=z_range,
                    depth=d - 2 * t,
                )
            )
        z += height
    return _ordered(rng, parts)


#: Generator of each category, by the name used in params and shards.
CATEGORIES: dict[str, Generator] = {
    "microwave": microwave,
    "laptop": laptop,
    "washing_machine": washing_machine,
    "fridge": fridge,
    "drawer": drawer,
    "box": box,
    "furniture": furniture,
}
