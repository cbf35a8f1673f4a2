"""Training jobs as the train_sim stage runs them: side by side or one after another."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import torch

from pipeline.params import read_block
from pipeline.shards import DatasetWriter, Provenance
from pipeline.training.jobs import run_jobs, training_jobs
from pipeline.training.loop import load_checkpoint
from pipeline.training.train_params import TrainParams
from tests.conftest import REPO
from tests.shards.helpers import DIMS, sample_rows


def _shards(root: Path) -> Path:
    provenance = Provenance(inputs={}, params={}, git_commit="test")
    with DatasetWriter(root, "sequence", DIMS, provenance) as writer:
        writer.write_rows("train", sample_rows(24, seed=1))
        writer.write_rows("val", sample_rows(6, seed=2, start=24))
    return root


def _train(params: TrainParams, root: Path, workers: int) -> dict[str, dict[str, torch.Tensor]]:
    kinds = ("pokenet", "gru")
    jobs = training_jobs(replace(params, output=str(root / "models"), live=str(root / "live")), kinds, 12)
    run_jobs(jobs, workers, threads=1)
    return {kind: load_checkpoint(root / "models" / kind / "model.pt")[0].state_dict() for kind in kinds}


def test_models_trained_side_by_side_are_those_trained_one_after_another(tmp_path: Path) -> None:
    params = read_block(REPO / "params.yaml", "train", TrainParams)
    params = replace(
        params, data=str(_shards(tmp_path / "sim")), epochs=2, batch_size=8, points=32, cache_mb=0
    )
    threads = torch.get_num_threads()
    try:
        alone = _train(params, tmp_path / "one_by_one", workers=1)  # in this process
    finally:
        torch.set_num_threads(threads)  # run_jobs set this process's threads to 1
    together = _train(params, tmp_path / "side_by_side", workers=2)  # two spawned processes
    for kind, weights in alone.items():
        assert weights.keys() == together[kind].keys()
        for name, tensor in weights.items():
            assert torch.equal(tensor, together[kind][name]), (kind, name)
    for kind in alone:
        assert (tmp_path / "side_by_side" / "models" / kind / "card.json").is_file()
        assert (tmp_path / "side_by_side" / "live" / kind / "metrics.json").is_file()
