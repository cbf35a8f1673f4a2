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

from pipeline.models.job import run_jobs, training_jobs
from pipeline.stage import open_stage

KINDS = ("pokenet", "gru", "screwnet")


def _arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", action="append", choices=KINDS, help="train only this one (repeatable)")


def main() -> None:
    stage = open_stage("train", __doc__, pins_torch=True, add_arguments=_arguments)
    params, args = stage.params, stage.args
    frames = int(stage.block("render_sim")["frames"])
    kinds = args.model or [str(kind) for kind in params["models"]]
    unknown = sorted(set(kinds) - set(KINDS))
    if unknown:
        raise SystemExit(f"{args.params}: train.models names unknown models {unknown}; known: {list(KINDS)}")
    jobs = training_jobs(params, kinds, frames, Path(params["output"]), Path(params["live"]))
    run_jobs(jobs, int(params.get("workers", 1)), int(params.get("threads", 0)))


if __name__ == "__main__":
    main()
