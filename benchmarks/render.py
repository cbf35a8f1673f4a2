"""Simulated-demonstration throughput per core, for each render back-end and SAPIEN shader, side by side.

    python benchmarks/render.py [--samples 24] [--width 320 --height 240 --points 1024]

Each back-end (SAPIEN with its ``minimal`` shader, the default, and with its ``default`` PBR
shader; Open3D) runs in its own process pinned to one CPU core (software Vulkan and Open3D are
limited to one thread too), renders the same samples (a mix of all procedural categories and
the PartNet-Mobility objects on disk) after one warm-up sample, then shards them. Prints
sequences per second per core and the share of time in building, rendering, sampling and
writing. Goal: >= 2 sequences/s/core at 320x240 with 1024 points.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pipeline.params import realdata_root

GOAL = 2.0
REPO = Path(__file__).resolve().parents[1]
PARTNET = REPO / realdata_root(REPO / "params.yaml") / "partnet_mobility"


#: Benchmark name -> (back-end, camera shader); Open3D ignores the shader.
VARIANTS = {
    "sapien": ("sapien", "minimal"),
    "sapien-pbr": ("sapien", "default"),
    "open3d": ("open3d", "minimal"),
}


def child(variant: str, samples: int, width: int, height: int, points: int) -> dict[str, float]:
    """Run inside the pinned process: render, sample and write ``samples`` sequences."""
    from pipeline.shards import DatasetWriter, Provenance
    from pipeline.sim import partnet
    from pipeline.sim.camera import CameraConfig
    from pipeline.sim.procedural import CATEGORIES
    from pipeline.sim.render import make_renderer
    from pipeline.sim.sample import SampleSettings, SampleTask, render_sample

    backend, shader = VARIANTS[variant]
    settings = SampleSettings(points=points, camera=CameraConfig(width=width, height=height, shader=shader))
    folders = partnet.find_objects([PARTNET])
    tasks = []
    for k in range(samples + 1):
        if folders and k % 4 == 3:
            folder = folders[k % len(folders)]
            tasks.append(SampleTask(f"p{k}", partnet.category_of(folder), "partnet", k, "train", str(folder)))
        else:
            category = sorted(CATEGORIES)[k % len(CATEGORIES)]
            tasks.append(SampleTask(f"s{k}", category, "procedural", k, "train"))
    renderer = make_renderer(backend)
    with tempfile.TemporaryDirectory(prefix="oksm-render-bench-") as work:  # removed after
        workdir = Path(work)
        render_sample(tasks[0], settings, renderer, workdir)  # warm-up: renderer start-up is not per sequence
        totals = {"build": 0.0, "render": 0.0, "sample": 0.0}
        rows = []
        for task in tasks[1:]:
            sample = render_sample(task, settings, renderer, workdir)
            rows.append(sample.row)
            for key in totals:
                totals[key] += getattr(sample.timings, key)
        start = time.perf_counter()
        with DatasetWriter(
            workdir / "data", "sequence", {"frames": 12, "points": points}, Provenance()
        ) as writer:
            for row in rows:
                writer.write_rows("train", [row])
        totals["write"] = time.perf_counter() - start
    return totals


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--samples", type=int, default=24)
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    parser.add_argument("--points", type=int, default=1024)
    parser.add_argument("--child", choices=sorted(VARIANTS), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
        print(json.dumps(child(args.child, args.samples, args.width, args.height, args.points)))
        return
    print(
        f"{args.samples} sequences, {args.width}x{args.height}, {args.points} points, 12 frames, 1 core each"
    )
    single = {**os.environ, "LP_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "TBB_NUM_THREADS": "1"}
    rates = {}
    header = f"{'back-end':<10} {'seq/s/core':>10} {'build':>7} {'render':>7} {'sample':>7} {'write':>7}"
    lines = []
    for backend in VARIANTS:
        command = [sys.executable, __file__, "--child", backend, *sys.argv[1:]]
        result = subprocess.run(command, capture_output=True, text=True, env=single)
        if result.returncode != 0:
            lines.append(f"{backend:<10} failed: {result.stderr.strip().splitlines()[-1:]}")
            continue
        totals = json.loads(result.stdout.strip().splitlines()[-1])
        seconds = sum(totals.values())
        rates[backend] = args.samples / seconds
        shares = " ".join(
            f"{100 * totals[k] / seconds:6.1f}%" for k in ("build", "render", "sample", "write")
        )
        lines.append(f"{backend:<10} {rates[backend]:>10.2f} {shares}")
    print(header, *lines, sep="\n")
    for name in ("sapien-pbr", "open3d"):
        if "sapien" in rates and name in rates:
            print(f"ratio sapien/{name}: {rates['sapien'] / rates[name]:.2f}")
    for backend, rate in rates.items():
        print(
            f"{backend}: {'meets' if rate >= GOAL else 'misses'} the goal of {GOAL} seq/s/core ({rate:.2f})"
        )


if __name__ == "__main__":
    main()
