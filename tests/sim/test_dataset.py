"""The simulated dataset: planning, determinism across runs and workers, failures, the stage."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
import yaml

from pipeline.geometry.front import sequence_front_yaw
from pipeline.networks.targets import BATCH_COLUMNS, make_batch
from pipeline.shards.provenance import Provenance
from pipeline.shards.reader import open_dataset
from pipeline.shards.torch_dataset import ShardStream
from pipeline.shards.writer import DatasetWriter
from pipeline.sim.camera import CameraConfig
from pipeline.sim.dataset import SimDatasetConfig, plan_dataset, plan_tasks, render_dataset
from pipeline.sim.sample import SampleSettings
from tests.conftest import REPO, require
from tests.sim.conftest import PARTNET, require_sapien

TINY = SampleSettings(points=128, camera=CameraConfig(width=160, height=120))


def test_plan_splits_per_category_holds_out_furniture_and_keeps_objects_in_one_split() -> None:
    require(PARTNET)
    config = SimDatasetConfig(
        per_category={"microwave": 10, "fridge": 10, "furniture": 4},
        partnet_dirs=(str(PARTNET),),
        partnet_samples_per_object={"train": 3, "val": 2, "test": 2},
        partnet_split_ratios={"train": 0.5, "val": 0.0, "test": 0.5},
        partnet_unseen=("storage_furniture",),
    )
    plan = plan_dataset(config)
    tasks = plan.tasks
    assert len({t.sample_id for t in tasks}) == len(tasks)
    microwave = [t.split for t in tasks if t.category == "microwave" and t.source == "procedural"]
    assert (microwave.count("train"), microwave.count("val"), microwave.count("test")) == (8, 1, 1)
    assert {t.split for t in tasks if t.category == "furniture"} == {"test"}
    assert set(plan.objects) == {p.name for p in PARTNET.iterdir() if p.is_dir()} and not plan.refused
    for object_id, entry in plan.objects.items():
        samples = [t for t in tasks if t.source == "partnet" and Path(t.folder).name == object_id]
        assert {t.split for t in samples} == {entry["split"]}
        assert len(samples) == config.partnet_samples_per_object[entry["split"]]
        assert (entry["set"] == "unseen") == (entry["category"] == "storage_furniture")
    assert {e["split"] for e in plan.objects.values() if e["set"] == "unseen"} == {"test"}
    assert {e["split"] for e in plan.objects.values() if e["set"] == "seen"} == {"train", "test"}
    assert plan_tasks(config) == tasks
    assert plan_tasks(replace(config, seed=1)) != tasks


def test_a_partnet_objects_samples_do_not_depend_on_the_other_objects(tmp_path: Path) -> None:
    kept = require(PARTNET / "7310")
    (tmp_path / "7310").symlink_to(kept.resolve())
    alone = SimDatasetConfig(per_category={}, partnet_dirs=(str(tmp_path),))
    together = replace(alone, partnet_dirs=(str(tmp_path), str(PARTNET.parent / "partnet_mobility_kitchen")))
    first = [t for t in plan_tasks(alone) if t.folder.endswith("7310")]
    second = [t for t in plan_tasks(together) if t.folder.endswith("7310")]
    assert [(t.sample_id, t.seed, t.split) for t in first] == [(t.sample_id, t.seed, t.split) for t in second]


def test_unknown_category_is_refused() -> None:
    with pytest.raises(ValueError, match="toaster"):
        plan_tasks(SimDatasetConfig(per_category={"toaster": 1}))


def _write(config: SimDatasetConfig, root: Path) -> str:
    with DatasetWriter(
        root, "sequence", {"frames": 12, "points": TINY.points}, Provenance.collect()
    ) as writer:
        report = render_dataset(config, lambda split, row: writer.write_rows(split, [row]))
    assert not report.failures, report.failures
    return open_dataset(root).content_hash()


def test_same_params_same_content_whatever_the_worker_count(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    require_sapien()
    config = SimDatasetConfig(
        per_category={"laptop": 2, "drawer": 2, "box": 1}, backend="sapien", workers=2, settings=TINY
    )
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))  # this process's temporary files
    monkeypatch.setenv("TMPDIR", str(scratch))  # the spawned workers'
    first = _write(config, tmp_path / "a")
    assert list(scratch.iterdir()) == []  # the workers' generated URDFs are gone with the run
    assert _write(replace(config, workers=1), tmp_path / "b") == first
    assert _write(replace(config, seed=5, workers=1), tmp_path / "c") != first
    frame = open_dataset(tmp_path / "a").to_pandas(["sample_id", "split"])
    assert list(frame.sample_id) == sorted(frame.sample_id, key=list(frame.sample_id).index)  # plan order


def test_the_stored_front_is_what_a_reader_would_estimate_from_the_row(tmp_path: Path) -> None:
    """``front_yaw`` is estimated when a row is written, from its points and pose as stored
    (float32): the object frame a loader builds from it is the one it would build by
    estimating the front itself, and the drawer's and fridge's fronts are found."""
    require_sapien()
    config = SimDatasetConfig(
        per_category={"drawer": 1, "fridge": 1, "laptop": 1}, backend="sapien", settings=TINY
    )
    root = tmp_path / "d"
    _write(config, root)
    rows = next(iter(ShardStream(root, "train", columns=[*BATCH_COLUMNS, "category"], batch_size=8)))
    for points, pose, stored in zip(rows["points"], rows["camera_pose"], rows["front_yaw"], strict=True):
        found = sequence_front_yaw(points.numpy(), pose.numpy())
        assert float(stored) == found or (np.isnan(found) and np.isnan(float(stored)))
    categories = list(rows["category"])
    for category in ("drawer", "fridge"):
        assert np.isfinite(float(rows["front_yaw"][categories.index(category)]))
    estimated = make_batch({k: v for k, v in rows.items() if k != "front_yaw"})
    assert torch.equal(make_batch(rows).rotation, estimated.rotation)


def _stage_params(tmp_path: Path, **overrides: Any) -> Path:
    params = yaml.safe_load((REPO / "params.yaml").read_text())
    block = params["render_sim"]
    block.update(
        per_category={"microwave": 1, "drawer": 1},
        partnet_samples_per_object={"train": 1, "val": 1, "test": 1},
        points=128,
        width=160,
        height=120,
        workers=1,
        output=str(tmp_path / "data"),
        pictures=str(tmp_path / "plots"),
        metrics=str(tmp_path / "metrics.json"),
    )
    block.update(overrides)
    path = tmp_path / "params.yaml"
    tmp_path.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(params))
    return path


def test_stage_refuses_a_broken_object_and_fails_only_past_the_threshold(tmp_path: Path) -> None:
    require_sapien()
    objects = tmp_path / "objects"
    shutil.copytree(require(PARTNET / "7310"), objects / "7310")
    shutil.copytree(PARTNET / "12248", objects / "12248")
    victim = sorted((objects / "12248" / "textured_objs").glob("*.obj"))[0]
    victim.unlink()
    command = [sys.executable, "stages/render_sim.py", "--params"]
    lenient = _stage_params(tmp_path / "lenient", partnet_dirs=[str(objects)], max_failure_ratio=0.5)
    result = subprocess.run([*command, str(lenient)], cwd=REPO, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "refused PartNet-Mobility object" in result.stderr and victim.name in result.stderr
    data = tmp_path / "lenient" / "data"
    assert open_dataset(data).info.samples == 3  # type: ignore[union-attr]
    refused = json.loads((data / "meta" / "refused.json").read_text())
    assert [r["object_id"] for r in refused] == ["12248"] and victim.name in refused[0]["error"]
    assert json.loads((data / "meta" / "failures.json").read_text()) == []
    metrics = json.loads((tmp_path / "lenient" / "metrics.json").read_text())
    assert (metrics["partnet_refused"], metrics["partnet_objects"], metrics["failed"]) == (1, 1, 0)
    assert "7310" in json.loads((data / "meta" / "info.json").read_text())["objects"]
    assert "## Objects by split" in (data / "README.md").read_text()
    assert {p.name for p in (tmp_path / "lenient" / "plots").iterdir()} == {"microwave.png", "drawer.png"}
    # No camera pose shows each moving part on 99 % of the object: every sample fails.
    strict = _stage_params(tmp_path / "strict", partnet_dirs=[], min_part_share=0.99, max_failure_ratio=0.1)
    result = subprocess.run([*command, str(strict)], cwd=REPO, capture_output=True, text=True)
    assert result.returncode != 0 and "max_failure_ratio" in result.stderr
    failures = json.loads((tmp_path / "strict" / "data" / "meta" / "failures.json").read_text())
    assert len(failures) == 2 and all("camera pose" in f["error"] for f in failures)


def test_stage_refuses_bad_params_naming_the_key_before_any_work(tmp_path: Path) -> None:
    command = [sys.executable, "stages/render_sim.py", "--params"]
    for override, key in [
        ({"frames": "twelve"}, "render_sim.frames"),
        ({"per_category": {"microwave": -3}}, "render_sim.per_category.microwave"),
        ({"per_category": {"toaster": 1}}, "toaster"),
        ({"backend": "vulkan9"}, "render_sim.backend"),
        ({"partnet_dirs": "objects"}, "render_sim.partnet_dirs"),
        ({"colour": True}, "render_sim.colour"),
    ]:
        params = _stage_params(tmp_path / key.replace(".", "_"), **override)
        result = subprocess.run([*command, str(params)], cwd=REPO, capture_output=True, text=True)
        assert result.returncode != 0, override
        last = result.stderr.strip().splitlines()[-1]
        assert str(params) in last and key in last and "Traceback" not in result.stderr, result.stderr
        assert not (params.parent / "data").exists() and not (params.parent / ".data.staging").exists()


def test_a_killed_render_stage_leaves_the_last_dataset_and_a_rerun_recovers(tmp_path: Path) -> None:
    import signal
    import time

    require_sapien()
    params = _stage_params(tmp_path, partnet_dirs=[], per_category={"microwave": 3, "drawer": 3})
    data = tmp_path / "data"
    data.mkdir()
    (data / "kept.txt").write_text("from the last run")
    command = [sys.executable, "stages/render_sim.py", "--params", str(params)]
    stage = subprocess.Popen(command, cwd=REPO, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300
    while not (tmp_path / ".data.staging").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(2.0)  # some samples rendered into staging
    stage.send_signal(signal.SIGKILL)
    stage.wait()
    assert stage.returncode == -signal.SIGKILL
    assert [p.name for p in data.iterdir()] == ["kept.txt"]  # the last dataset, untouched
    rerun = subprocess.run(command, cwd=REPO, capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stderr[-2000:]
    assert open_dataset(data).info.samples == 6  # type: ignore[union-attr]
    assert not (tmp_path / ".data.staging").exists() and not (tmp_path / ".data.old").exists()
