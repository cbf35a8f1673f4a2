from __future__ import annotations

import json
import subprocess
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pipeline.oksm import OKSM
from pipeline.scoring import (
    compare,
    direction_error_deg,
    mean_ci,
    position_error_cm,
    proportion_ci,
    state_error,
    summarize,
    write_metrics,
)
from pipeline.scoring.summary import paired_successes
from tests.conftest import make_joint, make_oksm


def test_direction_error_is_sign_invariant() -> None:
    true = make_joint(direction=[0.0, 0.0, 1.0])
    flipped = make_joint(direction=[0.0, 0.0, -1.0])
    tilted = make_joint(direction=[np.sin(np.radians(10)), 0.0, np.cos(np.radians(10))])
    assert direction_error_deg(flipped, true) == pytest.approx(0.0, abs=1e-6)
    assert direction_error_deg(tilted, true) == pytest.approx(10.0)
    assert direction_error_deg(make_joint(direction=[1.0, 0, 0]), true) == pytest.approx(90.0)


def test_position_error_is_point_to_line_in_cm() -> None:
    true = make_joint(position=[0.2, -0.1, 1.5], direction=[0.0, 0.0, 1.0])
    # Same line, other point on it: no error. Shifted 3 cm sideways: 3 cm.
    along = make_joint(position=[0.2, -0.1, 0.7], direction=[0.0, 0.0, 1.0])
    shifted = make_joint(position=[0.23, -0.1, 0.0], direction=[0.0, 0.0, 1.0])
    assert position_error_cm(along, true) == pytest.approx(0.0, abs=1e-9)
    assert position_error_cm(shifted, true) == pytest.approx(3.0)


def test_state_error_units_and_sign() -> None:
    true = make_joint("revolute", states=np.linspace(0, 1.0, 12), limits=(0, 1))
    off = make_joint("revolute", states=np.linspace(0, 1.0, 12) + np.radians(2), limits=(0, 1.1))
    flipped = make_joint("revolute", direction=[0, 0, -1.0], states=-np.linspace(0, 1.0, 12), limits=(-1, 0))
    assert state_error(off, true) == pytest.approx(2.0)
    assert state_error(flipped, true) == pytest.approx(0.0, abs=1e-9)
    slide = make_joint("prismatic", states=np.linspace(0, 0.3, 12), limits=(0, 0.3))
    slide_off = make_joint("prismatic", states=np.linspace(0, 0.3, 12) + 0.01, limits=(0, 0.31))
    assert state_error(slide_off, slide) == pytest.approx(1.0)


def test_order_accuracy_uses_assignment() -> None:
    true = make_oksm(kinds=("revolute", "prismatic"))
    swapped = OKSM(true.object_id, true.category, "prediction", true.frames, true.joints[::-1])
    right = compare(true, true)
    wrong = compare(swapped, true)
    assert right.order_correct and right.dof_correct
    assert not wrong.order_correct and wrong.dof_correct
    # Hungarian pairing finds the true partners whatever the order: zero errors.
    matched = compare(swapped, true, pairing="hungarian")
    assert [j.direction_deg for j in matched.joints] == pytest.approx([0.0, 0.0], abs=1e-6)
    assert [j.slot for j in matched.joints] == [1, 2]
    # Slot pairing compares a prismatic with a revolute: type wrong, state error undefined.
    assert [j.type_correct for j in wrong.joints] == [False, False]
    assert wrong.joints[0].state_error is None


def test_joints_the_geometry_cannot_tell_apart_are_paired_by_their_timing() -> None:
    """Two stacked doors on one hinge line, the lower opened first: a prediction of both on
    that line (a little off it, the first more) is in order when its first joint moves first."""
    lower = make_joint(
        position=np.array([0.2, -0.1, 0.4]), states=np.r_[np.linspace(0, 1.2, 6), np.full(6, 1.2)]
    )
    upper = make_joint(position=np.array([0.2, -0.1, 1.4]), states=np.r_[np.zeros(6), np.linspace(0, 1.2, 6)])
    true = OKSM("fridge-2", "fridge", "procedural", 12, (lower, upper))
    first = make_joint(position=np.array([0.23, -0.1, 0.5]), states=lower.states)
    second = make_joint(position=np.array([0.21, -0.1, 1.2]), states=upper.states)
    in_order = OKSM("fridge-2", "fridge", "prediction", 12, (first, second))
    assert compare(in_order, true).order_correct  # each row of the geometric costs is one value
    swapped = OKSM("fridge-2", "fridge", "prediction", 12, (second, first))
    assert not compare(swapped, true).order_correct
    timed_wrong = OKSM(
        "fridge-2",
        "fridge",
        "prediction",
        12,
        (replace(first, states=upper.states), replace(second, states=lower.states)),
    )
    assert not compare(timed_wrong, true).order_correct  # the right lines, opened in the other order


