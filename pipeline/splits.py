"""The dataset splits, and a count of samples dealt out to them in given proportions."""

from __future__ import annotations

SPLITS = ("train", "val", "test")


def split_counts(count: int, ratios: dict[str, float]) -> list[str]:
    """``count`` split names in the given proportions (largest remainders get the leftovers)."""
    total = sum(ratios.values())
    exact = {name: count * ratios.get(name, 0.0) / total for name in SPLITS}
    counts = {name: int(value) for name, value in exact.items()}
    for name in sorted(SPLITS, key=lambda n: counts[n] - exact[n])[: count - sum(counts.values())]:
        counts[name] += 1
    return [name for name in SPLITS for _ in range(counts[name])]
