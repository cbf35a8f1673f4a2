"""DVC stage render_sim: render simulated demonstrations and shard them to Parquet.

Reads params ``render_sim``; writes ``data/shards/sim/{train,val,test}`` (table ``sequence``)
with ``meta/``, a picture per category under ``plots/sim/`` and ``metrics/render_sim.json``.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

from pipeline.evaluation import write_metrics
from pipeline.shards.provenance import Provenance
from pipeline.shards.writer import DatasetWriter
from pipeline.sim import partnet
from pipeline.sim.camera import CameraConfig
from pipeline.sim.dataset import SimDatasetConfig, render_dataset
from pipeline.sim.pictures import plot_sample
from pipeline.sim.sample import SampleSettings
from pipeline.sim.sampling import NoiseConfig
from pipeline.stage import open_stage

log = logging.getLogger("render_sim")


def config_from_params(params: dict[str, Any]) -> SimDatasetConfig:
    """The dataset config a ``render_sim`` params block describes."""
    settings = SampleSettings(
        frames=int(params["frames"]),
        points=int(params["points"]),
        presample=int(params["presample"]),
        camera=CameraConfig(
            width=int(params["width"]),
            height=int(params["height"]),
            fovy_deg=float(params["fovy_deg"]),
            shader=str(params.get("shader", CameraConfig.shader)),
        ),
        noise=NoiseConfig(**{k: float(v) for k, v in params["depth_noise"].items()}),
        min_opening=float(params["min_opening"]),
        max_joints=int(params["max_joints"]),
    )
    return SimDatasetConfig(
        per_category={k: int(v) for k, v in params["per_category"].items()},
        partnet_dirs=tuple(params.get("partnet_dirs") or ()),
        partnet_samples_per_object=int(params["partnet_samples_per_object"]),
        partnet_split=params.get("partnet_split"),
        split_ratios={k: float(v) for k, v in params["split_ratios"].items()},
        held_out=tuple(params.get("held_out") or ()),
        seed=int(params["seed"]),
        backend=str(params["backend"]),
        workers=int(params["workers"]),
        max_failure_ratio=float(params["max_failure_ratio"]),
        settings=settings,
    )


def main() -> None:
    params = open_stage("render_sim", __doc__).params
    config = config_from_params(params)
    folders = partnet.find_objects(list(config.partnet_dirs))
    log.info("%d PartNet-Mobility object(s) under %s", len(folders), ", ".join(config.partnet_dirs) or "-")
    provenance = Provenance.collect(inputs=folders, params=params)
    first_of_category: dict[str, dict[str, Any]] = {}

    def keep_first(row: dict[str, Any]) -> None:
        first_of_category.setdefault(row["category"], row)

    dimensions = {"frames": config.settings.frames, "points": config.settings.points}
    with DatasetWriter(params["output"], "sequence", dimensions, provenance) as writer:
        report = render_dataset(config, lambda split, row: writer.write_rows(split, [row]), keep_first)
        (writer.staging / "meta").mkdir(exist_ok=True)
        (writer.staging / "meta" / "failures.json").write_text(json.dumps(report.failures, indent=2) + "\n")
    failures = Path(params["output"]) / "meta" / "failures.json"
    pictures = Path(params["pictures"])
    pictures.mkdir(parents=True, exist_ok=True)
    for category, row in sorted(first_of_category.items()):
        plot_sample(row, pictures / f"{category}.png")
    metrics = report.as_metrics(config.workers)
    write_metrics(metrics, params["metrics"])
    log.info(
        "%d samples, %d failed, %.2f sequences/s",
        report.samples,
        len(report.failures),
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
