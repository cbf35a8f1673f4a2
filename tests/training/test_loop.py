"""The training loop as a person watching it sees it."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from pipeline.networks.architectures import build_model
from pipeline.networks.losses import LossWeights
from pipeline.networks.targets import (
    BATCH_COLUMNS,
    Batch,
    concat_batches,
    make_batch,
    take_points,
    with_nearest,
)
from pipeline.shards import DatasetWriter, Provenance, open_dataset
from pipeline.shards.torch_dataset import ShardStream
from pipeline.training.loop import TrainConfig, batches, evaluate_loss, iterate_batches, train
from tests.shards.helpers import DIMS, sample_rows


def _tiny_dataset(root: Path) -> Path:
    """A train split of 16 generated sequences under ``root``."""
    provenance = Provenance(inputs={}, params={}, git_commit="test")
    with DatasetWriter(root, "sequence", DIMS, provenance) as writer:
        writer.write_rows("train", sample_rows(16, seed=1))
    return root


def _tiny_model() -> torch.nn.Module:
    """A small Pokenet, its weights seeded by 0."""
    torch.manual_seed(0)
    return build_model("pokenet", 12, ("first",), encoder=(16, 16))


def test_the_progress_bar_shows_the_loss_at_its_own_pace_not_on_every_step(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = TrainConfig(model="pokenet", epochs=15, batch_size=4, points=16)  # 60 steps
    train(_tiny_model(), config, _tiny_dataset(tmp_path), None, label="tiny")
    drawn = [line for line in capsys.readouterr().err.replace("\r", "\n").splitlines() if "tiny" in line]
    assert drawn and "60/60" in drawn[-1] and "loss=" in drawn[-1]  # the final state, with the loss
    assert len(drawn) < 15  # a refresh a step would draw 60 or more


def test_an_average_of_the_weights_is_what_training_keeps(tmp_path: Path) -> None:
    data = _tiny_dataset(tmp_path)

    def trained(ema_decay: float) -> dict[str, torch.Tensor]:
        # one epoch of four steps, so that the kept weights are the last ones whatever the losses
        config = TrainConfig(model="pokenet", epochs=1, batch_size=4, points=16, ema_decay=ema_decay)
        return {k: v.clone() for k, v in train(_tiny_model(), config, data, None)[0].state_dict().items()}

    initial = _tiny_model().state_dict()
    raw, slow, quick = trained(0.0), trained(0.999999), trained(0.5)

    def moved(state: dict[str, torch.Tensor]) -> float:
        return sum(float((state[k].float() - initial[k].float()).norm()) for k in initial)

    # A decay near 1 keeps about the weights after the first step (the average's start), so
    # they moved from the initial ones far less than the four steps of raw training did;
    # a decay of 0.5 follows the raw weights, a step behind.
    assert moved(slow) < 0.5 * moved(raw)
    assert moved(slow) < moved(quick) < 1.5 * moved(raw)
    assert any(not torch.equal(raw[k], quick[k]) for k in raw)


def test_replayed_samples_are_learnt_beside_the_fine_tuning_data(tmp_path: Path) -> None:
    data = _tiny_dataset(tmp_path / "recordings")
    provenance = Provenance(inputs={}, params={}, git_commit="test")
    sim_rows = sample_rows(16, seed=2)
    for row in sim_rows:  # what the fine-tuning data never shows: every axis along y
        for joint in row["oksm"]["joints"]:
            joint["direction"] = [0.0, 1.0, 0.0]
    with DatasetWriter(tmp_path / "sim", "sequence", DIMS, provenance) as writer:
        writer.write_rows("train", sim_rows)
    config = TrainConfig(model="pokenet", epochs=5, batch_size=4, points=16, replay_batch=4)
    replayed = train(_tiny_model(), config, data, None, replay_root=tmp_path / "sim")[0]
    alone = train(_tiny_model(), config, data, None)[0]  # no replay root: the recordings alone
    again = train(_tiny_model(), config, data, None, replay_root=tmp_path / "sim")[0]
    on_sim = batches(tmp_path / "sim", "train", 16, False, 0)
    weights = LossWeights()
    replayed_deg = evaluate_loss(replayed, on_sim, weights, 16)["direction_deg"]
    assert replayed_deg < evaluate_loss(alone, on_sim, weights, 16)["direction_deg"] - 10.0
    assert evaluate_loss(again, on_sim, weights, 16)["direction_deg"] == replayed_deg  # seeded, replay too


def test_two_batches_join_sample_by_sample(tmp_path: Path) -> None:
    stream = batches(_tiny_dataset(tmp_path), "train", 2, False, 0)
    first, second = next(iter(iterate_batches(stream))), next(iter(iterate_batches(stream)))
    second = Batch(**{**vars(second), "points": second.points + 1.0, "point_link": None})
    joined = concat_batches(first, second)
    assert joined.points.shape[0] == 4 and joined.directions.shape[0] == 4 and joined.point_link is None
    assert torch.equal(joined.points[2:], second.points) and torch.equal(joined.dof[:2], first.dof)
    # The nearest points of the whole frames join too, where both batches carry them.
    anchored = batches(tmp_path, "train", 2, False, 0, cues=("first",))
    first, second = (take_points(b, 8, torch.Generator()) for b in list(iterate_batches(anchored))[:2])
    joined = concat_batches(first, second)
    assert first.anchors is not None and second.anchors is not None and joined.anchors is not None
    assert first.anchors.shape == (2, 12, 8, 1, 3)
    assert torch.equal(joined.anchors, torch.cat([first.anchors, second.anchors]))
    assert concat_batches(first, Batch(**{**vars(second), "anchors": None})).anchors is None


def test_batches_prepared_once_per_row_group_are_those_made_of_their_rows(tmp_path: Path) -> None:
    """Training streams make each row group into inputs and targets once, as it is decoded
    (``targets.prepared``): every batch, of every epoch, is ``make_batch`` of its own rows."""
    root = _tiny_dataset(tmp_path)
    cues = ("first", "before")
    stream = batches(root, "train", 3, True, 5, cache_mb=100.0, cues=cues)
    rows = ShardStream(
        open_dataset(root, "train"),
        columns=BATCH_COLUMNS,
        batch_size=3,
        shuffle=True,
        seed=5,
        derive=with_nearest(cues),
    )
    for epoch in range(2):
        stream.set_epoch(epoch)
        rows.set_epoch(epoch)
        pairs = list(zip(iterate_batches(stream), rows, strict=True))
        assert len(pairs) == 6
        for batch, group in pairs:
            made = vars(make_batch(group))
            assert made["nearest"] is not None
            for name, value in vars(batch).items():
                assert (value is None) == (made[name] is None), name
                assert value is None or torch.equal(value, made[name]), name
