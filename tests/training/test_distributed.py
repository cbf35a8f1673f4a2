"""Data-parallel training: ranks read disjoint row groups and stop together, and two ranks of
batch 8 under torchrun (gloo, loopback) end with the parameters of one process of batch 16."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import torch

from pipeline.networks.architectures import build_model
from pipeline.networks.augment import AugmentConfig
from pipeline.shards import DatasetWriter, Provenance
from pipeline.shards.torch_dataset import ShardStream
from pipeline.training.distributed import Ranks
from pipeline.training.loop import TrainConfig, train
from tests.conftest import REPO
from tests.shards.helpers import DIMS, sample_rows

#: No augmentation and every point: each rank's random draws then change nothing.
CONFIG = TrainConfig(
    model="pokenet",
    epochs=2,
    batch_size=16,
    points=64,
    augment=AugmentConfig(jitter=0.0, dropout=0.0, rotate_deg=0.0, mirror=0.0),
)

DRIVER = """
import sys, torch
from pipeline.kernels import pin_cpu_kernels
from pipeline.training.distributed import ranks_from_environment, start_group, stop_group
from pipeline.training.loop import train
from tests.training.test_distributed import CONFIG, tiny_model
pin_cpu_kernels()
torch.set_num_threads(1)
ranks = ranks_from_environment()
start_group(ranks)
model, _ = train(tiny_model(), CONFIG, sys.argv[1], None, ranks=ranks)
if ranks.leader:
    torch.save(model.state_dict(), sys.argv[2])
stop_group()
"""


def tiny_model() -> torch.nn.Module:
    """A small Pokenet without dropout, its weights seeded by 0."""
    torch.manual_seed(0)
    return build_model("pokenet", 12, ("first",), encoder=(16, 16), dropout=0.0)


def _dataset(root: Path) -> Path:
    """40 one-joint sequences (the ranks' batches then hold as many joints), row groups of 8."""
    rows = [row for row in sample_rows(60, seed=3) if row["category"] != "fridge"][:40]
    with DatasetWriter(root, "sequence", DIMS, Provenance(git_commit="ddp"), row_group_rows=8) as writer:
        writer.write_rows("train", rows)
    return root


def _ids(root: Path, rank: int | None) -> list[set[str]]:
    """The sample ids of each batch of rank ``rank`` of 2 (None: both side by side)."""
    stream = ShardStream(root, "train", columns=["sample_id"], batch_size=8, shuffle=True, rank=rank, world=2)
    return [set(batch["sample_id"]) for batch in stream]


def test_ranks_read_disjoint_row_groups_and_stop_together(tmp_path: Path) -> None:
    root = _dataset(tmp_path / "data")
    first, second = _ids(root, 0), _ids(root, 1)
    assert len(first) == len(second) == 2  # 5 row groups of 8: 3 and 2, both stop at 2
    mine, theirs = set().union(*first), set().union(*second)
    assert not mine & theirs and len(mine | theirs) == 32
    assert _ids(root, None) == [a | b for a, b in zip(first, second, strict=True)]


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def test_two_ranks_of_batch_8_train_what_one_process_of_batch_16_does(tmp_path: Path) -> None:
    data = _dataset(tmp_path / "data")
    driver = tmp_path / "driver.py"
    driver.write_text(DRIVER)
    saved = tmp_path / "ranks.pt"
    env = {**os.environ, "PYTHONPATH": str(REPO), "GLOO_SOCKET_IFNAME": "lo", "OMP_NUM_THREADS": "1"}
    launch = [sys.executable, "-m", "torch.distributed.run", "--nnodes", "1", "--nproc-per-node", "2"]
    launch += ["--master-addr", "127.0.0.1", "--master-port", str(_free_port())]
    run = subprocess.run(
        [*launch, str(driver), str(data), str(saved)],
        env=env,
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    distributed = torch.load(saved, weights_only=True)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # as each rank: the same float rounding
    try:
        alone = train(tiny_model(), CONFIG, data, None, ranks=Ranks.emulated(2))[0].state_dict()
    finally:
        torch.set_num_threads(threads)
    initial = tiny_model().state_dict()
    assert any(not torch.allclose(initial[k], alone[k]) for k in alone)  # it trained
    for name, value in alone.items():
        # 5e-5: the attention's key bias has a zero gradient but for rounding, which Adam scales
        # up to steps of about 1e-5; every other parameter agrees within 1e-6.
        torch.testing.assert_close(distributed[name], value, rtol=1e-4, atol=5e-5, msg=name)
