"""DVC stage finetune: Pokenet trained on the simulated shards, fine-tuned on the recordings'.

Reads params ``finetune``; starts from ``models/sim/pokenet/model.pt``, trains on
``data/shards/real`` train (val picks the best epoch); writes ``models/real/pokenet`` (model,
card) and the curves to ``dvclive/finetune``.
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
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    params = load_params(args.params, "finetune")
    frames = int(load_params(args.params, "render_sim")["frames"])
    run(params, "pokenet", frames, str(params["init"]), Path(params["output"]), Path(params["live"]))


if __name__ == "__main__":
    main()
