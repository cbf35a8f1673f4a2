"""The trainings one after another against side by side, as the train_sim stage runs them.

    python benchmarks/train_workers.py [--epochs 8] [--params params.yaml]

Trains every model of the params' ``train.models`` for ``--epochs`` epochs (the rest of the
``train`` block as it is) twice, into a temporary folder: one after another in this process
with torch's default threads (one per core: how the stage trained until 2026-12-18), then with
``train.workers`` processes at once, ``train.threads`` torch threads each (how it trains now).
Prints each way's wall time and their ratio, and each model's best val loss both ways (they
differ only by the thread count's float rounding). Needs the simulated shards
(`dvc repro render_sim`).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from pipeline.kernels import pin_cpu_kernels
from pipeline.params import read_block
from pipeline.shards.info import DatasetInfo
from pipeline.training.jobs import run_jobs, training_jobs
from pipeline.training.train_params import TrainParams


def timed_jobs(params: TrainParams, frames: int, root: Path, workers: int, threads: int) -> float:
    """Seconds to train every model of ``params`` into ``root``, ``workers`` at a time."""
    params = replace(params, output=str(root / "models"), live=str(root / "live"))
    jobs = training_jobs(params, list(params.models), frames)
    start = time.perf_counter()
    run_jobs(jobs, workers, threads)
    return time.perf_counter() - start


def best_scores(root: Path, kinds: list[str]) -> list[float]:
    """The best validation loss each model's card records."""
    cards = [json.loads((root / "models" / kind / "card.json").read_text()) for kind in kinds]
    return [float(card["best_score"]) for card in cards]


def main() -> None:
    pin_cpu_kernels()  # as the training stages do
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--epochs", type=int, default=8)
    args = parser.parse_args()
    params = replace(read_block(args.params, "train", TrainParams), epochs=args.epochs)
    frames = DatasetInfo.read(params.data).dimensions["frames"]
    kinds = [str(kind) for kind in params.models]
    workers, threads = params.workers, params.threads
    with tempfile.TemporaryDirectory(prefix="oksm-train-workers-") as folder:
        before, now = Path(folder) / "before", Path(folder) / "now"
        one_by_one = timed_jobs(params, frames, before, 1, 0)
        side_by_side = timed_jobs(params, frames, now, workers, threads)
        scores = best_scores(before, kinds), best_scores(now, kinds)
    print(f"\n{len(kinds)} models ({', '.join(kinds)}), {args.epochs} epochs each:")
    print(f"  one after another, torch's default threads: {one_by_one:7.1f} s")
    print(f"  {workers} at a time, {threads} thread(s) each:        {side_by_side:7.1f} s")
    print(f"  ratio: {one_by_one / side_by_side:.2f}x faster side by side")
    for kind, first, second in zip(kinds, *scores, strict=True):
        print(f"  {kind}: best val loss {first:.4f} one by one, {second:.4f} side by side")


if __name__ == "__main__":
    main()
