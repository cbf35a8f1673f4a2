"""End to end: `dvc repro` of this repository in a fresh copy, then `dvc metrics show`."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from pipeline.shards.info import DatasetInfo
from tests.conftest import REPO, require


@pytest.mark.slow
def test_dvc_repro_from_a_fresh_copy(tmp_path: Path) -> None:
    shared = require(REPO.parent / "shared")
    work = tmp_path / "repo"
    tracked = subprocess.run(
        ["git", "ls-files"], cwd=REPO, check=True, capture_output=True, text=True
    ).stdout.split()
    for name in tracked:
        if (REPO / name).is_file():
            (work / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, work / name)
    (tmp_path / "shared").symlink_to(shared)  # params name ../shared/realdata
    (work / "metrics" / "fit_tracks.json").unlink(missing_ok=True)
    for name in ("render_sim", "ingest", "groundtruth"):
        (work / "metrics" / f"{name}.json").unlink(missing_ok=True)
    params = yaml.safe_load((work / "params.yaml").read_text())
    params["render_sim"].update(  # tiny: two categories, one PartNet sample each, small clouds
        per_category={"microwave": 2, "furniture": 1},
        partnet_samples_per_object=1,
        points=128,
        width=160,
        height=120,
        workers=2,
    )
    params["record"].update(
        categories=["microwave"], per_category=1, formats=["ros2_sqlite3"], rate_hz=8.0, calibration_views=4
    )
    params["shard_real"].update(points=128)
    (work / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    subprocess.run(["git", "init", "-q"], cwd=work, check=True)
    result = subprocess.run(["dvc", "repro"], cwd=work, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    metrics = json.loads((work / "metrics" / "fit_tracks.json").read_text())
    assert metrics["accuracy"]["mean"] >= 0.95
    assert (work / "plots" / "fit_tracks" / "tracks.png").stat().st_size > 10_000
    info = DatasetInfo.read(work / "data" / "shards" / "sim")
    assert info.splits["test"].per_category.get("furniture", 0) >= 1 + 3  # held out: procedural + PartNet
    assert "furniture" not in info.splits["train"].per_category
    assert info.samples == 3 + 8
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
