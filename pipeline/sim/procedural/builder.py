"""Building blocks of procedural objects: boxes, a URDF writer, and the parts people operate.

Conventions of every generated object: metres, Z up, the front faces +X, the base stands on
z = 0 centred on the Z axis. Each part adder returns the joint it created with its contact.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np

from pipeline.sim.objects import Contact

#: Clearance between a moving part and the body, so their faces never coincide.
GAP = 0.003


@dataclass(frozen=True)
class Box:
    """An axis-aligned box in its link's frame."""

    size: tuple[float, float, float]
    """Extents along x, y, z (m)."""
    center: tuple[float, float, float]
    """Centre in the link frame (m)."""
    name: str = "panel"
    """Visual name; parts a hand holds are named ``handle``."""


@dataclass(frozen=True)
class PartJoint:
    """A joint the builder created, with how a person opens it."""

    name: str
    """URDF joint name."""
    open_limit: float
    """Fully open joint value (rad or m); closed is 0."""
    contact: Contact
    """Where the hand holds the part (link frame)."""


@dataclass
class UrdfBuilder:
    """Collects links and joints and writes them as URDF with box visuals."""

    name: str
    links: dict[str, list[Box]] = field(default_factory=dict)
    joints: list[ET.Element] = field(default_factory=list)

    def add_link(self, name: str, boxes: list[Box]) -> None:
        """A link made of ``boxes``."""
        if name in self.links:
            raise ValueError(f"duplicate link {name!r}")
        self.links[name] = boxes

    def add_joint(
        self,
        name: str,
        kind: str,
        parent: str,
        child: str,
        origin: tuple[float, float, float],
        axis: tuple[float, float, float],
        limits: tuple[float, float],
    ) -> None:
        """A revolute or prismatic joint whose frame is the child link's frame at ``origin``."""
        joint = ET.Element("joint", name=name, type=kind)
        ET.SubElement(joint, "origin", xyz=_numbers(origin), rpy="0 0 0")
        ET.SubElement(joint, "axis", xyz=_numbers(axis))
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)
        ET.SubElement(
            joint, "limit", lower=f"{limits[0]:.6f}", upper=f"{limits[1]:.6f}", effort="10", velocity="1"
        )
        self.joints.append(joint)

    def to_xml(self) -> str:
        """The URDF document."""
        robot = ET.Element("robot", name=self.name)
        for link_name, boxes in self.links.items():
            link = ET.SubElement(robot, "link", name=link_name)
            inertial = ET.SubElement(link, "inertial")
            ET.SubElement(inertial, "mass", value="1.0")
            ET.SubElement(inertial, "inertia", ixx="0.01", iyy="0.01", izz="0.01", ixy="0", ixz="0", iyz="0")
            for box in boxes:
                visual = ET.SubElement(link, "visual", name=box.name)
                ET.SubElement(visual, "origin", xyz=_numbers(box.center), rpy="0 0 0")
                ET.SubElement(ET.SubElement(visual, "geometry"), "box", size=_numbers(box.size))
        robot.extend(self.joints)
        ET.indent(robot)
        return ET.tostring(robot, encoding="unicode", xml_declaration=True) + "\n"


def _numbers(values: tuple[float, ...]) -> str:
    return " ".join(f"{value:.6f}" for value in values)


def shell(
    width: float, depth: float, height: float, wall: float, *, z0: float = 0.0, top: bool = True
) -> list[Box]:
    """A box open at the front (+X): back, bottom, sides and (optionally) top walls."""
    x_back = -depth / 2 + wall / 2
    boxes = [
        Box((wall, width, height), (x_back, 0.0, z0 + height / 2), "back"),
        Box((depth, width, wall), (0.0, 0.0, z0 + wall / 2), "bottom"),
        Box((depth, wall, height), (0.0, width / 2 - wall / 2, z0 + height / 2), "side"),
        Box((depth, wall, height), (0.0, -width / 2 + wall / 2, z0 + height / 2), "side"),
    ]
    if top:
        boxes.append(Box((depth, width, wall), (0.0, 0.0, z0 + height - wall / 2), "top"))
    return boxes