def test_mean_ci_matches_t_interval() -> None:
    values = [1.0, 2.0, 3.0, 4.0]
    ci = mean_ci(values)
    # mean 2.5, sem = 1.29099/2, t(0.975, 3) = 3.18245
    half = 3.182446305284263 * np.std(values, ddof=1) / 2
    assert ci["mean"] == pytest.approx(2.5)
    assert ci["ci95_low"] == pytest.approx(2.5 - half)
    assert ci["ci95_high"] == pytest.approx(2.5 + half)
    assert mean_ci([])["mean"] is None
    assert mean_ci([5.0, 5.0])["ci95_low"] == 5.0


def test_proportion_ci_is_wilson() -> None:
    ci = proportion_ci([True] * 9 + [False])
    assert ci["mean"] == pytest.approx(0.9)
    assert ci["ci95_low"] == pytest.approx(0.5958, abs=1e-3)
    assert ci["ci95_high"] == pytest.approx(0.9821, abs=1e-3)


def test_paired_successes_is_an_exact_mcnemar_test() -> None:
    """Only discordant trials count: 8 to 0 gives p = 2 / 2**8; ties and none give p 1."""
    first = [True] * 8 + [True, False] * 3
    second = [False] * 8 + [True, False] * 3
    found = paired_successes(first, second)
    assert (found["n"], found["only_first"], found["only_second"]) == (14, 8, 0)
    assert found["p"] == pytest.approx(2 / 2**8)
    assert paired_successes([True, False], [False, True])["p"] == pytest.approx(1.0)
    assert paired_successes([True], [True])["p"] == 1.0
    with pytest.raises(ValueError, match="1 and 2 trials"):
        paired_successes([True], [True, False])


def test_summary_groups_by_category_and_slot(tmp_path: Path) -> None:
    true_fridge = make_oksm(kinds=("revolute", "prismatic"), category="fridge")
    true_drawer = make_oksm(kinds=("prismatic",), category="drawer")
    tilt = np.radians(5)
    bent = make_joint("revolute", direction=[np.sin(tilt), 0.0, np.cos(tilt)])
    predicted_fridge = OKSM("obj-1", "fridge", "prediction", 12, (bent, true_fridge.joints[1]))
    samples = [compare(predicted_fridge, true_fridge), compare(true_drawer, true_drawer)]
    metrics = summarize(samples)
    fridge = metrics["per_category"]["fridge"]
    assert fridge["direction_deg"]["axis_1"]["mean"] == pytest.approx(5.0)
    assert fridge["direction_deg"]["axis_2"]["mean"] == pytest.approx(0.0, abs=1e-6)
    assert fridge["direction_deg"]["axis_3"]["n"] == 0
    assert metrics["overall"]["samples"] == 2
    assert metrics["overall"]["dof_accuracy"]["mean"] == 1.0
    path = tmp_path / "metrics.json"
    write_metrics(metrics, path)
    assert json.loads(path.read_text()) == metrics


def test_dvc_metrics_show_reads_the_file(tmp_path: Path) -> None:
    samples = [compare(make_oksm(), make_oksm())]
    subprocess.run(["git", "init", "-q"], cwd=tmp_path, check=True)
    subprocess.run(["dvc", "init", "-q"], cwd=tmp_path, check=True)
    write_metrics(summarize(samples), tmp_path / "metrics.json")
    (tmp_path / "dvc.yaml").write_text("metrics:\n  - metrics.json\n")
    shown = subprocess.run(
        ["dvc", "metrics", "show", "--json"],
        cwd=tmp_path,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    data = json.loads(shown)
    values = next(iter(data.values()))["data"]["metrics.json"]["data"]
    assert values["overall"]["dof_accuracy"]["mean"] == 1.0
