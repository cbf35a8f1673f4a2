"""A real two-node Ray cluster on this machine: a head and a second node in two network
namespaces this test makes (Ray keeps no second node on loopback), a tiny render across both
with the content hash of ``processes``, and every process stopped by its namespace's PIDs."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from pipeline.sim.dataset import SimDatasetConfig
from tests.sim.conftest import require_sapien
from tests.sim.test_dataset import TINY
from tests.sim.test_dataset import _write as write_dataset
from tests.workers.cluster import HEAD, NODE, PORT, in_namespace, missing, two_nodes

CONFIG = SimDatasetConfig(per_category={"laptop": 2, "drawer": 2}, backend="sapien", workers=2, settings=TINY)

DRIVER = """
import logging, sys
from pathlib import Path
from dataclasses import replace
from pipeline.workers import ExecutorParams
from tests.workers.test_ray_nodes import CONFIG
from tests.sim.test_dataset import _write
logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
executor = ExecutorParams(kind="ray", address=sys.argv[1])
print("HASH", _write(replace(CONFIG, executor=executor), Path(sys.argv[2]) / "ray"))
"""


@pytest.fixture
def cluster() -> Iterator[tuple[str, dict[str, str]]]:
    """The two-node cluster; skipped without root or ``ip``, failed under CI=true."""
    problem = missing()
    if problem:
        message = f"two-node Ray test needs root and iproute2 ({problem})"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(message + " (CI=true: a failure)")
        pytest.skip(message)
    with two_nodes() as found:
        yield found


def test_a_render_across_two_nodes_is_the_render_of_processes(
    cluster: tuple[str, dict[str, str]], tmp_path: Path
) -> None:
    require_sapien()
    namespace, env = cluster
    run = in_namespace(namespace, [sys.executable, "-c", DRIVER, f"{HEAD}:{PORT}", str(tmp_path)], env, 600)
    assert run.returncode == 0, run.stderr[-3000:]
    hashes = [line.split()[1] for line in run.stdout.splitlines() if line.startswith("HASH ")]
    assert hashes == [write_dataset(CONFIG, tmp_path / "processes")]
    nodes = [line for line in run.stderr.splitlines() if "items by Ray node:" in line]
    assert nodes, run.stderr[-3000:]
    listed = nodes[-1].split("items by Ray node: ", 1)[1]
    counts = {node: int(n) for node, n in (part.rsplit(" ", 1) for part in listed.split(", "))}
    assert set(counts) == {HEAD, NODE} and sum(counts.values()) == 4
