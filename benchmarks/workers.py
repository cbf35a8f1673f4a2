"""The same render tasks on the ``processes`` executor and on Ray, side by side in one run.

    python benchmarks/workers.py [--samples 48] [--params params.yaml] [--two-nodes]

Renders ``--samples`` procedural demonstrations with the params' ``render_sim`` settings (no
PartNet objects) four ways: processes (2 workers), a local Ray (2 CPUs), a local Ray with 1 CPU
and, with ``--two-nodes`` (root and iproute2), a two-node Ray cluster of 1 CPU per node in two
network namespaces (``tests/workers/cluster.py``). Each way's rows go through the shard writer
and must give the same content hash. Prints per way the start-up (seconds to the first results,
one per worker: spawning, imports, SAPIEN's scene) and the steady throughput after it, then the
ratios ray/processes and two nodes/one node.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from pipeline.params import read_block, realdata_root
from pipeline.shards.provenance import Provenance
from pipeline.shards.reader import open_dataset
from pipeline.shards.writer import DatasetWriter
from pipeline.sim.dataset import SimDatasetConfig, plan_tasks, render_tasks
from pipeline.sim.render import resolve_backend
from pipeline.sim.render_params import RenderSimParams
from pipeline.workers import ExecutorParams

CATEGORIES = ("laptop", "drawer", "microwave", "fridge", "washing_machine", "box")


def config_for(params: Path, samples: int) -> SimDatasetConfig:
    """The params' render settings, ``samples`` procedural samples spread over ``CATEGORIES``."""
    typed = read_block(params, "render_sim", RenderSimParams)
    config = typed.dataset_config(realdata_root(params))
    each = -(-samples // len(CATEGORIES))
    return replace(config, per_category=dict.fromkeys(CATEGORIES, each), partnet_dirs=(), held_out=())


def measure(config: SimDatasetConfig, workers: int, executor: ExecutorParams) -> dict[str, Any]:
    """Render every task with ``workers`` workers of ``executor``: timings and content hash."""
    config = replace(config, workers=workers, executor=executor)
    tasks = plan_tasks(config)
    backend = resolve_backend(config.backend)
    dimensions = {"frames": config.settings.frames, "points": config.settings.points}
    stamps = []
    with tempfile.TemporaryDirectory(prefix="bench-workers-") as root:
        start = time.perf_counter()
        with DatasetWriter(Path(root) / "sim", "sequence", dimensions, Provenance.collect()) as writer:
            for outcome in render_tasks(tasks, config, backend):
                assert outcome.row is not None, outcome.error
                writer.write_rows(outcome.task.split, [outcome.row])
                stamps.append(time.perf_counter() - start)
        content = open_dataset(Path(root) / "sim").content_hash()
    warm = min(workers, len(stamps)) - 1  # the first result of every worker closes the start-up
    steady = (len(stamps) - 1 - warm) / (stamps[-1] - stamps[warm])
    return {"samples": len(stamps), "start_s": stamps[warm], "steady_per_s": steady, "hash": content}


def two_node_run(params: Path, samples: int) -> dict[str, Any]:
    """``measure`` run by a driver inside the head's namespace of a fresh two-node cluster."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the checkout: the tests' cluster
    from tests.workers.cluster import HEAD, PORT, in_namespace, two_nodes

    command = [sys.executable, __file__, "--params", str(params.resolve()), "--samples", str(samples)]
    with two_nodes() as (namespace, env):
        run = in_namespace(namespace, [*command, "--measure-at", f"{HEAD}:{PORT}"], env, 1800)
    if run.returncode != 0:
        raise SystemExit(f"two-node run failed: {run.stderr[-2000:]}")
    return dict(json.loads(run.stdout.strip().splitlines()[-1]))


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--params", type=Path, default=Path("params.yaml"))
    parser.add_argument("--samples", type=int, default=48)
    parser.add_argument("--two-nodes", action="store_true", help="also a two-node cluster (root, iproute2)")
    parser.add_argument("--measure-at", help=argparse.SUPPRESS)  # inside the cluster: one run, JSON out
    args = parser.parse_args()
    config = config_for(args.params, args.samples)
    if args.measure_at:
        executor = ExecutorParams(kind="ray", address=args.measure_at, workers=2)
        print(json.dumps(measure(config, 2, executor)))
        return
    runs = {
        "processes, 2 workers": measure(config, 2, ExecutorParams()),
        "ray local, 2 CPUs": measure(config, 2, ExecutorParams(kind="ray")),
        "ray local, 1 CPU": measure(config, 1, ExecutorParams(kind="ray")),
    }
    if args.two_nodes:
        runs["ray, two nodes x 1 CPU"] = two_node_run(args.params, args.samples)
    print(f"{'way':26s} {'samples':>7s} {'start-up s':>10s} {'steady seq/s':>12s}  content hash")
    for name, run in runs.items():
        rate, short = run["steady_per_s"], run["hash"][:16]
        print(f"{name:26s} {run['samples']:7d} {run['start_s']:10.1f} {rate:12.2f}  {short}")
    throughput = {name: run["steady_per_s"] for name, run in runs.items()}
    print(
        f"ray/processes (2 each): {throughput['ray local, 2 CPUs'] / throughput['processes, 2 workers']:.2f}"
    )
    if args.two_nodes:
        ratio = throughput["ray, two nodes x 1 CPU"] / throughput["ray local, 1 CPU"]
        print(f"two nodes/one node (1 CPU each): {ratio:.2f}")
    hashes = {run["hash"] for run in runs.values()}
    print("content hashes equal across executors" if len(hashes) == 1 else f"CONTENT DIFFERS: {hashes}")
    if len(hashes) != 1:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
