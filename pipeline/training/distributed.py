"""Data-parallel training with ``torch.distributed``: which rank this process is, its process
group (gloo on the CPU, NCCL on CUDA) and the model wrapped for gradient averaging.

``torchrun --nproc-per-node N stages/train_sim.py`` starts N ranks: each reads its share of
the shards' row groups (``ShardStream``'s ``rank`` and ``world``), a batch of
``batch_size / N``, and DDP averages the gradients, so a step sees the recipe's whole batch.
Rank 0 alone validates, logs to dvclive and writes the checkpoint. ``Ranks.emulated(N)`` trains
in one process what N ranks would (their batches side by side), e.g. to check a DDP run.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import torch
import torch.distributed as dist
from torch import nn


@dataclass(frozen=True)
class Ranks:
    """This process's place among the training ranks."""

    rank: int | None = 0
    """This process's rank; None: one process standing for all ``world`` ranks."""
    world: int = 1
    """Number of ranks."""

    @classmethod
    def emulated(cls, world: int) -> Ranks:
        """One process training what ``world`` ranks would."""
        return cls(None, world)

    @property
    def leader(self) -> bool:
        """Whether this process validates, logs and saves (rank 0, or the one emulating all)."""
        return not self.rank

    @property
    def distributed(self) -> bool:
        """Whether gradients are averaged with other processes."""
        return self.rank is not None and self.world > 1


#: A single process training alone.
ALONE = Ranks()


def ranks_from_environment() -> Ranks:
    """The ranks ``torchrun`` set (``RANK``, ``WORLD_SIZE``); a single process without them."""
    return Ranks(int(os.environ.get("RANK", "0")), int(os.environ.get("WORLD_SIZE", "1")))


def start_group(ranks: Ranks) -> None:
    """Join the process group of ``ranks`` (torchrun's ``MASTER_ADDR`` and ``MASTER_PORT``)."""
    if ranks.distributed and not dist.is_initialized():
        dist.init_process_group("nccl" if torch.cuda.is_available() else "gloo")


def stop_group() -> None:
    """Leave the process group, if one was joined."""
    if dist.is_initialized():
        dist.destroy_process_group()


def per_rank_batch(batch_size: int, ranks: Ranks) -> int:
    """Each rank's share of a step's batch; the recipe's batch must divide evenly."""
    if batch_size % ranks.world:
        raise ValueError(f"train.batch_size {batch_size} does not split over {ranks.world} ranks")
    return batch_size // ranks.world


def wrap(model: nn.Module, ranks: Ranks) -> nn.Module:
    """``model`` wrapped to average its gradients over the ranks (itself for one process)."""
    return nn.parallel.DistributedDataParallel(model) if ranks.distributed else model


def mean_over_ranks(value: float, ranks: Ranks) -> float:
    """``value`` averaged over the ranks (itself for one process)."""
    if not ranks.distributed:
        return value
    on = "cuda" if dist.get_backend() == "nccl" else "cpu"
    tensor = torch.tensor([value], dtype=torch.float64, device=on)
    dist.all_reduce(tensor)
    return float(tensor.item()) / ranks.world
