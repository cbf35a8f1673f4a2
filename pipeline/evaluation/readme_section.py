"""The README's results section, from the metrics files: written by the ``readme`` stage
between two markers, so that the numbers a reader sees are the last run's, not typed."""

from __future__ import annotations

import re
from typing import Any

START, END = "<!-- results:start -->", "<!-- results:end -->"


def _degrees(value: float, sign: bool = False) -> str:
    """Degrees to 0.1° from 1° up, else to two significant digits down to 0.0001° (0.27°,
    0.040°, 0.0012°): errors and differences of a tenth of a degree and less, which models on
    the frame's floor show, would otherwise all read 0.0°."""
    size = abs(value)
    digits = 1 if size >= 1.0 else 2 if size >= 0.1 else 3 if size >= 0.01 else 4
    return f"{value:+.{digits}f}°" if sign else f"{value:.{digits}f}°"


def _half_ci(measure: dict[str, Any]) -> float | None:
    low, high = measure.get("ci95_low"), measure.get("ci95_high")
    return None if low is None or high is None else (high - low) / 2


def _pair(summary: dict[str, Any] | None) -> str:
    """Axis-1 direction ± half its 95 % CI / position, and n, of one model on one set."""
    if not summary:
        return "-"
    overall = summary["overall"]
    direction = overall["direction_deg"]["axis_1"]
    position = overall["position_cm"]["axis_1"]["mean"]
    if direction["mean"] is None:
        return "-"
    half = _half_ci(direction)
    spread = "" if half is None else f" ± {_degrees(half)}"
    return f"{_degrees(direction['mean'])}{spread} / {position:.1f} cm (n={overall['samples']})"


def _lead(measure: dict[str, Any]) -> str:
    difference, p = measure["mean_difference"]["mean"], measure["wilcoxon_p"]
    if difference is None:
        return "-"
    closer, p_value = f"{measure['first_closer']:.2f}", "-" if p is None else f"{p:.2g}"
    return f"{_degrees(difference, sign=True)} · {closer} · p {p_value}"


def paired_section(paired: dict[str, Any], featured: str, set_name: str) -> list[str]:
    """Markdown lines: ``featured`` against each other model on ``set_name``, per category
    (none when the set was not evaluated or had no other model)."""
    by_other = paired.get(set_name, {})
    if not by_other:
        return []
    categories = sorted({c for summary in by_other.values() for c in summary["per_category"]})
    lines = [
        f"Sample by sample, `{featured}` against each model on {set_name} "
        f"(`metrics/evaluate/paired_{featured}.json`), per category: the mean of its axis-1 "
        f"direction error minus the other's (negative: `{featured}` is closer) · the share of "
        "samples where it is closer · the Wilcoxon signed-rank p-value:",
        "",
        "| against | " + " | ".join(categories) + " |",
        "|---|" + "---|" * len(categories),
    ]
    for other, summary in by_other.items():
        cells = [
            _lead(summary["per_category"][c]["direction_deg"]) if c in summary["per_category"] else "-"
            for c in categories
        ]
        lines.append(f"| {other} | " + " | ".join(cells) + " |")
    return lines


#: The planning table's rows: the plan's key in ``metrics/plan.json`` and its label.
PLAN_ROWS = (
    ("predicted", "predicted, open loop"),
    ("adaptive", "predicted, closed loop"),
    ("straight", "straight pulls, closed loop"),
    ("true", "true, open loop"),
)


def _planning_table(source: str, by_plan: dict[str, Any]) -> list[str]:
    categories = sorted(by_plan["true"]["success_by_category"])
    lines = [
        "",
        f"| {source} objects | overall | share of true | " + " | ".join(categories) + " |",
        "|---|---|---|" + "---|" * len(categories),
    ]
    for name, label in PLAN_ROWS:
        if name not in by_plan:
            continue
        block = by_plan[name]
        ratio = by_plan.get("success_ratio" if name == "predicted" else f"{name}_ratio")
        share = "" if name == "true" else "-" if ratio is None else f"{ratio:.2f}"
        cells = [f"{block['success_by_category'].get(c, float('nan')):.2f}" for c in categories]
        interval = block.get("success_ci95")
        span = f" ({interval[0]:.2f}-{interval[1]:.2f})" if interval else ""
        lines.append(
            f"| {label} | {block['success']:.2f}{span} of {block['objects']} | {share} | "
            + " | ".join(cells)
            + " |"
        )
    lines += _by_set_line(by_plan.get("by_set", {}))
    versus = by_plan.get("paired", {}).get("adaptive_vs_straight")
    if versus:
        lines += [
            "",
            f"Object by object, the predicted axes closed loop against straight pulls: only the "
            f"first opened {versus['only_first']}, only the second {versus['only_second']} "
            f"(exact McNemar p {versus['p']:.2g}, n {versus['n']}).",
        ]
    return lines


