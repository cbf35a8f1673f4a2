"""Training: AdamW, a warm-up then cosine schedule, gradient clipping, an exponential moving
average of the weights, seeded and deterministic on CPU, batches streamed from the shard store,
curves through dvclive, the best model on the validation split kept."""

from __future__ import annotations

import copy
import logging
import math
import pickle
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn
from torch.optim.swa_utils import AveragedModel, get_ema_multi_avg_fn
from tqdm import tqdm

from pipeline.networks.architectures import DEFAULT_CUES, PointNetEncoder, anchored_cues
from pipeline.networks.augment import AugmentConfig, augment
from pipeline.networks.losses import LossWeights, loss_terms, total_loss
from pipeline.networks.targets import (
    BATCH_COLUMNS,
    Batch,
    concat_batches,
    from_prepared,
    prepared,
    take_points,
)
from pipeline.shards.info import DatasetInfo
from pipeline.shards.reader import open_dataset
from pipeline.shards.torch_dataset import ShardStream
from pipeline.training.distributed import ALONE, Ranks, mean_over_ranks, per_rank_batch, wrap

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TrainConfig:
    """How a model is trained."""

    model: str = "pokenet"
    """pokenet, gru or screwnet."""
    epochs: int = 30
    """Passes over the training split."""
    batch_size: int = 16
    """Samples per step."""
    points: int = 128
    """Points per frame the model sees: a random subset of the shard's cloud (fresh each step
    in training, fixed by seed 0 in evaluation); an eighth of 1024 steps twice as fast as a
    quarter, and in a fixed time the extra steps fit positions better than the extra points."""
    learning_rate: float = 1e-3
    """Peak AdamW learning rate."""
    weight_decay: float = 1e-4
    """AdamW weight decay."""
    warmup_share: float = 0.05
    """Share of the steps spent warming the learning rate up (then cosine decay)."""
    clip_norm: float = 1.0
    """Gradients are clipped to this global norm."""
    seed: int = 0
    """Seeds the weights, the shuffle and the augmentations."""
    loss: LossWeights = field(default_factory=LossWeights)
    """λ of each loss term."""
    augment: AugmentConfig = field(default_factory=AugmentConfig)
    """Augmentations of the training batches."""
    cache_mb: float = 0.0
    """Decoded shards kept in memory across epochs, MB per split (train, val): the same batches,
    without the Parquet decode that is most of the loading time of a small split."""
    ema_decay: float = 0.0
    """Decay of an exponential moving average of the weights (torch's ``AveragedModel``), the
    weights that are validated and kept; 0 keeps the raw weights."""
    replay_batch: int = 0
    """Samples of the replay dataset's train split added to every step (``train``'s
    ``replay_root``): what the model learnt before, kept in view while it is fine-tuned."""


def device() -> torch.device:
    """CUDA when present, else the CPU."""
    return torch.device("cuda" if torch.cuda.is_available() else "cpu")


def batches(
    root: str | Path,
    split: str,
    batch_size: int,
    shuffle: bool,
    seed: int,
    cache_mb: float = 0.0,
    ranks: Ranks = ALONE,
    cues: Sequence[str] = (),
) -> ShardStream:
    """A stream of ``Batch`` objects from a split of a sequence dataset (``cache_mb``: see
    ``TrainConfig``), the row groups of ``ranks``; with ``cues``, the ``nearest`` points that
    each batch's ``anchors`` are made of. Each row group is made into inputs and targets once
    as it is decoded (``prepared``), and what the cache keeps."""
    return ShardStream(
        open_dataset(root, split),
        columns=BATCH_COLUMNS,
        batch_size=batch_size,
        shuffle=shuffle,
        seed=seed,
        transform=from_prepared,  # type: ignore[arg-type]
        derive=prepared(cues),
        cache_bytes=int(cache_mb * 1e6),
        rank=ranks.rank,
        world=ranks.world,
    )


def _split_or_none(
    root: str | Path | None, split: str, batch_size: int, cache_mb: float, cues: Sequence[str]
) -> ShardStream | None:
    """The split's stream, or None when the dataset has no such split (few recordings)."""
    if root is None or split not in DatasetInfo.read(Path(root)).splits:
        return None
    return batches(root, split, batch_size, False, 0, cache_mb, cues=cues)


def iterate_batches(stream: ShardStream) -> Iterator[Batch]:
    """Every ``Batch`` of ``stream``, in order."""
    yield from torch.utils.data.DataLoader(stream, batch_size=None, num_workers=0)


