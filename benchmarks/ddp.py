"""Data-parallel training against one process, side by side in one run.

    python benchmarks/ddp.py [--epochs 1] [--params params.yaml]

Trains Pokenet as the params' ``train`` block says, for ``--epochs`` epochs of the simulated
train split, twice: one process with 2 torch threads, then ``torchrun`` with 2 ranks of 1
thread each (gloo on loopback; each rank half the batch). Prints each way's steps a second
(the training alone, without start-up) and their ratio. On CUDA (when present) both ways use
it. Needs the simulated shards (`dvc repro render_sim`).
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import torch

from pipeline.kernels import pin_cpu_kernels
from pipeline.params import read_block
from pipeline.shards.info import DatasetInfo
from pipeline.training.distributed import (
    Ranks,
    per_rank_batch,
    ranks_from_environment,
    start_group,
    stop_group,
)
from pipeline.training.jobs import new_model
from pipeline.training.loop import batches, device, train
from pipeline.training.train_params import TrainParams


def steps_per_second(params: Path, epochs: int, ranks: Ranks) -> tuple[float, int]:
    """Pokenet trained for ``epochs`` epochs as ``ranks``: steps a second and steps."""
    typed = read_block(params, "train", TrainParams)
    config = replace(typed.train_config("pokenet"), epochs=epochs)
    frames = DatasetInfo.read(Path(typed.data)).dimensions["frames"]
    torch.manual_seed(config.seed)
    model = new_model(typed, "pokenet", frames)
    start = time.perf_counter()
    train(model, config, typed.data, None, ranks=ranks)
    seconds = time.perf_counter() - start
    stream = batches(
        typed.data, "train", per_rank_batch(config.batch_size, ranks), True, config.seed, 0, ranks
    )
    steps = 0
    for epoch in range(epochs):  # the batches each rank took: the fewest any rank had, per epoch
        stream.set_epoch(epoch)
        steps += stream.common_batches()
    return steps / seconds, steps


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def main() -> None:
    layout = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=layout)
    parser.add_argument("--params", type=Path, default=Path("params.yaml"))
    parser.add_argument("--epochs", type=int, default=1)
    parser.add_argument("--rank-out", help=argparse.SUPPRESS)  # under torchrun: rank 0's figure, as JSON
    args = parser.parse_args()
    pin_cpu_kernels()
    if args.rank_out:
        torch.set_num_threads(1)
        ranks = ranks_from_environment()
        start_group(ranks)
        rate, steps = steps_per_second(args.params, args.epochs, ranks)
        stop_group()
        if ranks.leader:
            Path(args.rank_out).write_text(json.dumps({"rate": rate, "steps": steps}))
        return
    torch.set_num_threads(2)
    alone, steps = steps_per_second(args.params, args.epochs, Ranks())
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder, "rank0.json")
        env = {**os.environ, "GLOO_SOCKET_IFNAME": "lo", "OMP_NUM_THREADS": "1"}
        launch = [sys.executable, "-m", "torch.distributed.run", "--nnodes", "1", "--nproc-per-node", "2"]
        launch += ["--master-addr", "127.0.0.1", "--master-port", str(_free_port()), __file__]
        options = ["--params", str(args.params), "--epochs", str(args.epochs), "--rank-out", str(out)]
        subprocess.run([*launch, *options], env=env, check=True)
        ranked = json.loads(out.read_text())
    print(f"device {device()}, Pokenet, {args.epochs} epoch(s) of the simulated train split")
    print(f"one process, 2 threads, batch 16:     {alone:6.2f} steps/s ({steps} steps)")
    print(f"two ranks (gloo), 1 thread, batch 8:  {ranked['rate']:6.2f} steps/s ({ranked['steps']} steps)")
    print(f"two ranks / one process: {ranked['rate'] / alone:.2f}")


if __name__ == "__main__":
    main()
