"""DVC stage evaluate: every model on every test set, with the paper's metrics.

Reads params ``evaluate``; for each model (a checkpoint, or a reference: ``analytic``, the
joint fitting on the true segmentation, or ``frame_axes``, the true axes on the object frame's)
and each test set (sim test, held-out categories, PartNet-Mobility, recordings), writes
``metrics/evaluate/<model>.json`` (per set: overall and per category, axis 1-3 direction and
position errors with 95 % CIs, state errors, DoF / type / order accuracy; what ``dvc metrics
diff`` compares), ``metrics/evaluate/paired_<featured>.json`` (the featured model against
each other one, sample by sample: ``pipeline.scoring.paired``), ``metrics/evaluate/front.json``
(per set, how far the estimated fronts are from the true ones: ``evaluation.front_error``),
``reports/results.md``
(the paper's table shape, then the paired differences), and pictures under
``plots/evaluate`` (error distributions, a sample, the paired differences). The pictures are
built in a staging folder and swapped in whole; the report and the metrics are written
last, each atomically, so a killed run leaves the last run's outputs.
"""

from __future__ import annotations

import copy
import logging
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from torch import nn

from pipeline.evaluation.evaluate_params import EvaluateParams
from pipeline.evaluation.front_error import FRONT_COLUMNS, front_errors, summarize_fronts
from pipeline.evaluation.results import paired_table, plot_errors, plot_paired, plot_prediction, results_table
from pipeline.evaluation.test_sets import (
    Evaluated,
    TestSet,
    by_sample,
    default_test_sets,
    evaluate,
    load_predictor,
    set_rows,
)
from pipeline.io import atomic_write_text, staged_folder
from pipeline.scoring import paired_errors, summarize, summarize_pairs, write_metrics
from pipeline.scoring.paired import PairedErrors
from pipeline.shards.info import DatasetInfo
from pipeline.stage import open_stage
from pipeline.workers.processes import process_pool

log = logging.getLogger("evaluate")
#: What the front scores read of a row: ``FRONT_COLUMNS`` and the object's id, for its folder.
FRONT_ROW = (*FRONT_COLUMNS, "object_id")


def _predictors(
    models: dict[str, str], points: int | None, unshrunk: tuple[str, ...]
) -> Iterator[tuple[str, nn.Module | str, int, bool]]:
    """Each model (points null: as many as it was trained on) refined, and after each one
    named in ``unshrunk`` the same weights with the direction shrink and the refinement off
    (``<name>_unshrunk``): what the pulls toward the object frame's axes buy,
    measured on the same samples."""
    for name, source in models.items():
        predictor, seen = load_predictor(source, points)
        yield name, predictor, seen, True
        if name in unshrunk:
            if not isinstance(predictor, nn.Module) or not hasattr(predictor, "direction_shrink"):
                raise SystemExit(f"params.yaml: evaluate.unshrunk: {name} has no direction shrink")
            plain = copy.deepcopy(predictor)
            plain.get_buffer("direction_shrink").fill_(0.0)  # a buffer: the weights stay as trained
            yield f"{name}_unshrunk", plain, seen, False


def main() -> None:
    params = open_stage("evaluate", __doc__, pins_torch=True).typed(EvaluateParams)
    sets = default_test_sets(params.sim, params.real, params.held_out)
    metrics: dict[str, dict[str, object]] = {}
    results: dict[str, dict[str, list[Evaluated]]] = {s.name: {} for s in sets}
    with process_pool(params.workers) as mapper:
        for name, predictor, points, pulled in _predictors(params.models, params.points, params.unshrunk):
            metrics[name] = {}
            refinement = params.refinement() if pulled else None
            for test_set in sets:
                evaluated = evaluate(
                    predictor,
                    test_set,
                    points,
                    draws=params.draws,
                    mirror=params.mirror,
                    refinement=refinement,
                    mapper=mapper,
                )
                results[test_set.name][name] = evaluated
                metrics[name][test_set.name] = summarize(e.comparison for e in evaluated)
                overall = metrics[name][test_set.name]["overall"]  # type: ignore[index]
                log.info(
                    "%s on %s: %d samples, axis-1 direction %s deg, position %s cm",
                    name,
                    test_set.name,
                    len(evaluated),
                    overall["direction_deg"]["axis_1"]["mean"],
                    overall["position_cm"]["axis_1"]["mean"],
                )
    featured = params.featured
    # Per set, the featured model's errors against each other model's, sample by sample.
    pairs = {
        set_name: {
            other: paired_errors(by_sample(by_model[featured]), by_sample(evaluated))
            for other, evaluated in by_model.items()
            if other != featured
        }
        for set_name, by_model in results.items()
        if by_model.get(featured)
    }
    paired = {
        set_name: {other: summarize_pairs(*found) for other, found in by_other.items()}
        for set_name, by_other in pairs.items()
    }
    with staged_folder(params.plots) as pictures:
        _pictures(results, pairs, featured, pictures)
    # The report and the metrics last, each written whole: a killed run leaves the last ones.
    atomic_write_text(
        params.table,
        "# Results\n\nGenerated by `stages/evaluate.py`; mean ± half the 95 % CI.\n\n"
        + results_table(metrics, [s.name for s in sets])
        + "\n"
        + paired_table(paired, featured),
    )
    for name, by_set in metrics.items():
        write_metrics(by_set, Path(params.metrics) / f"{name}.json")
    write_metrics(paired, Path(params.metrics) / f"paired_{featured}.json")
    write_metrics(_fronts(sets, params.sim), Path(params.metrics) / "front.json")


def _fronts(sets: list[TestSet], sim: str) -> dict[str, dict[str, Any]]:
    """Per set with a scored front, how far the estimated fronts are from the true ones (each
    object rebuilt as the sim dataset's provenance says it was rendered)."""
    info = DatasetInfo.read(Path(sim))
    rendered = info.provenance["params"]
    max_joints, real_size = int(rendered["max_joints"]), bool(rendered["partnet_real_size"])
    found: dict[str, dict[str, Any]] = {}
    for test_set in sets:
        rows = (
            {**row, "folder": info.objects.get(str(row["object_id"]), {}).get("folder", "")}
            for row in set_rows(test_set, FRONT_ROW)
        )
        errors = list(front_errors(rows, max_joints, real_size))
        if errors:
            found[test_set.name] = summary = summarize_fronts(errors)
            overall = summary["overall"]
            log.info(
                "front on %s: %d samples, mean %s deg, %d a quarter turn off, %d a half turn",
                test_set.name,
                overall["samples"],
                overall["error_deg"]["mean"],
                overall["quarter_turns"],
                overall["half_turns"],
            )
    return found


def _pictures(
    results: dict[str, dict[str, list[Evaluated]]],
    pairs: dict[str, dict[str, tuple[PairedErrors, int]]],
    featured: str,
    pictures: Path,
) -> None:
    """Error distributions, a sample and the paired differences of every test set."""
    for set_name, by_model in results.items():
        if any(by_model.values()):
            plot_errors(
                by_model, f"{set_name}: axis-1 errors per category", pictures / f"errors_{set_name}.png"
            )
        shown = by_model.get(featured, [])
        if shown:
            plot_prediction(shown[0], featured, pictures / f"sample_{set_name}.png")
            differences = {other: found[0] for other, found in pairs[set_name].items()}
            title = f"{set_name}: {featured} against each model, sample by sample"
            plot_paired(differences, featured, title, pictures / f"paired_{set_name}.png")


if __name__ == "__main__":
    main()