def _by_set_line(by_set: dict[str, Any]) -> list[str]:
    """A Markdown line: per test set of ``by_set`` (``metrics/plan.json``), each plan's success
    and the predicted ones' shares of the true OKSM's."""
    parts = []
    for name, by_plan in by_set.items():
        cells = []
        for plan, label in PLAN_ROWS:
            ratio = by_plan.get("success_ratio" if plan == "predicted" else f"{plan}_ratio")
            share = "" if plan == "true" or ratio is None else f" ({ratio:.2f} of true)"
            cells.append(f"{label} {by_plan[plan]['success']:.2f}{share}")
        parts.append(f"{name} ({by_plan['true']['objects']} objects): " + ", ".join(cells))
    return ["", "By test set: " + "; ".join(parts) + "."] if parts else []


def front_line(fronts: dict[str, Any], sets: list[str]) -> list[str]:
    """Markdown lines: per set of ``sets`` in ``fronts`` (``metrics/evaluate/front.json``), how
    many estimated fronts are off, a quarter and a half turn among them."""
    parts = []
    for name in sets:
        overall = fronts.get(name, {}).get("overall")
        if overall:
            off = round(overall["off_share"]["mean"] * overall["samples"])
            parts.append(
                f"{name} {off} of {overall['samples']} ({overall['quarter_turns']} a quarter turn, "
                f"{overall['half_turns']} a half)"
            )
    if not parts:
        return []
    return [
        "",
        "The object frame's front, estimated from the clouds, against the face the operated doors "
        "and drawers are on (`metrics/evaluate/front.json`; lids have none): off by more than 20° "
        "on " + "; ".join(parts) + ".",
    ]


def results_section(
    evaluated: dict[str, dict[str, Any]],
    planned: dict[str, Any] | None,
    sets: list[str],
    picture: str,
    paired: tuple[dict[str, Any], str, str] | None = None,
    fronts: dict[str, Any] | None = None,
) -> str:
    """Markdown: axis-1 errors per model and test set, with ``paired`` (the paired metrics, the
    featured model, the set) the featured model against each other per category, how far the
    estimated fronts are (``fronts``), planning success per category, and a picture."""
    lines = [
        "Axis-1 direction (mean ± half its 95 % CI) / position errors over each test set, n samples "
        "(`reports/results.md` has every category and axis):",
        "",
        "| model | " + " | ".join(sets) + " |",
        "|---|" + "---|" * len(sets),
    ]
    for model, by_set in evaluated.items():
        lines.append(f"| {model} | " + " | ".join(_pair(by_set.get(name)) for name in sets) + " |")
    section = paired_section(*paired) if paired else []
    if section:
        lines += ["", *section]
    lines += front_line(fronts or {}, sets)
    if planned:
        lines += [
            "",
            "Planning (`metrics/plan.json`, `reports/plan.md`): share of objects the Sawyer opened "
            "(every joint to ≥ 90 % of its target, the hand within the deviation threshold): the "
            "predicted OKSM followed open loop and closed loop (the path ahead refitted to where the "
            "held handle goes), straight pulls closed loop (the prediction's joint count, order and "
            "openings but none of its axes: the control), and the true OKSM; success with its Wilson "
            "95 % interval:",
        ]
        for source, by_plan in planned.items():
            lines += _planning_table(source, by_plan)
    lines += ["", f"![A test sample: true axes solid, Pokenet's dashed, numbered by order]({picture})"]
    return "\n".join(lines)


def replace_section(readme: str, section: str) -> str:
    """``readme`` with the text between the markers replaced by ``section``."""
    pattern = re.compile(re.escape(START) + ".*?" + re.escape(END), re.DOTALL)
    if not pattern.search(readme):
        raise ValueError(f"README has no {START} ... {END} markers")
    return pattern.sub(lambda _: f"{START}\n{section}\n{END}", readme)
