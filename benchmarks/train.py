"""Training and inference speed of the models, and the data loader against the model.

    python benchmarks/train.py [--data data/shards/sim] [--batches 40] [--params params.yaml]

Prints, for each model (batch, points and motion cues from the params' ``train`` block):
training samples per second (forward, backward, step), timed after a warm-up step; the
loader's throughput alone (shard stream, targets, point subset, augmentation) against what
the model consumes, as a ratio (goal >= 3: the loader is never the bottleneck), timed after
the first epoch as training reads it (that epoch decodes the shards into the params'
``cache_mb``; its own rate is printed too); and inference
milliseconds per sequence at batch 1 on the CPU (goal <= 20 ms), the model alone and with
the input's preparation (object frame, front estimate, normalisation: ``make_batch``, the
front estimated as for a raw recording since the row's stored ``front_yaw`` is left out), and
as the evaluate stage scores a sample (``predict`` with the params' ``evaluate.draws`` and
``evaluate.mirror``: that many views of the sample in one batch, the OKSMs made from them,
and the turn check on its object frame).
Last, the PointNet pooling's forward and backward pass with ``amax`` (what the encoder used
until 2026-12-18) against ``max`` (what it uses now), side by side on Pokenet's per-point
features of one batch (reports/timings.md, "Training benchmark, by date"); and Pokenet's training rate
with the per-point MLP of before (64, 128, 256) against the params' ``encoder``, side by side.
Needs the simulated shards (`dvc repro render_sim`).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from pipeline.geometry.front import sequence_front_yaw
from pipeline.kernels import pin_cpu_kernels
from pipeline.networks.architectures import build_model, with_motion
from pipeline.networks.augment import augment
from pipeline.networks.losses import LossWeights, loss_terms, total_loss
from pipeline.networks.nearest import nearest_points
from pipeline.networks.predict import predict
from pipeline.networks.targets import BATCH_COLUMNS, Batch, make_batch, object_frame, take_points
from pipeline.params import load_params, read_block
from pipeline.refinement.refine import Refinement
from pipeline.shards.torch_dataset import ShardStream
from pipeline.training.jobs import new_model
from pipeline.training.loop import TrainConfig, batches, iterate_batches
from pipeline.training.train_params import TrainParams

LOADER_GOAL, INFERENCE_GOAL_MS = 3.0, 20.0


def loader_rate(stream: ShardStream, config: TrainConfig, count: int) -> tuple[float, list[Batch]]:
    """Samples per second of the loader alone over ``count`` batches of ``stream`` (epoch after
    epoch, as training reads it), and the batches it made."""
    generator = torch.Generator().manual_seed(0)
    made: list[Batch] = []
    samples, epoch = 0, 0
    start = time.perf_counter()
    while len(made) < count:
        stream.set_epoch(epoch)
        for batch in iterate_batches(stream):
            batch = augment(take_points(batch, config.points, generator), config.augment, generator)
            made.append(batch)
            samples += batch.points.shape[0]
            if len(made) >= count:
                break
        epoch += 1
    return samples / (time.perf_counter() - start), made


def training_rate(model: torch.nn.Module, made: list[Batch]) -> float:
    """Training samples per second of ``model`` over the batches ``made`` (forward, backward,
    step), the first step left out as a warm-up (allocations, first kernels)."""
    optimiser = torch.optim.AdamW(model.parameters())
    samples, start = 0, time.perf_counter()
    for step, batch in enumerate(made):
        if step == 1:
            samples, start = 0, time.perf_counter()
        loss = total_loss(loss_terms(model(batch.points, batch.anchors), batch), LossWeights())
        optimiser.zero_grad()
        loss.backward()  # type: ignore[no-untyped-call]
        optimiser.step()
        samples += batch.points.shape[0]
    return samples / (time.perf_counter() - start)


def pooling_ms(features: torch.Tensor, use_max: bool, runs: int = 20) -> float:
    """Milliseconds of the max over the points, forward and backward, of (M, N, C) ``features``:
    ``amax`` masks every point by equality in its backward, ``max`` keeps the winning indices."""
    features = features.detach().requires_grad_(True)
    elapsed = 0.0
    for run in range(runs + 3):  # three warm-up passes
        start = time.perf_counter()
        pooled = features.max(dim=1).values if use_max else features.amax(dim=1)
        pooled.sum().backward()  # type: ignore[no-untyped-call]
        if run >= 3:
            elapsed += time.perf_counter() - start
        features.grad = None
    return elapsed / runs * 1000


#: The per-point MLP the default encoder is timed against: each layer twice as wide.
WIDER_ENCODER = (64, 128, 256)


def main() -> None:
    pin_cpu_kernels()  # as the training stages do
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--data", default="data/shards/sim")
    parser.add_argument("--batches", type=int, default=40)
    parser.add_argument("--params", default="params.yaml", help="its train block: batch, points, motion cues")
    args = parser.parse_args()
    torch.manual_seed(0)
    params = read_block(args.params, "train", TrainParams)
    config = params.train_config("pokenet")  # batch, points and augmentation are the same for all
    loaded: dict[tuple[str, ...], tuple[float, float, list[Batch]]] = {}

    def batches_for(kind: str) -> tuple[float, float, list[Batch]]:
        """The loader's rates in and after the first epoch, and its batches, for ``kind``'s cues
        (their nearest points in the whole frames found as the shards are decoded)."""
        anchored = params.cues(kind) if params.dense_cues else ()
        if anchored not in loaded:
            train = batches(args.data, "train", config.batch_size, True, 0, config.cache_mb, cues=anchored)
            decoding, _ = loader_rate(
                train, config, len(train)
            )  # the first epoch decodes (and fills the cache)
            loaded[anchored] = (decoding, *loader_rate(train, config, args.batches))
        return loaded[anchored]

    cues = params.cues("pokenet")
    decoding, loading, made = batches_for("pokenet")
    frames = made[0].points.shape[1]
    threads = torch.get_num_threads()
    print(f"batch {config.batch_size}, {config.points} points per frame, {frames} frames, {threads} threads")
    print(
        f"loader alone: {loading:.0f} samples/s after the first epoch (cache {config.cache_mb:.0f} MB), "
        f"{decoding:.0f} in it"
    )
    scoring = load_params(args.params, "evaluate")
    draws, mirror = int(scoring["draws"]), bool(scoring["mirror"])
    views = draws * (2 if mirror else 1)
    header = ("model", "train samples/s", "loader/model", "infer ms/seq", "+ input", f"{views} views")
    print("{:<10} {:>16} {:>13} {:>13} {:>8} {:>9}".format(*header))
    # Raw and unprepared, without its stored front: every call estimates the front again.
    stream = ShardStream(
        args.data, "test", columns=[c for c in BATCH_COLUMNS if c != "front_yaw"], batch_size=1
    )
    row = next(iter(stream))
    raw, pose = np.asarray(row["points"], np.float32), np.asarray(row["camera_pose"])
    cloud = raw[0].astype(np.float64)  # the one sample of the batch
    worst_ratio, worst_ms = float("inf"), 0.0
    encoder = params.encoder
    for kind in ("pokenet", "gru", "screwnet"):
        model = new_model(params, kind, frames)
        _, loading, own = batches_for(kind)
        anchored = params.cues(kind) if params.dense_cues else ()
        training = training_rate(model, own)
        model.eval()
        one, one_anchors = own[0].points[:1], None if own[0].anchors is None else own[0].anchors[:1]
        with torch.no_grad():
            for _ in range(5):
                model(one, one_anchors)
            start = time.perf_counter()
            runs = 50
            for _ in range(runs):
                model(one, one_anchors)
        ms = (time.perf_counter() - start) / runs * 1000
        with torch.no_grad():
            start = time.perf_counter()
            for _ in range(runs):
                whole = make_batch(row)
                seen = take_points(whole, config.points, torch.Generator()).points
                model(seen, nearest_points(seen, whole.points, anchored) if anchored else None)
        full_ms = (time.perf_counter() - start) / runs * 1000
        start = time.perf_counter()
        names = (["a"], ["?"], ["prediction"])  # object, category, source: not read by the model
        for _ in range(runs):  # as ``oksm predict``: the front estimated once, for model and refinement
            yaw = sequence_front_yaw(raw[0], pose[0])
            oksm = predict(
                model, raw, *names, config.points, None, pose, np.array([yaw]), draws=draws, mirror=mirror
            )[0]
            Refinement().apply(oksm, cloud, object_frame(pose.reshape(4, 4), cloud, yaw))
        scored_ms = (time.perf_counter() - start) / runs * 1000
        worst_ratio, worst_ms = min(worst_ratio, loading / training), max(worst_ms, full_ms)
        rates = f"{kind:<10} {training:16.0f} {loading / training:13.1f}"
        print(f"{rates} {ms:13.1f} {full_ms:8.1f} {scored_ms:9.1f}")
    print(f"loader/model: worst {worst_ratio:.1f} (goal >= {LOADER_GOAL})")
    print(f"inference at batch 1 with its input: worst {worst_ms:.1f} ms (goal <= {INFERENCE_GOAL_MS})")
    per_point = build_model("pokenet", frames, cues, encoder=encoder).get_submodule("encoder.mlp")
    with torch.no_grad():  # Pokenet's per-point features of the first batch, before pooling
        features = per_point(with_motion(made[0].points, cues, anchors=made[0].anchors).flatten(0, 1))
    clouds, points, channels = features.shape
    with_max, with_amax = pooling_ms(features, True), pooling_ms(features, False)
    print(
        f"pooling over {points} points x {channels} channels, {clouds} clouds, forward + backward: "
        f"amax {with_amax:.1f} ms, max {with_max:.1f} ms (the encoder's, {with_amax / with_max:.1f}x faster)"
    )
    if encoder != WIDER_ENCODER:
        torch.manual_seed(0)
        wider = training_rate(
            build_model("pokenet", frames, cues, encoder=WIDER_ENCODER, dense_cues=params.dense_cues), made
        )
        torch.manual_seed(0)
        narrow = training_rate(
            build_model("pokenet", frames, cues, encoder=encoder, dense_cues=params.dense_cues), made
        )
        print(
            f"Pokenet's per-point MLP {list(WIDER_ENCODER)} against {list(encoder)} (train.encoder): "
            f"{wider:.0f} against {narrow:.0f} samples/s ({narrow / wider:.2f}x)"
        )


if __name__ == "__main__":
    main()
