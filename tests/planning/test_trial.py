"""Planning trials: objects executed side by side give the same outcomes as one at a time, each
with every plan."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from pipeline.oksm import OKSM, oksm_to_dict
from pipeline.planning.paths import PathConfig
from pipeline.planning.robot import RobotConfig
from pipeline.planning.trial import PLANS, TrialConfig, run_trials, summarise, summarise_sources
from pipeline.sim import demonstration, procedural
from pipeline.sim.labels import camera_oksm
from pipeline.sim.sample import SampleTask, build_object
from tests.conftest import require
from tests.planning.test_execute import SAWYER
from tests.sim.conftest import PARTNET, require_sapien


def trial_rows(tmp_path: Path) -> tuple[list[dict[str, Any]], dict[str, OKSM], TrialConfig]:
    """Two procedural microwaves and a PartNet one at its real size (rebuilt from its folder and
    seed), each with its true OKSM as the prediction, doors opened 30° in 3° steps."""
    rows: list[dict[str, Any]] = []
    predicted: dict[str, OKSM] = {}
    folder = require(PARTNET / "7310")
    task = SampleTask("partnet-7310-0", "microwave", "partnet", 3, "test", str(folder))
    real = build_object(task, tmp_path, 3, real_size=True)
    real_truth = camera_oksm(real, demonstration.plan(real, 12, np.random.default_rng(3), 0.4), np.eye(4))
    for seed in (0, 1):
        obj = procedural.generate("microwave", seed, tmp_path)
        demo = demonstration.plan(obj, 12, np.random.default_rng(seed), 0.4)
        truth = camera_oksm(obj, demo, np.eye(4))
        sample_id = f"microwave-{seed}"
        rows.append(
            {
                "sample_id": sample_id,
                "category": "microwave",
                "source": "procedural",
                "seed": seed,
                "camera_pose": np.eye(4).reshape(-1),
                "oksm": oksm_to_dict(truth),
            }
        )
        predicted[sample_id] = truth
    partnet_row = {"sample_id": task.sample_id, "source": "partnet", "seed": 3, "folder": str(folder)}
    rows.insert(1, {**rows[0], **partnet_row, "oksm": oksm_to_dict(real_truth)})
    predicted[task.sample_id] = real_truth
    short = PathConfig(step_deg=3.0, target_deg=30.0)
    return rows, predicted, TrialConfig(robot=RobotConfig(urdf=str(require(SAWYER))), paths=short)


def test_workers_change_nothing_but_the_time(tmp_path: Path) -> None:
    """Two worker processes give the trials of one, in row order (no pictures: a process's first
    picture costs SAPIEN about 25 s on the CPU driver; the pipeline test takes them with two workers)."""
    require_sapien()
    rows, predicted, config = trial_rows(tmp_path)
    alone = run_trials(rows, predicted, config, workers=1)
    together = run_trials(rows, predicted, config, workers=2)
    order = ["microwave-0", "partnet-7310-0", "microwave-1"]
    assert [(t.sample_id, t.plan) for t in together] == [(s, p) for s in order for p in PLANS]
    assert [(t.sample_id, t.plan) for t in alone] == [(t.sample_id, t.plan) for t in together]
    for one, two in zip(alone, together, strict=True):
        assert [vars(j) for j in one.result.joints] == [vars(j) for j in two.result.joints]
    assert summarise(alone) == summarise(together)
    by_source = summarise_sources(together)
    assert (
        by_source["procedural"]["true"]["success"] == 1.0 and by_source["procedural"]["true"]["objects"] == 2
    )
    assert by_source["partnet"]["true"]["objects"] == 1 and by_source["partnet"]["success_ratio"] in (
        None,
        1.0,
    )
    closed = [j for t in together if t.plan == "adaptive" for j in t.result.joints]
    assert closed and all(j.refits > 0 for j in closed)  # true plans, refitted on the way
    assert {"adaptive_ratio", "straight_ratio"} <= set(by_source["procedural"])
    paired = by_source["procedural"]["paired"]["predicted_vs_true"]
    assert paired["n"] == 2 and paired["only_first"] == paired["only_second"] == 0  # the same plans
    sets = {"microwave-0": "first", "microwave-1": "second", "partnet-7310-0": "partnet_test"}
    by_set = summarise_sources(together, sets)
    assert (
        by_set["procedural"]["by_set"]["first"]
        == summarise_sources([t for t in together if t.sample_id == "microwave-0"])["procedural"]
    )
    assert by_set["procedural"]["by_set"]["second"]["true"]["objects"] == 1
    assert "by_set" not in by_set["partnet"]  # one set: the source's block says it all
    low, high = by_source["procedural"]["true"]["success_ci95"]
    assert low < 1.0 == high
    assert [j.target > 0 for t in together if t.source == "partnet" for j in t.result.joints]
