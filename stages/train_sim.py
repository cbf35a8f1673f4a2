"""DVC stage train_sim: Pokenet and its baselines on the simulated shards.

Reads params ``train``; trains every model of ``train.models`` (or those ``--model`` names) on
``data/shards/sim`` train (val picks the best epoch), ``train.workers`` at a time with
``train.threads`` torch threads each, and writes ``models/sim/<model>/{model.pt, card.json,
card.md}`` and the curves through dvclive to ``dvclive/train/<model>`` (``dvc plots show``
draws them).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pipeline.shards.info import DatasetInfo
from pipeline.stage import open_stage
from pipeline.training.jobs import run_jobs, training_jobs
from pipeline.training.train_params import MODELS, TrainParams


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
    run_jobs(training_jobs(params, kinds, frames), params.workers, params.threads)


if __name__ == "__main__":
    main()
