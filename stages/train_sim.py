"""DVC stage train_sim (one per model: pokenet, gru, screwnet): a model on the simulated shards.

Reads params ``train``; trains on ``data/shards/sim`` train (val picks the best epoch) and
writes ``models/sim/<model>/{model.pt, card.json, card.md}`` and the curves through dvclive
to ``dvclive/train/<model>`` (``dvc plots show`` draws them).
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from pipeline.models.job import run
from pipeline.params import load_params


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--model", required=True, choices=["pokenet", "gru", "screwnet"])
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    params = load_params(args.params, "train")
    frames = int(load_params(args.params, "render_sim")["frames"])
    run(
        params,
        args.model,
        frames,
        None,
        Path(params["output"]) / args.model,
        Path(params["live"]) / args.model,
    )


if __name__ == "__main__":
    main()
