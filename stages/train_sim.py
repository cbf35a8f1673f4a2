"""DVC stage train_sim: Pokenet and its baselines on the simulated shards.

Reads params ``train``; trains every model of ``train.models`` (or those ``--model`` names) on
``data/shards/sim`` train (val picks the best epoch), ``train.workers`` at a time with
``train.threads`` torch threads each, and writes ``models/sim/<model>/{model.pt, card.json,
card.md}`` and the curves through dvclive to ``dvclive/train/<model>`` (``dvc plots show``
draws them).
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from pipeline.models.job import run_jobs, training_jobs
from pipeline.params import load_params

KINDS = ("pokenet", "gru", "screwnet")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--model", action="append", choices=KINDS, help="train only this one (repeatable)")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    params = load_params(args.params, "train")
    frames = int(load_params(args.params, "render_sim")["frames"])
    kinds = args.model or [str(kind) for kind in params["models"]]
    unknown = sorted(set(kinds) - set(KINDS))
    if unknown:
        raise SystemExit(f"{args.params}: train.models names unknown models {unknown}; known: {list(KINDS)}")
    jobs = training_jobs(params, kinds, frames, Path(params["output"]), Path(params["live"]))
    run_jobs(jobs, int(params.get("workers", 1)), int(params.get("threads", 0)))


if __name__ == "__main__":
    main()
