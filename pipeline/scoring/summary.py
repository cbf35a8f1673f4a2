"""Means with 95% confidence intervals, per category and per axis slot, as a DVC metrics file."""

from __future__ import annotations

import json
import math
from collections import defaultdict
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from pipeline.io import atomic_write_text
from pipeline.oksm import JointType
from pipeline.scoring.comparison import SampleComparison

#: Axis slots reported separately, as in the paper's tables.
AXIS_SLOTS = (1, 2, 3)


def mean_ci(values: Sequence[float], level: float = 0.95) -> dict[str, float | int | None]:
    """Mean with a Student-t confidence interval; None where there are too few values."""
    data = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=np.float64)
    n = int(data.size)
    if n == 0:
        return {"mean": None, "ci95_low": None, "ci95_high": None, "n": 0}
    mean = float(data.mean())
    if n == 1:
        return {"mean": mean, "ci95_low": None, "ci95_high": None, "n": 1}
    sem = float(stats.sem(data))
    if sem == 0.0:  # all values equal: a zero-width interval
        return {"mean": mean, "ci95_low": mean, "ci95_high": mean, "n": n}
    low, high = stats.t.interval(level, n - 1, loc=mean, scale=sem)
    return {"mean": mean, "ci95_low": float(low), "ci95_high": float(high), "n": n}


def proportion_ci(flags: Sequence[bool], level: float = 0.95) -> dict[str, float | int | None]:
    """Share of True with a Wilson score interval (scipy's ``binomtest``)."""
    n = len(flags)
    if n == 0:
        return {"mean": None, "ci95_low": None, "ci95_high": None, "n": 0}
    successes = int(sum(bool(f) for f in flags))
    interval = stats.binomtest(successes, n).proportion_ci(confidence_level=level, method="wilson")
    return {
        "mean": successes / n,
        "ci95_low": float(interval.low),
        "ci95_high": float(interval.high),
        "n": n,
    }


def paired_successes(first: Sequence[bool], second: Sequence[bool]) -> dict[str, float | int]:
    """Exact McNemar test of two success records of the same trials: how often only the first
    succeeded, only the second, and the two-sided binomial p of that split (1 with none)."""
    if len(first) != len(second):
        raise ValueError(f"paired records of {len(first)} and {len(second)} trials")
    only_first = sum(bool(a) and not bool(b) for a, b in zip(first, second, strict=True))
    only_second = sum(bool(b) and not bool(a) for a, b in zip(first, second, strict=True))
    discordant = only_first + only_second
    p = float(stats.binomtest(only_first, discordant).pvalue) if discordant else 1.0
    return {"n": len(first), "only_first": only_first, "only_second": only_second, "p": p}


def _block(samples: Sequence[SampleComparison]) -> dict[str, Any]:
    joints = [j for s in samples for j in s.joints]
    block: dict[str, Any] = {"samples": len(samples)}
    for name in ("direction_deg", "position_cm"):
        block[name] = {"all": mean_ci([getattr(j, name) for j in joints])}
        for slot in AXIS_SLOTS:
            block[name][f"axis_{slot}"] = mean_ci([getattr(j, name) for j in joints if j.slot == slot])
    block["state_error"] = {
        "revolute_deg": mean_ci([j.state_error for j in joints if j.true_type is JointType.REVOLUTE]),  # type: ignore[misc]
        "prismatic_cm": mean_ci([j.state_error for j in joints if j.true_type is JointType.PRISMATIC]),  # type: ignore[misc]
    }
    block["dof_accuracy"] = proportion_ci([s.dof_correct for s in samples])
    block["type_accuracy"] = proportion_ci([j.type_correct for j in joints])
    block["order_accuracy"] = proportion_ci([s.order_correct for s in samples])
    return block


def summarize(samples: Iterable[SampleComparison]) -> dict[str, Any]:
    """The metrics tree: ``overall`` and ``per_category`` blocks of the same shape."""
    samples = list(samples)
    by_category: dict[str, list[SampleComparison]] = defaultdict(list)
    for sample in samples:
        by_category[sample.category].append(sample)
    return {
        "overall": _block(samples),
        "per_category": {name: _block(group) for name, group in sorted(by_category.items())},
    }


def write_metrics(metrics: dict[str, Any], path: str | Path) -> None:
    """Write a metrics tree as JSON (what ``dvc metrics show`` reads), atomically."""
    atomic_write_text(path, json.dumps(metrics, indent=2) + "\n")
