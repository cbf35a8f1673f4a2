"""End to end: `dvc repro` of this repository in a fresh copy, then `dvc metrics show`."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest
import yaml

from pipeline.params import realdata_root
from pipeline.shards.info import DatasetInfo
from tests.conftest import REALDATA, REPO, require


def _commit(work: Path, message: str) -> None:
    subprocess.run(["git", "add", "-A"], cwd=work, check=True, capture_output=True)
    subprocess.run(
        ["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", message], cwd=work, check=True
    )


def _metrics_diff_after_seed(work: Path, params: dict[str, Any], seed: int) -> dict[str, Any]:
    """``dvc metrics diff`` against the last commit after ``dvc repro evaluate`` (the trainings
    and what they feed, up to the metrics; not the planning) with ``train.seed``."""
    params["train"]["seed"] = seed
    (work / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    subprocess.run(["dvc", "repro", "evaluate"], cwd=work, capture_output=True, text=True, check=True)
    diff = subprocess.run(
        ["dvc", "metrics", "diff", "--json"], cwd=work, capture_output=True, text=True, check=True
    ).stdout
    return dict(json.loads(diff or "{}"))


@pytest.mark.slow
def test_dvc_repro_from_a_fresh_copy(tmp_path: Path) -> None:
    realdata = require(REALDATA)
    work = tmp_path / "repo"
    tracked = subprocess.run(
        ["git", "ls-files"], cwd=REPO, check=True, capture_output=True, text=True
    ).stdout.split()
    for name in tracked:
        if (REPO / name).is_file():
            (work / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, work / name)
    tiny_realdata = work / realdata_root(work / "params.yaml")  # the params' realdata, seen from the copy
    tiny_realdata.mkdir(parents=True)
    for entry in realdata.iterdir():
        (tiny_realdata / entry.name).symlink_to(entry)
    (work / "metrics" / "fit_tracks.json").unlink(missing_ok=True)
    for name in ("render_sim", "ingest", "groundtruth"):
        (work / "metrics" / f"{name}.json").unlink(missing_ok=True)
    objects = (
        tiny_realdata / "tiny_partnet"
    )  # by the hash (salt 7508): 100189 train, 7310 test, 22339 a table
    for folder in ("partnet_mobility/7310", "partnet_mobility/100189", "partnet_mobility_kitchen/22339"):
        (objects / Path(folder).name).parent.mkdir(parents=True, exist_ok=True)
        (objects / Path(folder).name).symlink_to(require(realdata / folder))
    (objects / "32354").symlink_to(require(realdata / "partnet_mobility_kitchen" / "32354"))  # refused
    empty = tiny_realdata / "more_partnet"  # params name two folders (dvc.yaml's deps)
    empty.mkdir()
    params = yaml.safe_load((work / "params.yaml").read_text())
    params["render_sim"].update(  # tiny: two categories, four PartNet objects, small clouds
        per_category={"microwave": 10, "furniture": 1},  # 8 train, 1 val, 1 test
        split_ratios={"train": 0.8, "val": 0.1, "test": 0.1},
        partnet_dirs=[objects.name, empty.name],
        partnet_samples_per_object={"train": 2, "val": 1, "test": 1},
        points=128,
        width=160,
        height=120,
        workers=2,
    )
    params["record"].update(
        categories=["microwave"], per_category=1, formats=["ros2_sqlite3"], rate_hz=8.0, calibration_views=4
    )
    params["shard_real"].update(points=128, split_ratios={"train": 0.6, "val": 0.2, "test": 0.2})  # 1: train
    tiny = {"epochs": 1, "batch_size": 2, "points": 32}
    params["train"].update(tiny)
    params["finetune"].update(tiny)
    params["evaluate"].update(points=None)  # each model at the 32 points it was trained on
    params["plan"].update(per_category=1, pictures_per_joint=2)
    (work / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    subprocess.run(["git", "init", "-q"], cwd=work, check=True)
    _commit(work, "fresh copy")  # as a clone has: dvclive reads the revision
    result = subprocess.run(["dvc", "repro"], cwd=work, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    metrics = json.loads((work / "metrics" / "fit_tracks.json").read_text())
    assert metrics["accuracy"]["mean"] >= 0.95
    assert (work / "plots" / "fit_tracks" / "tracks.png").stat().st_size > 10_000
    info = DatasetInfo.read(work / "data" / "shards" / "sim")
    assert info.splits["test"].per_category == {"furniture": 1, "microwave": 1 + 1, "table": 1}
    assert info.splits["train"].per_category == {"microwave": 8, "box": 2}  # procedural, PartNet 100189
    assert info.samples == 11 + 4
    assert {k: v["split"] for k, v in info.objects.items()} == {
        "7310": "test",
        "100189": "train",
        "22339": "test",
    }
    assert info.objects["22339"]["set"] == "unseen"
    rendered = json.loads((work / "metrics" / "render_sim.json").read_text())
    assert (rendered["partnet_objects"], rendered["partnet_refused"]) == (3, 1)
    assert {p.name for p in (work / "plots" / "sim").glob("*.png")} >= {"microwave.png", "furniture.png"}
    assert json.loads((work / "metrics" / "render_sim.json").read_text())["failed"] == 0
    # The real-data path: recorder -> ingest -> ground truth -> score, and the real shards.
    assert json.loads((work / "metrics" / "ingest.json").read_text())["refused"] == 0
    scores = json.loads((work / "metrics" / "groundtruth.json").read_text())
    assert scores["sessions"] == 1 and scores["order_accuracy"] == 1.0
    assert DatasetInfo.read(work / "data" / "shards" / "real").samples == 1
    assert len(list((work / "plots" / "groundtruth").glob("*.png"))) == 1
    shown = subprocess.run(
        ["dvc", "metrics", "show"], cwd=work, capture_output=True, text=True, check=True
    ).stdout
    assert "accuracy.mean" in shown and "sequences_per_second" in shown
    again = subprocess.run(["dvc", "repro"], cwd=work, capture_output=True, text=True, check=True).stdout
    assert "didn't change" in again or "up to date" in again.lower()
    # Models: checkpoints with cards, curves, metrics per model and set, the table.
    for model in ("pokenet", "gru", "screwnet"):
        assert (work / "models" / "sim" / model / "model.pt").is_file()
        assert json.loads((work / "models" / "sim" / model / "card.json").read_text())["data"]["hashes"][
            "train"
        ]
        assert (work / "dvclive" / "train" / model / "metrics.json").is_file()
    assert (work / "models" / "real" / "pokenet" / "model.pt").is_file()
    evaluated = json.loads((work / "metrics" / "evaluate" / "pokenet.json").read_text())
    assert evaluated["sim_test"]["overall"]["samples"] == 1
    assert (
        evaluated["partnet_test"]["overall"]["samples"] == 1
        and "microwave" in evaluated["partnet_test"]["per_category"]
    )
    assert evaluated["partnet_unseen"]["overall"]["samples"] == 1
    assert "table" in evaluated["partnet_unseen"]["per_category"]
    unshrunk = json.loads((work / "metrics" / "evaluate" / "pokenet_unshrunk.json").read_text())
    assert unshrunk["partnet_test"]["overall"]["samples"] == 1
    assert evaluated["held_out"]["overall"]["samples"] == 1
    assert "| overall | pokenet |" in (work / "reports" / "results.md").read_text()
    fronts = json.loads((work / "metrics" / "evaluate" / "front.json").read_text())
    assert fronts["partnet_test"]["per_category"]["microwave"]["samples"] == 1
    paired = json.loads((work / "metrics" / "evaluate" / "paired_pokenet.json").read_text())
    assert paired["partnet_test"]["gru"]["overall"]["samples"] == 1  # sample by sample, the same one
    assert "| against | microwave |" in (work / "README.md").read_text()
    assert (work / "plots" / "evaluate" / "paired_partnet_test.png").stat().st_size > 10_000
    # Two runs that differ by their seed: dvc metrics diff shows the numbers that changed.
    _commit(work, "run 1")
    changed = _metrics_diff_after_seed(work, params, 1)
    pokenet = changed.get("metrics/evaluate/pokenet.json", {})
    # (the refinement may put both seeds' tiny models on the same frame axis: then the lines differ)
    axis_1 = (".direction_deg.axis_1.mean", ".position_cm.axis_1.mean")
    assert any(key.endswith(axis_1) for key in pokenet), sorted(pokenet)
    # Seeded and deterministic: the first seed again gives the first run's numbers.
    same = _metrics_diff_after_seed(work, params, 0)
    assert "metrics/evaluate/pokenet.json" not in same, same
    # The plan stage: predicted and true OKSMs executed by the arm, pictures per category.
    planned = json.loads((work / "metrics" / "plan.json").read_text())
    procedural, real = planned["procedural"], planned["partnet"]
    assert procedural["true"]["objects"] == 2 and procedural["true"]["success"] >= 0.5
    assert set(procedural["predicted"]["success_by_category"]) == {"microwave", "furniture"}
    assert real["true"]["objects"] == 2 and set(real["true"]["success_by_category"]) == {"microwave", "table"}
    assert "success_ratio" in real and {"adaptive", "straight"} <= set(real)
    assert (work / "plots" / "plan" / "microwave" / "strip.png").stat().st_size > 5_000
    assert (work / "plots" / "plan" / "microwave" / "closed_loop" / "strip.png").stat().st_size > 5_000
    # Publishing: push to a local remote, then dvc get and dvc import of the shards.
    remote = tmp_path / "remote"
    subprocess.run(["dvc", "remote", "modify", "local", "url", str(remote)], cwd=work, check=True)
    subprocess.run(["dvc", "push", "-q"], cwd=work, check=True, capture_output=True)
    _commit(work, "published")
    got = tmp_path / "got"
    subprocess.run(
        ["dvc", "get", str(work), "data/shards/sim", "-o", str(got)], check=True, capture_output=True
    )
    assert DatasetInfo.read(got).samples == info.samples and "## Fields" in (got / "README.md").read_text()
    user = tmp_path / "user"
    user.mkdir()
    subprocess.run(["git", "init", "-q"], cwd=user, check=True)
    subprocess.run(["dvc", "init", "-q"], cwd=user, check=True)
    subprocess.run(
        ["dvc", "import", str(work), "data/shards/real", "-o", "real"],
        cwd=user,
        check=True,
        capture_output=True,
    )
    assert DatasetInfo.read(user / "real").samples == 1 and (user / "real.dvc").is_file()
