"""DVC stage plan: execute predicted and true OKSMs with the Sawyer arm in SAPIEN.

Reads params ``plan``; takes the first ``per_category`` procedural test samples of each
category of ``data/shards/sim``, predicts their OKSMs with the model, plans each joint's
path in the OKSM's order and executes it on the true object, each plan of ``trial.PLANS``
(open and closed loop); writes ``metrics/plan.json`` (success per category for each plan, the
true OKSMs' the upper bound; openings, IK failures, deviations, forces), ``reports/plan.md``
(every execution and why it failed), and a picture sequence of one predicted execution per
category under ``plots/plan/<category>`` (open loop; closed loop in its ``closed_loop``).
The pictures are built in a staging folder and swapped in whole; the report and the metrics
are written last, each atomically, so a killed run leaves the last run's outputs.
"""

from __future__ import annotations

import logging
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.io import atomic_write_text, staged_folder
from pipeline.networks.predict import predict
from pipeline.networks.targets import object_frame
from pipeline.planning.execution_pictures import save_sequence
from pipeline.planning.plan_params import PlanParams
from pipeline.planning.trial import PLANS, TrialConfig, report, run_trials, summarise_sources
from pipeline.scoring import write_metrics
from pipeline.shards.info import DatasetInfo
from pipeline.shards.reader import open_dataset
from pipeline.stage import open_stage
from pipeline.training.loop import load_checkpoint
from pipeline.training.model_card import trained_points
from pipeline.workers.executor import read_executor

log = logging.getLogger("plan")
COLUMNS = [
    "sample_id",
    "object_id",
    "category",
    "source",
    "seed",
    "camera_pose",
    "front_yaw",
    "points",
    "oksm",
]


def chosen_rows(
    root: str, objects: dict[str, dict[str, str]], per_category: dict[str, int]
) -> list[dict[str, Any]]:
    """Per source (procedural, partnet) the test samples of the first ``per_category[source]``
    objects of each category, one sample an object, by sample id; PartNet rows carry their
    folder from ``objects`` (``DatasetInfo.objects``)."""
    rows = []
    for group in open_dataset(root, "test").iter_arrays(COLUMNS):
        for i in range(len(group["sample_id"])):
            if per_category.get(group["source"][i], 0) > 0:
                rows.append({name: group[name][i] for name in COLUMNS})
    rows.sort(key=lambda row: str(row["sample_id"]))
    counts: Counter[tuple[str, str]] = Counter()
    kept, seen = [], set()
    for row in rows:
        key = (str(row["source"]), str(row["category"]))
        if row["object_id"] in seen or counts[key] >= per_category[key[0]]:
            continue
        seen.add(row["object_id"])
        counts[key] += 1
        if row["source"] == "partnet":
            row["folder"] = objects[str(row["object_id"])]["folder"]
        kept.append(row)
    return kept


def partnet_sets(rows: list[dict[str, Any]], objects: dict[str, dict[str, str]]) -> dict[str, str]:
    """Sample id -> ``partnet_test`` or ``partnet_unseen`` (the evaluate stage's sets) of the
    PartNet rows, by their object's ``set`` in ``objects`` (``DatasetInfo.objects``)."""
    return {
        str(row["sample_id"]): "partnet_unseen"
        if objects[str(row["object_id"])]["set"] == "unseen"
        else "partnet_test"
        for row in rows
        if row["source"] == "partnet"
    }


def main() -> None:
    stage = open_stage("plan", __doc__, pins_torch=True)
    params = stage.typed(PlanParams)
    per_category = {"procedural": params.per_category, "partnet": params.partnet_per_category}
    info = DatasetInfo.read(Path(params.data))
    rows = chosen_rows(params.data, info.objects, per_category)
    rendered = info.provenance["params"]
    model, card = load_checkpoint(params.model)
    refinement = params.refinement()
    predicted = {}
    for row in rows:
        oksm = predict(
            model,
            np.asarray(row["points"])[None],
            [str(row["sample_id"])],
            [row["category"]],
            ["prediction"],
            trained_points(card),
            camera_poses=np.asarray(row["camera_pose"])[None],
            front_yaws=np.array([row["front_yaw"]]),
            draws=params.draws,
            mirror=params.mirror,
        )
        points = np.asarray(row["points"], np.float64)
        pose = np.asarray(row["camera_pose"], np.float64).reshape(4, 4)
        oksm[0] = refinement.apply(oksm[0], points, object_frame(pose, points, float(row["front_yaw"])))
        predicted[str(row["sample_id"])] = oksm[0]
    config = TrialConfig(
        robot=params.robot_config(stage.realdata),
        paths=params.path_config(),
        execution=params.execution_config(),
        adapt=params.adapt.config(),
        pictures=params.pictures_per_joint,
        max_joints=int(rendered["max_joints"]),
        real_size=bool(rendered["partnet_real_size"]),
    )
    workers = params.workers
    log.info("%d objects, each run with %s, %d at a time", len(rows), ", ".join(PLANS), workers)
    trials = run_trials(rows, predicted, config, workers, read_executor(stage.args.params))
    summary = summarise_sources(trials, partnet_sets(rows, info.objects))
    with staged_folder(params.pictures) as pictures:
        for trial in trials:
            if trial.result.frames:
                folder = pictures / trial.result.category
                save_sequence(
                    trial.result.frames, folder if trial.plan == "predicted" else folder / "closed_loop"
                )
    # The report and the metrics last, each written whole: a killed run leaves the last ones.
    atomic_write_text(
        params.report,
        "# Planning trials\n\nGenerated by `stages/plan.py`: every object executed (Sawyer in SAPIEN) "
        "with the predicted OKSM open loop and closed loop (`adaptive`), with straight pulls closed "
        "loop (`straight`, the control) and with the true OKSM.\n\n" + report(trials),
    )
    write_metrics(summary, params.metrics)
    for source, by_plan in summary.items():
        for name in PLANS:
            block = by_plan[name]
            log.info(
                "%s, %s OKSMs: %s of %d objects succeed", source, name, block["success"], block["objects"]
            )


if __name__ == "__main__":
    main()
