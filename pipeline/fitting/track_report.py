"""Scoring joint fitting on labelled tracks: confusion, accuracy with CI, and a picture."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pipeline.fitting.result import MODELS, FitConfig, JointFit, ModelName
from pipeline.fitting.select import fit_track
from pipeline.fitting.tracks import read_track
from pipeline.scoring import proportion_ci


@dataclass(frozen=True)
class TrackResult:
    """One labelled track and what the fitting made of it."""

    path: Path
    """The track file."""
    label: ModelName
    """The class its folder names."""
    track: NDArray[np.float64]
    """Points (N, 3) or poses (N, 4, 4)."""
    fit: JointFit
    """All candidate fits."""

    @property
    def correct(self) -> bool:
        """Whether the selected model is the label."""
        return self.fit.model == self.label


def fit_labelled(tracks: Sequence[tuple[Path, ModelName]], config: FitConfig) -> list[TrackResult]:
    """Fit every labelled track."""
    results = []
    for path, label in tracks:
        track = read_track(path)
        results.append(TrackResult(path=path, label=label, track=track, fit=fit_track(track, config)))
    return results


def confusion(results: Sequence[TrackResult]) -> dict[str, dict[str, int]]:
    """Counts of label (rows) against selected model (columns)."""
    counts = Counter((r.label, r.fit.model) for r in results)
    return {
        true: {pred: counts[(true, pred)] for pred in MODELS}
        for true in MODELS
        if any(r.label == true for r in results)
    }


def confusion_text(table: dict[str, dict[str, int]]) -> str:
    """The confusion matrix as aligned text."""
    lines = ["true \\ fitted".ljust(14) + "".join(m.rjust(11) for m in MODELS)]
    lines += [true.ljust(14) + "".join(str(row[m]).rjust(11) for m in MODELS) for true, row in table.items()]
    return "\n".join(lines)


def summary(results: Sequence[TrackResult], root: Path) -> dict[str, Any]:
    """Metrics for DVC: accuracy with its Wilson CI overall and per folder, and the confusion."""
    folders: dict[str, list[bool]] = {}
    for r in results:
        folders.setdefault(r.path.parent.relative_to(root).as_posix(), []).append(r.correct)
    return {
        "tracks": len(results),
        "accuracy": proportion_ci([r.correct for r in results]),
        "per_folder_accuracy": {
            name: proportion_ci(flags)["mean"] for name, flags in sorted(folders.items())
        },
        "confusion": confusion(results),
        "wrong": [r.path.relative_to(root).as_posix() for r in results if not r.correct],
    }


def plot(results: Sequence[TrackResult], path: Path, per_class: int = 3) -> None:
    """A PNG of a few tracks per class with the selected model's axis drawn through them."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    chosen: list[TrackResult] = []
    for label in ("revolute", "prismatic"):
        chosen += [r for r in results if r.label == label][:per_class]
    fig = plt.figure(figsize=(4 * len(chosen) / 2, 8))
    for index, r in enumerate(chosen):
        ax = fig.add_subplot(2, max(len(chosen) // 2, 1), index + 1, projection="3d")
        points = r.track[:, :3, 3] if r.track.ndim == 3 else r.track
        ax.plot(*points.T, ".", markersize=2, color="tab:blue", label="track")
        best = r.fit.best
        if best.direction is not None and best.position is not None:
            centre = best.position + ((points.mean(0) - best.position) @ best.direction) * best.direction
            span = 0.6 * float(np.ptp(points, axis=0).max())
            ends = np.stack([centre - span * best.direction, centre + span * best.direction])
            ax.plot(*ends.T, "-", color="tab:red", linewidth=2, label=f"{best.model} axis")
        ax.set_title(f"{r.path.parent.name}/{r.path.name}\nlabel {r.label}, fit {r.fit.model}", fontsize=8)
        ax.legend(fontsize=6)
        centre, half = points.mean(axis=0), 0.6 * float(np.ptp(points, axis=0).max())
        ax.set(
            xlim=(centre[0] - half, centre[0] + half),
            ylim=(centre[1] - half, centre[1] + half),
            zlim=(centre[2] - half, centre[2] + half),
            xlabel="x (m)",
            ylabel="y (m)",
            zlabel="z (m)",
        )
        ax.set_box_aspect((1, 1, 1))  # equal scales: a drawer's track looks as straight as it is
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