def endless_batches(stream: ShardStream, root: str | Path) -> Iterator[Batch]:
    """``stream``'s batches epoch after epoch, each epoch in its own shuffle; ValueError naming
    ``root`` when its split holds no sample."""
    if len(stream) == 0:
        raise ValueError(f"{root}: the replay's train split holds no sample")
    epoch = 0
    while True:
        stream.set_epoch(epoch)
        yield from iterate_batches(stream)
        epoch += 1


def evaluate_loss(
    model: nn.Module, stream: ShardStream, weights: LossWeights, points: int
) -> dict[str, float]:
    """Mean loss terms over a stream (no augmentation), and the mean direction error (deg)."""
    model.eval()
    generator = torch.Generator().manual_seed(0)
    sums: dict[str, float] = {}
    count, angles = 0, []
    with torch.no_grad():
        for batch in iterate_batches(stream):
            batch = take_points(batch, points, generator).to(device())
            prediction = model(batch.points, batch.anchors)
            terms = loss_terms(prediction, batch)
            size = batch.points.shape[0]
            for name, value in terms.items():
                sums[name] = sums.get(name, 0.0) + float(value) * size
            sums["loss"] = sums.get("loss", 0.0) + float(total_loss(terms, weights)) * size
            count += size
            unit = prediction.directions / prediction.directions.norm(dim=-1, keepdim=True).clamp_min(1e-6)
            cosine = (unit * batch.directions).sum(-1).abs().clamp(max=1.0)
            angles += torch.rad2deg(torch.acos(cosine))[batch.mask > 0].cpu().tolist()
    result = {name: value / max(count, 1) for name, value in sums.items()}
    result["direction_deg"] = float(np.mean(angles)) if angles else float("nan")
    return result


def train(
    model: nn.Module,
    config: TrainConfig,
    train_root: str | Path,
    val_root: str | Path | None,
    live: Any | None = None,
    label: str = "train",
    position: int = 0,
    ranks: Ranks = ALONE,
    replay_root: str | Path | None = None,
) -> tuple[nn.Module, dict[str, Any]]:
    """Train ``model`` on ``train_root``'s train split; returns the model that did best on the
    val split (on the training loss where there is no val split) and its history. With
    ``replay_root``, every step also takes ``config.replay_batch`` samples of its train split. Seeds the
    shuffle, augmentations and dropout; seed ``torch`` before building ``model`` for its
    initial weights to repeat too (``job.run`` does). The progress bar is labelled ``label``
    and drawn on line ``position``. Over several ``ranks`` (``distributed``), each takes its
    share of every batch; the leader alone validates, logs to ``live`` and draws the bar."""
    seed = config.seed + (ranks.rank or 0)  # each rank its own dropout and augmentations
    torch.manual_seed(seed)
    torch.use_deterministic_algorithms(True, warn_only=True)
    model.to(device())
    share = per_rank_batch(config.batch_size, ranks)
    cues = anchored_cues(model)
    train_stream = batches(train_root, "train", share, True, config.seed, config.cache_mb, ranks, cues)
    val_root = val_root if ranks.leader else None
    val_stream = _split_or_none(val_root, "val", config.batch_size, config.cache_mb, cues)
    replay = None
    if replay_root is not None and config.replay_batch > 0:
        replay_stream = batches(
            replay_root, "train", config.replay_batch, True, config.seed + 1, 0.0, ranks, cues
        )
        replay = endless_batches(replay_stream, replay_root)
    stepped = wrap(model, ranks)
    steps = max(1, config.epochs * len(train_stream))
    optimiser = torch.optim.AdamW(
        model.parameters(), lr=config.learning_rate, weight_decay=config.weight_decay
    )
    warmup = max(1, int(config.warmup_share * steps))
    schedule = torch.optim.lr_scheduler.LambdaLR(
        optimiser,
        lambda step: (
            min(1.0, (step + 1) / warmup)
            * 0.5
            * (1 + math.cos(math.pi * min(1.0, max(0, step - warmup) / max(1, steps - warmup))))
        ),
    )
    averaged = (
        AveragedModel(
            model,
            multi_avg_fn=get_ema_multi_avg_fn(config.ema_decay),  # type: ignore[no-untyped-call]
            use_buffers=True,
        )
        if config.ema_decay > 0
        else None
    )
    kept = model if averaged is None else averaged.module
    generator = torch.Generator().manual_seed(seed)
    best: tuple[float, dict[str, Any]] = (math.inf, {})
    history: list[dict[str, float]] = []
    progress = tqdm(
        total=steps, desc=label, unit="step", mininterval=2.0, position=position, disable=not ranks.leader
    )
    for epoch in range(config.epochs):
        model.train()
        train_stream.set_epoch(epoch)
        running, seen = 0.0, 0
        for batch in iterate_batches(train_stream):
            batch = take_points(batch, config.points, generator)
            if replay is not None:
                batch = concat_batches(batch, take_points(next(replay), config.points, generator))
            batch = augment(batch, config.augment, generator)
            batch = batch.to(device())
            loss = total_loss(loss_terms(stepped(batch.points, batch.anchors), batch), config.loss)
            optimiser.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            nn.utils.clip_grad_norm_(model.parameters(), config.clip_norm)
            optimiser.step()
            schedule.step()
            if averaged is not None:
                averaged.update_parameters(model)
            running, seen = running + float(loss.detach()), seen + 1
            progress.update(1)
            # refresh=False: drawn at the bar's own pace (mininterval), not on every step, which
            # wrote a line a step to the stage log (0.8 MB for the three default trainings)
            progress.set_postfix(epoch=epoch, loss=f"{running / seen:.3f}", refresh=False)
        record = {"epoch": float(epoch), "train_loss": mean_over_ranks(running / max(seen, 1), ranks)}
        if val_stream is not None:
            scores = evaluate_loss(kept, val_stream, config.loss, config.points)
            record.update(val_loss=scores["loss"], val_direction_deg=scores["direction_deg"])
        history.append(record)
        if live is not None and ranks.leader:
            for name, value in record.items():
                if name != "epoch":
                    live.log_metric(f"{label}/{name}", value)
            live.next_step()
        score = record.get("val_loss", record["train_loss"])
        if score < best[0]:
            best = (score, copy.deepcopy(kept.state_dict()))
    progress.close()
    model.load_state_dict(best[1])
    return model, {"history": history, "best_score": best[0], "config": asdict(config)}


