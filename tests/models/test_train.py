"""The training loop as a person watching it sees it."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from pipeline.models.networks import build_model
from pipeline.models.train import TrainConfig, train
from pipeline.shards import DatasetWriter, Provenance
from tests.shards.helpers import DIMS, sample_rows


def test_the_progress_bar_shows_the_loss_at_its_own_pace_not_on_every_step(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    provenance = Provenance(inputs={}, params={}, git_commit="test")
    with DatasetWriter(tmp_path, "sequence", DIMS, provenance) as writer:
        writer.write_rows("train", sample_rows(16, seed=1))
    torch.manual_seed(0)
    config = TrainConfig(model="pokenet", epochs=15, batch_size=4, points=16)  # 60 steps
    train(build_model("pokenet", 12, ("first",), encoder=(16, 16)), config, tmp_path, None, label="tiny")
    drawn = [line for line in capsys.readouterr().err.replace("\r", "\n").splitlines() if "tiny" in line]
    assert drawn and "60/60" in drawn[-1] and "loss=" in drawn[-1]  # the final state, with the loss
    assert len(drawn) < 15  # a refresh a step would draw 60 or more
