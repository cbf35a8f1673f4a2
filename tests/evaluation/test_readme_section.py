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
