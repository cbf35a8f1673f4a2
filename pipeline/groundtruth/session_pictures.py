"""A picture of a session's ground truth: what camera 1 saw, with the triangulated markers and
the fitted axes drawn on it, each joint's state over the recording with its onset, and the
parts left out as uncertain (in the title, with why)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

from pipeline.clouds.drawing import LINK_COLOURS, draw_axis
from pipeline.clouds.pinhole import project
from pipeline.io import atomic_path


def plot_session(
    images: tuple[NDArray[np.uint8], NDArray[np.uint8]],
    K: NDArray[np.float64],
    result: dict[str, Any],
    path: str | Path,
) -> None:
    """Camera 1's first and last frames with markers and axes, and the joint states over time."""
    joints = result["oksm"]["joints"]
    figure, axes = plt.subplots(1, 3, figsize=(15, 3.9), gridspec_kw={"width_ratios": [1.33, 1.33, 1.2]})
    for axis, image, index in ((axes[0], images[0], 0), (axes[1], images[1], len(result["corners"]) - 1)):
        axis.imshow(image)
        for corners in result["corners"][index].values():
            pixels = project(K, np.asarray(corners))
            axis.plot(*np.vstack([pixels, pixels[:1]]).T, "-", color="yellow", linewidth=1)
        for number, joint in enumerate(joints, start=1):
            draw_axis(axis, K, joint, number, length=0.25, width=2.5)
        axis.set_title(f"camera 1, frame {index}: markers and fitted axes", fontsize=9)
        axis.set_axis_off()
    plot = axes[2]
    for number, joint in enumerate(joints, start=1):
        states = np.asarray(joint["states"])
        revolute = joint["type"] == "revolute"
        plot.plot(
            np.degrees(states) if revolute else 100 * states,
            color=LINK_COLOURS[number % len(LINK_COLOURS)],
            label=f"{number} {joint['link']} ({'deg' if revolute else 'cm'})",
        )
    for part in result["parts"]:
        if part["onset"] is not None:
            plot.axvline(part["onset"], color="0.7", linestyle=":", linewidth=1)
    plot.set_xlabel("frame")
    plot.set_title("states (dotted: motion onset, which sets the order)", fontsize=9)
    if joints:
        plot.legend(fontsize=8)
    uncertain = "".join(f"\nuncertain, left out: {part} ({why})" for part, why in result["uncertain"].items())
    figure.suptitle(
        f"{result['session']}: extrinsics from {result['extrinsics']['source']}, "
        f"{result['markers_per_frame']:.1f} markers triangulated a frame{uncertain}",
        fontsize=10,
        color="firebrick" if uncertain else "black",
    )
    figure.tight_layout()
    with atomic_path(path) as temporary:
        figure.savefig(temporary, format="png", dpi=100)
    plt.close(figure)
