"""The ``ray`` executor: items in order, one set-up per worker, dead workers replaced, errors
kept, and a render, a recording and planning trials identical to those of ``processes``."""

from __future__ import annotations

import logging
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import pytest
import ray

from pipeline.planning.trial import run_trials, summarise
from pipeline.sim.dataset import SimDatasetConfig
from pipeline.simrig.session_jobs import record_sessions
from pipeline.workers import ExecutorParams, fan_out
from tests.planning.test_trial import trial_rows
from tests.sim.conftest import require_sapien
from tests.sim.test_dataset import TINY
from tests.sim.test_dataset import _write as write_dataset
from tests.simrig.test_session_jobs import _files as session_files
from tests.simrig.test_session_jobs import _job as session_job
from tests.workers.tasks import die_once, mark_set_up, node_address, pid, refuse_three

LOCAL = ExecutorParams(kind="ray")


def test_a_local_ray_lives_for_one_map_on_loopback() -> None:
    assert not ray.is_initialized()
    results = list(fan_out(node_address, list(range(5)), 2, executor=LOCAL))
    assert [square for square, _ in results] == [0, 1, 4, 9, 16]
    assert {address for _, address in results} == {"127.0.0.1"}
    assert not ray.is_initialized()


@pytest.fixture(scope="module")
def local_ray() -> Iterator[None]:
    """One local Ray (2 CPUs, loopback: ``tests/conftest.py``) for the rest of the module."""
    ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.WARNING)
    yield
    ray.shutdown()


def test_each_worker_is_set_up_once(local_ray: None, tmp_path: Path) -> None:
    pids = list(fan_out(pid, list(range(6)), 2, mark_set_up, (str(tmp_path),), LOCAL))
    assert len(set(pids)) == 2
    assert {p.name for p in tmp_path.iterdir()} == {f"setup-{worker}" for worker in set(pids)}


def test_a_worker_that_dies_is_replaced_and_its_item_run_again(local_ray: None, tmp_path: Path) -> None:
    assert list(fan_out(die_once, [str(tmp_path)], 1, executor=LOCAL)) == ["ran"]
    marker = tmp_path / "again"
    marker.mkdir()
    with pytest.raises(ray.exceptions.RayActorError):
        list(fan_out(die_once, [str(marker)], 1, executor=replace(LOCAL, retries=0)))


def test_an_item_that_raises_raises_its_own_error(local_ray: None) -> None:
    with pytest.raises(ValueError, match="item 3 is refused"):
        list(fan_out(refuse_three, list(range(5)), 2, executor=LOCAL))


def test_a_render_is_the_same_under_ray(local_ray: None, tmp_path: Path) -> None:
    require_sapien()
    config = SimDatasetConfig(
        per_category={"laptop": 2, "drawer": 1}, backend="sapien", workers=2, settings=TINY
    )
    on_ray = write_dataset(replace(config, executor=LOCAL), tmp_path / "ray")
    assert on_ray == write_dataset(config, tmp_path / "processes")


def test_a_recording_is_the_same_under_ray(local_ray: None, tmp_path: Path) -> None:
    require_sapien()
    jobs = [
        session_job(tmp_path / "ray", "microwave", 3, "mcap"),
        session_job(tmp_path / "ray", "box", 1, "ros1"),
    ]
    on_ray = list(record_sessions(jobs, 2, LOCAL))
    alone = [session_job(tmp_path / "processes", job.category, job.seed, job.fmt) for job in jobs]
    assert list(record_sessions(alone, 2)) == on_ray
    for one, two in zip(jobs, alone, strict=True):
        assert session_files(one.folder) == session_files(two.folder)
        assert one.truth.read_bytes() == two.truth.read_bytes()


def test_planning_trials_are_the_same_under_ray(local_ray: None, tmp_path: Path) -> None:
    require_sapien()
    rows, predicted, config = trial_rows(tmp_path)
    on_ray = run_trials(rows, predicted, config, 2, LOCAL)
    on_processes = run_trials(rows, predicted, config, 2)
    assert [(t.sample_id, t.plan) for t in on_ray] == [(t.sample_id, t.plan) for t in on_processes]
    for one, two in zip(on_ray, on_processes, strict=True):
        assert [vars(j) for j in one.result.joints] == [vars(j) for j in two.result.joints]
    assert summarise(on_ray) == summarise(on_processes)
