"""DVC stage train_sim: Pokenet and its baselines on the simulated shards.

Reads params ``train``; trains every model of ``train.models`` (or those ``--model`` names) on
``data/shards/sim`` train (val picks the best epoch), ``train.workers`` at a time with
``train.threads`` torch threads each, and writes ``models/sim/<model>/{model.pt, card.json,
card.md}`` and the curves through dvclive to ``dvclive/train/<model>`` (``dvc plots show``
draws them). Under ``torchrun --nproc-per-node N stages/train_sim.py`` the models train one
after another, each data-parallel over the N ranks (``pipeline/training/distributed.py``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pipeline.shards.info import DatasetInfo
from pipeline.stage import open_stage
from pipeline.training.distributed import ranks_from_environment, start_group, stop_group
from pipeline.training.jobs import run, run_jobs, set_threads, training_jobs
from pipeline.training.train_params import MODELS, TrainParams
from pipeline.workers.executor import read_executor


def _arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", action="append", choices=MODELS, help="train only this one (repeatable)")


def main() -> None:
    stage = open_stage("train", __doc__, pins_torch=True, add_arguments=_arguments)
    params = stage.typed(TrainParams)
    frames = DatasetInfo.read(Path(params.data)).dimensions["frames"]
    kinds = stage.args.model or list(params.models)
    missing = [kind for kind in kinds if kind not in params.motion_cues]
    if missing:
        raise SystemExit(f"{stage.args.params}: train.motion_cues names no cues for {missing}")
    jobs = training_jobs(params, kinds, frames)
    ranks = ranks_from_environment()
    if ranks.world == 1:
        run_jobs(jobs, params.workers, params.threads, read_executor(stage.args.params))
        return
    set_threads(params.threads)
    start_group(ranks)
    try:
        for job in jobs:
            run(job.params, job.kind, job.frames, None, job.output, job.live_dir, ranks=ranks)
    finally:
        stop_group()


if __name__ == "__main__":
    main()
