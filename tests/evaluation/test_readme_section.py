"""The README's results section, written from the metrics by the readme stage."""

from __future__ import annotations

import math
from typing import Any

import pytest

from pipeline.evaluation.front_error import front_error, summarize_fronts
from pipeline.evaluation.readme_section import END, START, paired_section, replace_section, results_section


def _set(direction: float, position: float, samples: int, half: float | None = None) -> dict[str, Any]:
    spread = {} if half is None else {"ci95_low": direction - half, "ci95_high": direction + half}
    return {
        "overall": {
            "samples": samples,
            "direction_deg": {"axis_1": {"mean": direction, **spread}},
            "position_cm": {"axis_1": {"mean": position}},
        }
    }


def test_each_model_gets_a_row_with_errors_small_enough_to_tell_apart() -> None:
    evaluated = {
        "pokenet": {"sim_test": _set(0.265, 4.04, 276), "held_out": _set(17.13, 18.3, 24, half=3.04)},
        "frame_axes": {"sim_test": _set(0.0398, 0.0, 276)},
    }
    section = results_section(evaluated, None, ["sim_test", "held_out"], "reports/sample.png")
    rows = {line.split(" | ")[0]: line for line in section.splitlines() if line.startswith("| ")}
    assert rows["| pokenet"] == "| pokenet | 0.27° / 4.0 cm (n=276) | 17.1° ± 3.0° / 18.3 cm (n=24) |"
    # A floor of 0.04° must not read 0.0°, and a set the reference was not scored on is "-".
    assert rows["| frame_axes"] == "| frame_axes | 0.040° / 0.0 cm (n=276) | - |"
    assert "](reports/sample.png)" in section


def test_the_section_replaces_only_what_lies_between_the_markers() -> None:
    readme = f"# Title\n\nbefore\n{START}\nold numbers\n{END}\nafter\n"
    replaced = replace_section(readme, "new numbers")
    assert replaced == f"# Title\n\nbefore\n{START}\nnew numbers\n{END}\nafter\n"
    with pytest.raises(ValueError, match="markers"):
        replace_section("# A README without the markers\n", "new numbers")


def _difference(mean: float, closer: float, p: float) -> dict[str, Any]:
    return {"mean_difference": {"mean": mean}, "first_closer": closer, "wilcoxon_p": p}


def test_the_paired_row_shows_differences_at_the_floor_with_their_sign() -> None:
    paired = {
        "sim_test": {
            "gru": {
                "per_category": {
                    "box": {"direction_deg": _difference(0.0012, 0.35, 0.014)},
                    "drawer": {"direction_deg": _difference(-6.06, 0.74, 9.7e-05)},
                }
            }
        }
    }
    lines = paired_section(paired, "pokenet", "sim_test")
    assert lines[-1] == "| gru | +0.0012° · 0.35 · p 0.014 | -6.1° · 0.74 · p 9.7e-05 |"
    assert paired_section(paired, "pokenet", "held_out") == []


def test_the_fronts_line_counts_the_fronts_off_per_set() -> None:
    errors = [front_error(f"t{off}", "table", math.radians(off), [0.0]) for off in (1.0, 90.0, 179.0)]
    fronts = {"partnet_unseen": summarize_fronts(e for e in errors if e is not None)}
    section = results_section({}, None, ["partnet_test", "partnet_unseen"], "p.png", fronts=fronts)
    assert "on partnet_unseen 2 of 3 (1 a quarter turn, 1 a half)." in section
    assert "partnet_test" not in section.split("front.json")[1]
    assert "front.json" not in results_section({}, None, ["partnet_test"], "p.png")


def _plans(successes: dict[str, float], objects: int) -> dict[str, Any]:
    """A ``metrics/plan.json`` block of each plan's ``successes``, ratios to the true plan's."""
    block: dict[str, Any] = {
        name: {"objects": objects, "success": value, "success_by_category": {"table": value}}
        for name, value in successes.items()
    }
    for name in ("predicted", "adaptive", "straight"):
        block["success_ratio" if name == "predicted" else f"{name}_ratio"] = (
            successes[name] / successes["true"]
        )
    return block


def test_the_planning_table_of_a_source_says_how_each_test_set_fared() -> None:
    seen = _plans({"predicted": 0.25, "adaptive": 0.75, "straight": 0.5, "true": 1.0}, 4)
    unseen = _plans({"predicted": 0.0, "adaptive": 0.5, "straight": 0.5, "true": 1.0}, 2)
    partnet = {**_plans({"predicted": 1 / 6, "adaptive": 2 / 3, "straight": 0.5, "true": 1.0}, 6)}
    partnet["by_set"] = {"partnet_test": seen, "partnet_unseen": unseen}
    section = results_section({}, {"partnet": partnet}, ["partnet_test"], "p.png")
    line = next(line for line in section.splitlines() if line.startswith("By test set: "))
    assert (
        "partnet_test (4 objects): predicted, open loop 0.25 (0.25 of true), "
        "predicted, closed loop 0.75 (0.75 of true)" in line
    )
    assert "partnet_unseen (2 objects): predicted, open loop 0.00 (0.00 of true)" in line
    assert line.endswith("true, open loop 1.00.")
    no_sets = results_section(
        {}, {"partnet": {k: v for k, v in partnet.items() if k != "by_set"}}, [], "p.png"
    )
    assert "By test set" not in no_sets
