"""A simple hand proxy: a palm on the grasp point and a forearm reaching away from the part.

It moves with the held link, so it occludes the handle and the part near it as a real hand
does in a demonstration. Its boxes are given in the contact frame (``contact_frame``):
origin at the grasp point, z into the surface (along ``-normal``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from pipeline.geometry import make_transform, unit
from pipeline.sim.objects import Contact

Array = NDArray[np.float64]

#: (half extents, centre) of each box, contact frame, metres: palm, then forearm.
HAND_BOXES: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...] = (
    ((0.045, 0.04, 0.017), (0.0, 0.0, -0.02)),
    ((0.035, 0.035, 0.14), (0.0, 0.02, -0.177)),
)


def contact_frame(contact: Contact) -> Array:
    """``link_from_contact``: origin at the grasp point, z along ``-normal``, x as horizontal as can be."""
    z = -unit(contact.normal)
    reference = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = unit(np.cross(reference, z))
    y = np.cross(z, x)
    return make_transform(np.column_stack([x, y, z]), contact.point)
