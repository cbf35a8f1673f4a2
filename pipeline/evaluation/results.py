"""The results table (the paper's shape) and the evaluation pictures."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from pipeline.clouds.pinhole import project
from pipeline.evaluation.test_sets import Evaluated
from pipeline.io import atomic_path
from pipeline.oksm import OKSM
from pipeline.scoring.paired import PairedErrors


def _save(figure: Any, title: str, path: str | Path) -> None:
    """Title ``figure``, write it to ``path`` as a PNG (atomically: a whole picture or the old
    one), and close it."""
    figure.suptitle(title)
    figure.tight_layout()
    with atomic_path(path) as temporary:  # makes the folder too
        figure.savefig(temporary, format="png", dpi=110)
    plt.close(figure)


def _cell(block: dict[str, Any] | None, digits: int = 1) -> str:
    if not block or block.get("mean") is None:
        return "-"
    low, high = block.get("ci95_low"), block.get("ci95_high")
    half = f" ± {(high - low) / 2:.{digits}f}" if low is not None and high is not None else ""
    return f"{block['mean']:.{digits}f}{half}"


def results_table(metrics: dict[str, dict[str, Any]], sets: list[str]) -> str:
    """Markdown: per test set, one row per (category, model): direction (deg) and position (cm)
    per axis 1-3 with 95 % CIs, state errors, and DoF / type / order accuracy."""
    lines = []
    for name in sets:
        lines += [
            f"### {name}",
            "",
            "| category | model | n | axis 1 dir (°) | axis 1 pos (cm) | axis 2 dir (°) | axis 2 pos (cm) "
            "| axis 3 dir (°) | axis 3 pos (cm) | state (°) | state (cm) | DoF acc | type acc | order acc |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        categories = sorted({c for m in metrics.values() for c in m.get(name, {}).get("per_category", {})})
        for category in ["overall", *categories]:
            for model, by_set in metrics.items():
                summary = by_set.get(name)
                if not summary:
                    continue
                block = summary["overall"] if category == "overall" else summary["per_category"].get(category)
                if not block:
                    continue
                cells = [category, model, str(block["samples"])]
                for axis in (1, 2, 3):
                    cells += [
                        _cell(block["direction_deg"][f"axis_{axis}"]),
                        _cell(block["position_cm"][f"axis_{axis}"]),
                    ]
                cells += [
                    _cell(block["state_error"]["revolute_deg"]),
                    _cell(block["state_error"]["prismatic_cm"]),
                ]
                cells += [_cell(block[k], 2) for k in ("dof_accuracy", "type_accuracy", "order_accuracy")]
                lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def _difference(measure: dict[str, Any]) -> list[str]:
    difference = measure["mean_difference"]
    p = measure["wilcoxon_p"]
    closer = measure["first_closer"]
    return [
        _cell(difference, 2),
        "-" if closer is None else f"{closer:.2f} / {measure['second_closer']:.2f}",
        "-" if p is None else f"{p:.2g}",
    ]


def paired_table(paired: dict[str, dict[str, Any]], featured: str) -> str:
    """Markdown: per test set and category, ``featured`` against each other model on axis 1,
    sample by sample (``pipeline.scoring.paired``): the mean difference of the errors with
    its 95 % CI (negative: ``featured`` is closer), the share of samples each is closer on, and
    the Wilcoxon signed-rank p-value."""
    lines = [
        f"## {featured} against each model, sample by sample",
        "",
        f"Axis 1, {featured}'s error minus the other's on the same samples: the mean ± half its "
        f"95 % CI (negative: {featured} is closer), the share of samples where {featured} / the "
        "other is closer, and the Wilcoxon signed-rank p-value (one outlier cannot swing it).",
        "",
    ]
    for set_name, by_other in paired.items():
        lines += [
            f"### {set_name}",
            "",
            "| category | against | n | Δ dir (°) | closer | p | Δ pos (cm) | closer | p |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        categories = sorted({c for summary in by_other.values() for c in summary["per_category"]})
        for category in ["overall", *categories]:
            for other, summary in by_other.items():
                block = summary["overall"] if category == "overall" else summary["per_category"].get(category)
                if not block or not block["samples"]:
                    continue
                cells = [category, other, str(block["samples"])]
                cells += _difference(block["direction_deg"]) + _difference(block["position_cm"])
                lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def plot_paired(
    paired: dict[str, PairedErrors],
    featured: str,
    title: str,
    path: str | Path,
) -> None:
    """Per category, ``featured``'s axis-1 direction error minus each other model's, one dot a
    sample (``pipeline.evaluation.paired_errors``: other model -> category -> error pairs), on
    a symmetric log scale (differences run from hundredths of a degree to a quarter turn);
    below zero ``featured`` is closer. The bar is the median."""
    categories = sorted({c for by_category in paired.values() for c in by_category})
    figure, axis = plt.subplots(figsize=(12, 4.2))
    width = 0.8 / max(len(paired), 1)
    jitter = np.random.default_rng(0)
    for m, (other, by_category) in enumerate(paired.items()):
        colour = plt.get_cmap("tab10")(m + 1)
        for c, category in enumerate(categories):
            pairs = by_category.get(category, [])
            if not pairs:
                continue
            differences = np.array([a["direction_deg"] - b["direction_deg"] for a, b in pairs])
            spot = c + (m - (len(paired) - 1) / 2) * width
            spread = jitter.uniform(-0.35, 0.35, len(differences)) * width
            axis.scatter(spot + spread, differences, s=6, color=colour, alpha=0.6, linewidths=0)
            axis.plot([spot - 0.4 * width, spot + 0.4 * width], [np.median(differences)] * 2, color="k")
        axis.plot([], [], "o", color=colour, label=f"{featured} - {other}")
    axis.axhline(0.0, color="0.5", linewidth=0.8)
    axis.set_yscale("symlog", linthresh=0.1)
    axis.set_xticks(range(len(categories)), categories, rotation=20)
    axis.set_ylabel("axis-1 direction error difference (°)")
    axis.grid(axis="y", alpha=0.3)
    axis.legend(fontsize=8)
    _save(figure, title, path)


def plot_errors(results: dict[str, list[Evaluated]], title: str, path: str | Path) -> None:
    """Box plots of axis-1 direction and position errors per category, one box per model."""
    categories = sorted({r.category for rs in results.values() for r in rs})
    figure, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    width = 0.8 / max(len(results), 1)
    for m, (model, evaluated) in enumerate(results.items()):
        for a, (name, unit) in enumerate((("direction_deg", "°"), ("position_cm", "cm"))):
            data = [
                [
                    getattr(j, name)
                    for r in evaluated
                    if r.category == c
                    for j in r.comparison.joints
                    if j.slot == 1
                ]
                for c in categories
            ]
            spots = np.arange(len(categories)) + (m - (len(results) - 1) / 2) * width
            boxes = axes[a].boxplot(
                [d if d else [np.nan] for d in data], positions=spots, widths=width * 0.9, patch_artist=True
            )
            colour = plt.get_cmap("tab10")(m)
            for box in boxes["boxes"]:
                box.set_facecolor(colour)
            axes[a].plot([], [], "s", color=colour, label=model)
            axes[a].set_ylabel(f"axis 1 {name.split('_')[0]} error ({unit})")
    for axis in axes:
        axis.set_xticks(range(len(categories)), categories, rotation=20)
        axis.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=8)
    _save(figure, title, path)


def _axes(axis: Any, K: np.ndarray, oksm: OKSM, length: float, style: str, label: str) -> None:
    for number, joint in enumerate(oksm.joints, start=1):
        ends = np.stack(
            [joint.position - length * joint.direction, joint.position + length * joint.direction]
        )
        if (ends[:, 2] <= 0.05).any():
            continue
        line = project(K, ends)
        colour = plt.get_cmap("tab10")(number)
        axis.plot(line[:, 0], line[:, 1], style, color=colour, linewidth=2, label=f"{label} {number}")


def plot_oksm(
    cloud: np.ndarray,
    K: np.ndarray,
    predicted: OKSM,
    label: str,
    title: str,
    path: str | Path,
    true: OKSM | None = None,
) -> None:
    """A sequence's first and last clouds (camera frame) with the ``predicted`` axes (dashed)
    and, when given, the ``true`` ones (solid), numbered by manipulation order."""
    figure, axes = plt.subplots(1, 2, figsize=(9, 4))
    length = 0.3 * float(np.ptp(cloud[0], axis=0).max())
    for axis, frame in zip(axes, (0, len(cloud) - 1), strict=True):
        pixels = project(K, cloud[frame].astype(np.float64))
        axis.scatter(pixels[:, 0], pixels[:, 1], s=1, c="0.4", linewidths=0)
        if true is not None:
            _axes(axis, K, true, length, "-", "true")
        _axes(axis, K, predicted, length, "--", label)
        axis.invert_yaxis()
        axis.set_aspect("equal")
        axis.set_title(f"frame {frame}", fontsize=9)
        axis.axis("off")
    axes[1].legend(fontsize=7, loc="lower right")
    _save(figure, title, path)


def plot_prediction(sample: Evaluated, model: str, path: str | Path) -> None:
    """A sample's first and last clouds with the true (solid) and predicted (dashed) axes."""
    if sample.points is None:
        raise ValueError(f"{sample.sample_id}: its points were not kept (evaluate's keep_points)")
    title = f"{sample.sample_id} ({sample.category}): true axes solid, {model} dashed, numbered by order"
    plot_oksm(sample.points, sample.intrinsics, sample.predicted, model, title, path, sample.true)
