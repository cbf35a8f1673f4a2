"""Joint axes drawn on image axes, in the colour of each point label."""

from __future__ import annotations

from typing import Any

import numpy as np

from pipeline.clouds.pinhole import project

#: Colour of each point label: base, joint 1, 2, 3 (further ones cycle).
LINK_COLOURS = ("#9e9e9e", "#d62728", "#1f77b4", "#2ca02c", "#9467bd")


def draw_axis(
    axis: Any, K: np.ndarray, joint: dict[str, Any], number: int, length: float, width: float = 2
) -> None:
    """Draw joint ``number``'s axis, ``length`` m either side of its position, numbered, on image axes."""
    position, direction = np.asarray(joint["position"]), np.asarray(joint["direction"])
    ends = np.stack([position - length * direction, position + length * direction])
    if (ends[:, 2] <= 0.05).any():
        return  # reaches behind the camera
    line = project(K, ends)
    colour = LINK_COLOURS[number % len(LINK_COLOURS)]
    axis.plot(line[:, 0], line[:, 1], "-", color=colour, linewidth=width)
    tip = project(K, position[None])[0]
    axis.text(
        tip[0],
        tip[1],
        str(number),
        color="white",
        fontsize=9,
        weight="bold",
        ha="center",
        va="center",
        bbox={"boxstyle": "circle,pad=0.2", "fc": colour, "ec": "none"},
    )
