"""DVC stage finetune: Pokenet trained on the simulated shards, fine-tuned on the recordings'.

Reads params ``finetune``; starts from ``models/sim/pokenet/model.pt``, trains on
``data/shards/real`` train (val picks the best epoch); writes ``models/real/pokenet`` (model,
card) and the curves to ``dvclive/finetune``.
"""

from __future__ import annotations

from pathlib import Path

from pipeline.shards.info import DatasetInfo
from pipeline.stage import open_stage
from pipeline.training.jobs import run
from pipeline.training.train_params import FinetuneParams


def main() -> None:
    stage = open_stage("finetune", __doc__, pins_torch=True)
    params = stage.typed(FinetuneParams)
    frames = DatasetInfo.read(Path(params.data)).dimensions["frames"]
    run(params, "pokenet", frames, params.init, Path(params.output), Path(params.live))


if __name__ == "__main__":
    main()
