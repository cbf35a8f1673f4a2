from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pipeline.evaluation.readme_section import paired_section
from pipeline.evaluation.results import paired_table
from pipeline.oksm import JointType
from pipeline.scoring import paired_summary
from pipeline.scoring.comparison import JointComparison, SampleComparison


def _sample(category: str, direction: float, position: float = 1.0, slots: int = 1) -> SampleComparison:
    joints = tuple(
        JointComparison(slot, JointType.REVOLUTE, True, direction * slot, position, 0.0)
        for slot in range(1, slots + 1)
    )
    return SampleComparison(category, slots, slots, True, joints)


def test_paired_differences_follow_the_samples_not_the_means() -> None:
    # On doors the first model is closer on 19 of 20 samples, but one 60-degree miss makes its
    # mean the worse one: the signed-rank test still calls it the better model, the mean does not.
    first = {f"door-{i}": _sample("door", 0.5) for i in range(19)} | {"door-19": _sample("door", 60.0)}
    second = {f"door-{i}": _sample("door", 2.0 + 0.1 * i) for i in range(20)}
    # On lids the two models are the same sample by sample.
    first |= {f"lid-{i}": _sample("lid", 1.0 + i) for i in range(5)}
    second |= {f"lid-{i}": _sample("lid", 1.0 + i) for i in range(5)}
    summary = paired_summary(first, second)
    doors = summary["per_category"]["door"]["direction_deg"]
    assert summary["per_category"]["door"]["samples"] == 20
    assert doors["mean_difference"]["mean"] > 0  # the outlier wins the mean
    assert doors["first_closer"] == pytest.approx(0.95) and doors["second_closer"] == pytest.approx(0.05)
    assert doors["wilcoxon_p"] < 0.05
    lids = summary["per_category"]["lid"]["direction_deg"]
    assert lids["mean_difference"]["mean"] == 0.0 and lids["wilcoxon_p"] is None
    assert lids["first_closer"] == 0.0 and lids["second_closer"] == 0.0
    assert summary["overall"]["samples"] == 25 and summary["unpaired"] == 0
    expected = np.mean([0.5 - (2.0 + 0.1 * i) for i in range(19)] + [60.0 - 3.9] + [0.0] * 5)
    assert summary["overall"]["direction_deg"]["mean_difference"]["mean"] == pytest.approx(expected)


def test_only_samples_both_models_hold_with_an_axis_one_are_paired() -> None:
    first = {"a": _sample("box", 1.0, slots=2), "b": _sample("box", 2.0), "c": _sample("box", 3.0)}
    no_joint = SampleComparison("box", 1, 0, False, ())
    second = {"a": _sample("box", 4.0), "b": no_joint, "d": _sample("box", 1.0)}
    summary = paired_summary(first, second)
    assert summary["overall"]["samples"] == 1  # a: b has no axis 1 in the second, c and d one model each
    assert summary["unpaired"] == 3
    assert summary["overall"]["direction_deg"]["mean_difference"]["mean"] == pytest.approx(-3.0)
    assert summary["overall"]["position_cm"]["mean_difference"]["mean"] == pytest.approx(0.0)


def test_the_tables_show_the_differences_per_category() -> None:
    first = {f"s{i}": _sample("fridge", 0.1) for i in range(6)}
    second = {f"s{i}": _sample("fridge", 1.0 + i) for i in range(6)}
    paired = {"sim_test": {"gru": paired_summary(first, second)}}
    table = paired_table(paired, "pokenet")
    assert "| fridge | gru | 6 | -3.40 ± " in table and "| 1.00 / 0.00 |" in table
    section = "\n".join(paired_section(paired, "pokenet", "sim_test"))
    assert "| against | fridge |" in section and "| gru | -3.4° · 1.00 · p 0.031 |" in section
    assert paired_section(paired, "pokenet", "held_out") == []  # a set not evaluated: no table


def test_the_picture_shows_every_category_of_the_pairs(tmp_path: Path) -> None:
    from pipeline.evaluation.results import plot_paired
    from pipeline.scoring import paired_errors

    first = {f"s{i}": _sample("fridge" if i % 2 else "box", 0.1 * i) for i in range(12)}
    second = {f"s{i}": _sample("fridge" if i % 2 else "box", 80.0 - i) for i in range(12)}
    by_category, unpaired = paired_errors(first, second)
    assert list(by_category) == ["box", "fridge"] and unpaired == 0
    assert len(by_category["box"]) == 6
    picture = tmp_path / "paired.png"
    plot_paired({"gru": by_category, "screwnet": paired_errors(second, first)[0]}, "pokenet", "t", picture)
    assert picture.stat().st_size > 10_000
