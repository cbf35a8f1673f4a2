"""DVC stage render_sim: render simulated demonstrations and shard them to Parquet.

Reads params ``render_sim``; writes ``data/shards/sim/{train,val,test}`` (table ``sequence``)
with ``meta/``, a picture per category under ``plots/sim/`` and ``metrics/render_sim.json``.
"""

from __future__ import annotations

import json
import logging
from dataclasses import replace
from pathlib import Path
from typing import Any

from pipeline.scoring import write_metrics
from pipeline.shards.provenance import Provenance
from pipeline.shards.writer import DatasetWriter
from pipeline.sim import partnet
from pipeline.sim.dataset import render_dataset
from pipeline.sim.object_split import stratification_faults
from pipeline.sim.render_params import RenderSimParams
from pipeline.sim.sample_pictures import plot_sample
from pipeline.stage import open_stage
from pipeline.workers.executor import read_executor

log = logging.getLogger("render_sim")


def split_rule(params: RenderSimParams, objects: dict[str, dict[str, str]]) -> str:
    """The PartNet-Mobility split in words, for the dataset card; a split out of proportion is logged."""
    ratios = ", ".join(f"{k} {v:g}" for k, v in params.partnet_split_ratios.items())
    unseen = ", ".join(params.partnet_unseen) or "none"
    categories = {object_id: entry["category"] for object_id, entry in objects.items()}
    faults = stratification_faults(
        categories, params.partnet_split_ratios, tuple(params.partnet_unseen), params.partnet_split_salt
    )
    for fault in faults:
        log.warning("split out of proportion with salt %r: %s", params.partnet_split_salt, fault)
    balance = "; ".join(faults) if faults else "every seen category in proportion (within one object)"
    return (
        f"PartNet-Mobility objects split by object: SHA-256 of `{params.partnet_split_salt}:<object id>` "
        f"cut at {ratios} (adding an object moves no other); unseen categories, all in test: {unseen}. "
        f"Balance: {balance}."
    )


def main() -> None:
    stage = open_stage("render_sim", __doc__)
    params, typed = stage.params, stage.typed(RenderSimParams)
    config = replace(typed.dataset_config(stage.realdata), executor=read_executor(stage.args.params))
    folders = partnet.find_objects(list(config.partnet_dirs))
    log.info("%d PartNet-Mobility object(s) under %s", len(folders), ", ".join(config.partnet_dirs) or "-")
    provenance = Provenance.collect(inputs=folders, params=params)
    first_of_category: dict[str, dict[str, Any]] = {}

    def keep_first(row: dict[str, Any]) -> None:
        first_of_category.setdefault(row["category"], row)

    dimensions = {"frames": config.settings.frames, "points": config.settings.points}
    with DatasetWriter(typed.output, "sequence", dimensions, provenance) as writer:
        report = render_dataset(config, lambda split, row: writer.write_rows(split, [row]), keep_first)
        writer.objects, writer.object_split_rule = report.objects, split_rule(typed, report.objects)
        (writer.staging / "meta").mkdir(exist_ok=True)
        (writer.staging / "meta" / "failures.json").write_text(json.dumps(report.failures, indent=2) + "\n")
        (writer.staging / "meta" / "refused.json").write_text(json.dumps(report.refused, indent=2) + "\n")
    failures = Path(typed.output) / "meta" / "failures.json"
    pictures = Path(typed.pictures)
    pictures.mkdir(parents=True, exist_ok=True)
    for category, row in sorted(first_of_category.items()):
        plot_sample(row, pictures / f"{category}.png")
    metrics = report.as_metrics(config.workers)
    write_metrics(metrics, typed.metrics)
    log.info(
        "%d samples, %d failed, %d camera poses rejected, %d PartNet object(s) refused, %.2f sequences/s",
        report.samples,
        len(report.failures),
        report.rejected_views,
        len(report.refused),
        metrics["sequences_per_second"],
    )
    if metrics["failure_ratio"] > config.max_failure_ratio:
        raise SystemExit(
            f"render_sim: {len(report.failures)} of {report.samples + len(report.failures)} samples failed "
            f"(more than max_failure_ratio {config.max_failure_ratio}); the others are written, "
            f"failures listed in {failures}"
        )


if __name__ == "__main__":
    main()
