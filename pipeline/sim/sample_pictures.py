"""A picture of a sample: a few frames as the camera saw them, true axes drawn and numbered."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from pipeline.clouds.drawing import LINK_COLOURS, draw_axis
from pipeline.clouds.pinhole import project
from pipeline.io import atomic_path


def plot_sample(row: dict[str, Any], path: str | Path, frames: int = 4) -> None:
    """Write ``frames`` evenly spaced frames of a sequence row as one PNG."""
    points = np.asarray(row["points"], dtype=np.float64)
    labels = np.asarray(row["point_link"])
    K = np.asarray(row["camera_intrinsics"], dtype=np.float64)
    width, height = (int(v) for v in row["image_size"])
    joints = row["oksm"]["joints"]
    shown = np.linspace(0, len(points) - 1, frames).round().astype(int)
    figure, axes = plt.subplots(1, frames, figsize=(3.2 * frames, 3.2 * height / width + 0.6), squeeze=False)
    for axis, f in zip(axes[0], shown, strict=True):
        pixels = project(K, points[f])
        colours = [LINK_COLOURS[int(k) % len(LINK_COLOURS)] if k >= 0 else "k" for k in labels[f]]
        axis.scatter(pixels[:, 0], pixels[:, 1], s=2, c=colours, linewidths=0)
        length = 0.25 * float(np.ptp(points[0], axis=0).max())
        for number, joint in enumerate(joints, start=1):
            draw_axis(axis, K, joint, number, length)
            colour = LINK_COLOURS[number % len(LINK_COLOURS)]
            state = joint["states"][f]
            unit = "°" if joint["type"] == "revolute" else " cm"
            value = np.degrees(state) if joint["type"] == "revolute" else 100 * state
            axis.text(
                4,
                12 + 14 * number,
                f"{number} {joint['type'][:3]} {value:5.1f}{unit}",
                color=colour,
                fontsize=7,
            )
        axis.set_xlim(0, width)
        axis.set_ylim(height, 0)
        axis.set_aspect("equal")
        axis.set_xticks([])
        axis.set_yticks([])
        axis.set_title(f"frame {f}", fontsize=8)
    figure.suptitle(
        f"{row['category']} · {row['sample_id']} ({row['source']}): {len(joints)} joint(s), "
        "true axes (frame 0) numbered in manipulation order",
        fontsize=9,
    )
    figure.tight_layout()
    with atomic_path(path) as temporary:
        figure.savefig(temporary, format="png", dpi=110)
    plt.close(figure)
