"""The README's results section, from the metrics files: written by the ``readme`` stage
between two markers, so that the numbers a reader sees are the last run's, not typed."""

from __future__ import annotations

import re
from typing import Any

START, END = "<!-- results:start -->", "<!-- results:end -->"


def _pair(summary: dict[str, Any] | None) -> str:
    if not summary:
        return "-"
    overall = summary["overall"]
    direction = overall["direction_deg"]["axis_1"]["mean"]
    position = overall["position_cm"]["axis_1"]["mean"]
    if direction is None:
        return "-"
    return f"{direction:.1f}° / {position:.1f} cm (n={overall['samples']})"


def results_section(
    evaluated: dict[str, dict[str, Any]], planned: dict[str, Any] | None, sets: list[str], picture: str
) -> str:
    """Markdown: axis-1 errors per model and test set, planning success per category, a picture."""
    lines = [
        "Axis-1 direction / position errors, means over each test set (`reports/results.md` has "
        "every category and axis with 95 % CIs):",
        "",
        "| model | " + " | ".join(sets) + " |",
        "|---|" + "---|" * len(sets),
    ]
    for model, by_set in evaluated.items():
        lines.append(f"| {model} | " + " | ".join(_pair(by_set.get(name)) for name in sets) + " |")
    if planned:
        categories = sorted(planned["true"]["success_by_category"])
        lines += [
            "",
            "Planning (`metrics/plan.json`, `reports/plan.md`): share of objects the Sawyer opened "
            "(every joint to ≥ 90 % of its target, the hand within the deviation threshold):",
            "",
            "| OKSM | overall | " + " | ".join(categories) + " |",
            "|---|---|" + "---|" * len(categories),
        ]
        for name in ("predicted", "true"):
            block = planned[name]
            cells = [f"{block['success_by_category'].get(c, float('nan')):.2f}" for c in categories]
            lines.append(
                f"| {name} | {block['success']:.2f} of {block['objects']} | " + " | ".join(cells) + " |"
            )
    lines += ["", f"![A test sample: true axes solid, Pokenet's dashed, numbered by order]({picture})"]
    return "\n".join(lines)


def replace_section(readme: str, section: str) -> str:
    """``readme`` with the text between the markers replaced by ``section``."""
    pattern = re.compile(re.escape(START) + ".*?" + re.escape(END), re.DOTALL)
    if not pattern.search(readme):
        raise ValueError(f"README has no {START} ... {END} markers")
    return pattern.sub(lambda _: f"{START}\n{section}\n{END}", readme)
