"""Training and inference speed of the models, and the data loader against the model.

    python benchmarks/train.py [--data data/shards/sim] [--batches 20]

Prints, for each model: training samples per second (forward, backward, step); the loader's
throughput alone (shard stream, targets, point subset, augmentation) against what the model
consumes, as a ratio (goal >= 3: the loader is never the bottleneck); and inference
milliseconds per sequence at batch 1 on the CPU (goal <= 20 ms). Needs the simulated shards
(`dvc repro render_sim`).
"""

from __future__ import annotations

import argparse
import time

import torch

from pipeline.models.augment import AugmentConfig, augment
from pipeline.models.losses import LossWeights, loss_terms, total_loss
from pipeline.models.networks import build_model
from pipeline.models.targets import Batch, take_points
from pipeline.models.train import TrainConfig, batches, iterate_batches

LOADER_GOAL, INFERENCE_GOAL_MS = 3.0, 20.0


def loader_rate(data: str, config: TrainConfig, count: int) -> tuple[float, list[Batch]]:
    """Samples per second of the loader alone, and the batches it made."""
    generator = torch.Generator().manual_seed(0)
    made: list[Batch] = []
    samples = 0
    start = time.perf_counter()
    while len(made) < count:
        for batch in iterate_batches(batches(data, "train", config.batch_size, True, len(made))):
            batch = augment(take_points(batch, config.points, generator), config.augment, generator)
            made.append(batch)
            samples += batch.points.shape[0]
            if len(made) >= count:
                break
    return samples / (time.perf_counter() - start), made


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--data", default="data/shards/sim")
    parser.add_argument("--batches", type=int, default=20)
    args = parser.parse_args()
    torch.manual_seed(0)
    config = TrainConfig(augment=AugmentConfig())
    loading, made = loader_rate(args.data, config, args.batches)
    frames = made[0].points.shape[1]
    threads = torch.get_num_threads()
    print(f"batch {config.batch_size}, {config.points} points per frame, {frames} frames, {threads} threads")
    print(f"loader alone: {loading:.0f} samples/s")
    print(f"{'model':<10} {'train samples/s':>16} {'loader/model':>13} {'infer ms/seq':>13}")
    worst_ratio, worst_ms = float("inf"), 0.0
    for kind in ("pokenet", "gru", "screwnet"):
        model = build_model(kind, frames)
        optimiser = torch.optim.AdamW(model.parameters())
        samples = 0
        start = time.perf_counter()
        for batch in made:
            loss = total_loss(loss_terms(model(batch.points), batch), LossWeights())
            optimiser.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            optimiser.step()
            samples += batch.points.shape[0]
        training = samples / (time.perf_counter() - start)
        model.eval()
        one = made[0].points[:1]
        with torch.no_grad():
            for _ in range(5):
                model(one)
            start = time.perf_counter()
            runs = 50
            for _ in range(runs):
                model(one)
        ms = (time.perf_counter() - start) / runs * 1000
        worst_ratio, worst_ms = min(worst_ratio, loading / training), max(worst_ms, ms)
        print(f"{kind:<10} {training:16.0f} {loading / training:13.1f} {ms:13.1f}")
    print(f"loader/model: worst {worst_ratio:.1f} (goal >= {LOADER_GOAL})")
    print(f"inference at batch 1: worst {worst_ms:.1f} ms per sequence (goal <= {INFERENCE_GOAL_MS})")


if __name__ == "__main__":
    main()