def add_door(
    builder: UrdfBuilder,
    rng: np.random.Generator,
    name: str,
    parent: str,
    *,
    x_front: float,
    y_range: tuple[float, float],
    z_range: tuple[float, float],
    hinge_right: bool,
    max_angle_deg: tuple[float, float] = (95.0, 125.0),
    thickness: float = 0.02,
) -> PartJoint:
    """A door on a vertical hinge at one side edge of a front opening; it swings outward."""
    width, height = y_range[1] - y_range[0], z_range[1] - z_range[0]
    y_hinge = y_range[1] if hinge_right else y_range[0]
    side = -1.0 if hinge_right else 1.0  # the panel extends from the hinge toward this side
    z_center = (z_range[0] + z_range[1]) / 2
    handle_y = side * (width - rng.uniform(0.04, 0.08))
    handle_z = rng.uniform(-0.25, 0.25) * height
    handle_length = min(0.25, 0.5 * height)
    boxes = [
        Box((thickness, width - 2 * GAP, height - 2 * GAP), (thickness / 2 + GAP, side * width / 2, 0.0)),
        Box((0.03, 0.02, handle_length), (thickness + GAP + 0.015, handle_y, handle_z), "handle"),
    ]
    builder.add_link(name, boxes)
    upper = math.radians(rng.uniform(*max_angle_deg))
    axis = (0.0, 0.0, 1.0) if hinge_right else (0.0, 0.0, -1.0)
    builder.add_joint(
        f"{name}_hinge", "revolute", parent, name, (x_front, y_hinge, z_center), axis, (0.0, upper)
    )
    contact = Contact(name, np.array([thickness + GAP + 0.03, handle_y, handle_z]), np.array([1.0, 0.0, 0.0]))
    return PartJoint(f"{name}_hinge", upper, contact)


def add_drawer(
    builder: UrdfBuilder,
    rng: np.random.Generator,
    name: str,
    parent: str,
    *,
    x_front: float,
    y_range: tuple[float, float],
    z_range: tuple[float, float],
    depth: float,
    front: bool = True,
    wall: float = 0.012,
) -> PartJoint:
    """A drawer sliding out along +X: a tray with a front panel (optional) and a handle bar."""
    width, height = y_range[1] - y_range[0], z_range[1] - z_range[0]
    inner_w, inner_h = width - 2 * GAP, height - 2 * GAP
    tray_h = inner_h * (1.0 if front else 0.7)
    bottom = -inner_h / 2
    boxes = [
        Box((depth, inner_w, wall), (-depth / 2, 0.0, bottom + wall / 2), "bottom"),
        Box((depth, wall, tray_h), (-depth / 2, inner_w / 2 - wall / 2, bottom + tray_h / 2), "side"),
        Box((depth, wall, tray_h), (-depth / 2, -inner_w / 2 + wall / 2, bottom + tray_h / 2), "side"),
        Box((wall, inner_w, tray_h), (-depth + wall / 2, 0.0, bottom + tray_h / 2), "back"),
        Box((wall, inner_w, tray_h), (-wall / 2, 0.0, bottom + tray_h / 2), "front"),
    ]
    handle_z = bottom + tray_h * rng.uniform(0.55, 0.8)
    handle_w = min(0.3, 0.5 * inner_w)
    boxes.append(Box((0.03, handle_w, 0.02), (0.015 + GAP, 0.0, handle_z), "handle"))
    builder.add_link(name, boxes)
    upper = depth * rng.uniform(0.55, 0.85)
    center = (x_front, (y_range[0] + y_range[1]) / 2, (z_range[0] + z_range[1]) / 2)
    builder.add_joint(f"{name}_slide", "prismatic", parent, name, center, (1.0, 0.0, 0.0), (0.0, upper))
    contact = Contact(name, np.array([0.03 + GAP, 0.0, handle_z]), np.array([1.0, 0.0, 0.0]))
    return PartJoint(f"{name}_slide", upper, contact)


def add_lid(
    builder: UrdfBuilder,
    rng: np.random.Generator,
    name: str,
    parent: str,
    *,
    hinge: tuple[float, float, float],
    length: float,
    width: float,
    thickness: float,
    toward: str,
    max_angle_deg: tuple[float, float],
) -> PartJoint:
    """A flat lid on a horizontal hinge, lying on top, lifted at its free edge.

    ``toward`` is the direction the lid extends from the hinge: ``+x`` (hinge at the back),
    ``+y`` or ``-y`` (flaps hinged at a side edge).
    """
    reach = length - rng.uniform(0.01, 0.03)
    if toward == "+x":
        boxes = [Box((length, width, thickness), (length / 2, 0.0, thickness / 2))]
        axis, point = (0.0, -1.0, 0.0), (reach, rng.uniform(-0.2, 0.2) * width, thickness)
    elif toward in ("+y", "-y"):
        sign = 1.0 if toward == "+y" else -1.0
        boxes = [Box((width, length, thickness), (0.0, sign * length / 2, thickness / 2))]
        axis, point = (sign, 0.0, 0.0), (rng.uniform(-0.2, 0.2) * width, sign * reach, thickness)
    else:
        raise ValueError(f"toward must be +x, +y or -y, not {toward!r}")
    builder.add_link(name, boxes)
    upper = math.radians(rng.uniform(*max_angle_deg))
    builder.add_joint(f"{name}_hinge", "revolute", parent, name, hinge, axis, (0.0, upper))
    contact = Contact(name, np.array(point), np.array([0.0, 0.0, 1.0]))
    return PartJoint(f"{name}_hinge", upper, contact)
