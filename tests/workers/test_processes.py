"""The ``processes`` executor: results in item order, and no worker outliving its stage."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from pipeline.workers import fan_out
from pipeline.workers.processes import process_pool

REPOSITORY = Path(__file__).resolve().parents[2]


def _square(value: int) -> int:
    return value * value


def _report_then_wait(folder: str) -> int:
    """In a worker: leave this process's id in ``folder``, then work for a minute."""
    Path(folder, str(os.getpid())).touch()
    time.sleep(60)
    return os.getpid()


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, dead but not yet reaped, does not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"


def test_results_come_in_item_order_whatever_the_worker_count() -> None:
    items = list(range(7))
    assert list(fan_out(_square, items, 3)) == [value * value for value in items]
    assert list(fan_out(_square, items, 1)) == [value * value for value in items]


def _worker_pid(_: int) -> int:
    return os.getpid()


def test_a_kept_pool_maps_batch_after_batch_in_order_on_the_same_workers() -> None:
    with process_pool(2) as mapper:
        assert mapper(_square, list(range(9))) == [value * value for value in range(9)]
        first = set(mapper(_worker_pid, list(range(8))))
        second = set(mapper(_worker_pid, list(range(8))))
    assert os.getpid() not in first and len(first | second) <= 2  # started once, kept
    with process_pool(1) as mapper:
        assert mapper(_worker_pid, [0, 1]) == [os.getpid()] * 2  # one worker: here


def test_workers_stop_when_the_stage_that_started_them_is_killed(tmp_path: Path) -> None:
    script = (
        "from tests.workers.test_processes import _report_then_wait\n"
        "from pipeline.workers import fan_out\n"
        f"list(fan_out(_report_then_wait, [{str(tmp_path)!r}] * 2, 2))\n"
    )
    stage = subprocess.Popen([sys.executable, "-c", script], cwd=REPOSITORY)
    try:
        deadline = time.monotonic() + 120
        while len(list(tmp_path.iterdir())) < 2 and time.monotonic() < deadline:
            assert stage.poll() is None, "the stage ended before its workers started"
            time.sleep(0.2)
        workers = [int(path.name) for path in tmp_path.iterdir()]
        assert len(workers) == 2 and all(_alive(pid) for pid in workers)
    finally:
        stage.send_signal(signal.SIGKILL)  # no clean-up of its own: as a time limit kills it
        stage.wait()
    deadline = time.monotonic() + 10  # the workers' jobs would run for a minute more
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not [pid for pid in workers if _alive(pid)]
