"""One model against another on the same samples: per-sample differences of the axis-1 errors.

Two models' category means can differ by less than one sample's error (a mean over 46 samples
moves by 1.6° when one drawer is 75° off), so which of them "leads" a category says little on
its own. Paired on the samples both models saw, the differences tell more: their mean with a
95 % CI (Student t), the share of samples where the first model is closer, and the Wilcoxon
signed-rank test's p-value (scipy), which a single outlier cannot swing.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy import stats

from pipeline.scoring.comparison import SampleComparison
from pipeline.scoring.summary import mean_ci

#: The errors compared: axis 1's (the first joint in manipulation order), as the paper's goal is.
MEASURES = ("direction_deg", "position_cm")


#: Per category, the (first, second) axis-1 errors of each paired sample (``paired_errors``).
PairedErrors = dict[str, list[tuple[dict[str, float], dict[str, float]]]]


def _axis_one(sample: SampleComparison) -> dict[str, float] | None:
    joint = next((j for j in sample.joints if j.slot == 1), None)
    return None if joint is None else {name: float(getattr(joint, name)) for name in MEASURES}


def _wilcoxon_p(differences: np.ndarray) -> float | None:
    """Two-sided p-value of the signed-rank test; None when every difference is zero or too few."""
    if np.count_nonzero(differences) < 2:
        return None
    return float(stats.wilcoxon(differences, zero_method="wilcox").pvalue)


def _block(pairs: list[tuple[dict[str, float], dict[str, float]]]) -> dict[str, Any]:
    block: dict[str, Any] = {"samples": len(pairs)}
    for name in MEASURES:
        differences = np.array([first[name] - second[name] for first, second in pairs], np.float64)
        block[name] = {
            "mean_difference": mean_ci(differences.tolist()),
            "first_closer": float(np.mean(differences < 0)) if differences.size else None,
            "second_closer": float(np.mean(differences > 0)) if differences.size else None,
            "wilcoxon_p": _wilcoxon_p(differences),
        }
    return block


def paired_errors(
    first: Mapping[str, SampleComparison], second: Mapping[str, SampleComparison]
) -> tuple[PairedErrors, int]:
    """Per category, the (first, second) axis-1 errors of every sample both models hold with an
    axis 1 (each: sample id -> its comparison with the truth), and how many samples are left."""
    by_category: dict[str, list[tuple[dict[str, float], dict[str, float]]]] = defaultdict(list)
    unpaired = len(set(first) ^ set(second))
    for sample_id in sorted(set(first) & set(second)):
        a, b = _axis_one(first[sample_id]), _axis_one(second[sample_id])
        if a is None or b is None:
            unpaired += 1
            continue
        by_category[first[sample_id].category].append((a, b))
    return dict(sorted(by_category.items())), unpaired


def summarize_pairs(by_category: PairedErrors, unpaired: int = 0) -> dict[str, Any]:
    """``overall`` and ``per_category`` blocks giving, per measure, the mean of first - second
    (negative: the first model is closer) with its CI, the share of samples each is closer on,
    and the Wilcoxon p-value; ``unpaired`` counts the samples left out."""
    every = [pair for pairs in by_category.values() for pair in pairs]
    return {
        "overall": _block(every),
        "per_category": {name: _block(pairs) for name, pairs in by_category.items()},
        "unpaired": unpaired,
    }


def paired_summary(
    first: Mapping[str, SampleComparison], second: Mapping[str, SampleComparison]
) -> dict[str, Any]:
    """``first`` against ``second``: ``summarize_pairs`` of their ``paired_errors``."""
    return summarize_pairs(*paired_errors(first, second))