def save_checkpoint(model: nn.Module, kind: str, frames: int, path: str | Path, card: dict[str, Any]) -> None:
    """Write the weights, what rebuilds the model, and its card, to a temporary name then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.name}.tmp")
    cues = list(getattr(model, "cues", DEFAULT_CUES))
    encoder = model.get_submodule("encoder")
    if not isinstance(encoder, PointNetEncoder):
        raise TypeError(f"{kind}: its encoder is a {type(encoder).__name__}, not a PointNetEncoder")
    widths = list(encoder.widths)
    saved = {
        "kind": kind,
        "frames": frames,
        "cues": cues,
        "encoder": widths,
        "dropout": float(getattr(model, "dropout", 0.0)),  # ScrewNet* has none
        "dense_cues": bool(getattr(model, "dense_cues", False)),
        "state_dict": model.state_dict(),
        "card": card,
    }
    torch.save(saved, temporary)
    temporary.replace(path)


#: What every checkpoint holds besides its weights (``save_checkpoint``).
CHECKPOINT_KEYS = ("kind", "frames", "cues", "encoder", "dropout", "state_dict", "card")


def load_checkpoint(path: str | Path) -> tuple[nn.Module, dict[str, Any]]:
    """The model saved at ``path`` (in eval mode, on ``device()``) and its card."""
    from pipeline.networks.architectures import build_model

    try:  # weights only: a checkpoint from elsewhere cannot run code (a torch version string may be in it)
        with torch.serialization.safe_globals([torch.torch_version.TorchVersion]):
            saved = torch.load(Path(path), map_location="cpu", weights_only=True)
    except (OSError, RuntimeError, pickle.UnpicklingError, EOFError) as error:
        raise ValueError(f"{path}: not a readable checkpoint ({error})") from error
    missing = [key for key in CHECKPOINT_KEYS if key not in saved]
    if missing:
        raise ValueError(f"{path}: not a checkpoint of this version (no {', '.join(missing)})")
    model = build_model(
        saved["kind"],
        int(saved["frames"]),
        tuple(saved["cues"]),
        encoder=tuple(saved["encoder"]),
        dropout=float(saved["dropout"]),  # a fine-tune trains with its init's
        dense_cues=bool(saved.get("dense_cues", False)),  # older checkpoints: against the points seen
    )
    state = dict(saved["state_dict"])
    try:
        model.load_state_dict(state)
    except RuntimeError as error:
        raise ValueError(f"{path}: the weights do not fit a {saved['kind']} model ({error})") from error
    return model.to(device()).eval(), dict(saved["card"])
