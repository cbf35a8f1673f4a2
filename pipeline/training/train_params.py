"""The ``train`` and ``finetune`` params blocks, typed: the only home of their defaults."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Annotated, Literal, get_args

from pydantic import AfterValidator, ConfigDict, Field

from pipeline.networks.augment import AugmentConfig
from pipeline.networks.losses import LossWeights
from pipeline.networks.nearest import MOTION_CUES
from pipeline.training.loop import TrainConfig

Model = Literal["pokenet", "gru", "screwnet"]
MODELS = get_args(Model)
Positive = Annotated[int, Field(gt=0)]
Count = Annotated[int, Field(ge=0)]
Weight = Annotated[float, Field(ge=0.0)]
Share = Annotated[float, Field(ge=0.0, le=1.0)]
Decay = Annotated[float, Field(ge=0.0, lt=1.0)]


def _cues(cues: tuple[str, ...]) -> tuple[str, ...]:
    unknown = sorted(set(cues) - set(MOTION_CUES))
    if unknown or len(set(cues)) != len(cues):
        raise ValueError(f"motion cues must be distinct ones of {list(MOTION_CUES)}, not {list(cues)}")
    return cues


Cues = Annotated[tuple[str, ...], AfterValidator(_cues)]


def _models(cues: dict[str, tuple[str, ...]]) -> dict[str, tuple[str, ...]]:
    unknown = sorted(set(cues) - set(MODELS))
    if unknown:
        raise ValueError(f"unknown models {unknown} (known: {', '.join(MODELS)})")
    return cues


MotionCues = Annotated[dict[str, Cues], AfterValidator(_models)]


@dataclass(frozen=True, kw_only=True)
class Recipe:
    """How a model is trained: what ``train`` and ``finetune`` share."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    data: str
    """Shards folder: its train split is learnt, its val split picks the best epoch."""
    output: str
    """Folder of the checkpoints and cards."""
    live: str
    """Folder of the dvclive curves."""
    epochs: Positive = 42
    """Passes over the training split."""
    batch_size: Positive = 16
    """Samples per step."""
    points: Positive = 128
    """Points per frame the model sees (a random subset of the shards')."""
    learning_rate: Annotated[float, Field(gt=0.0)] = 0.001
    """AdamW peak, after a linear warm-up, then cosine decay."""
    weight_decay: Weight = 0.0001
    """AdamW weight decay."""
    warmup_share: Share = 0.05
    """Share of the steps spent warming up."""
    clip_norm: Annotated[float, Field(gt=0.0)] = 1.0
    """Gradient clipping (global norm)."""
    cache_mb: Weight = 2000.0
    """Decoded shards kept in memory across epochs, MB per split."""
    ema_decay: Decay = 0.995
    """Decay of the weight average validated and kept; 0: the raw weights."""
    seed: int = 0
    """Weights, shuffle and augmentations."""
    loss: LossWeights = field(default_factory=LossWeights)
    """λ of each loss term."""
    augment: AugmentConfig = field(default_factory=AugmentConfig)
    """Augmentations of the training batches."""

    def train_config(self, model: str) -> TrainConfig:
        """The training loop's config for ``model``."""
        return TrainConfig(
            model=model,
            epochs=self.epochs,
            batch_size=self.batch_size,
            points=self.points,
            learning_rate=self.learning_rate,
            weight_decay=self.weight_decay,
            warmup_share=self.warmup_share,
            clip_norm=self.clip_norm,
            seed=self.seed,
            loss=self.loss,
            augment=self.augment,
            cache_mb=self.cache_mb,
            ema_decay=self.ema_decay,
        )


@dataclass(frozen=True, kw_only=True)
class TrainParams(Recipe):
    """Pokenet and its baselines trained from scratch on the simulated shards."""

    models: tuple[Model, ...] = ("pokenet", "gru", "screwnet")
    """The models trained (one process each)."""
    encoder: Annotated[tuple[Positive, ...], Field(min_length=1)] = (64, 64, 128)
    """Widths of the per-point MLP's layers, every model."""
    motion_cues: MotionCues = field(
        default_factory=lambda: {"pokenet": ("first",), "gru": ("first",), "screwnet": ("first",)}
    )
    """Per model, the motion channels each point carries (``networks.with_motion``)."""
    dense_cues: bool = True
    """Every model: the motion cues measured against every point of a frame, not the subset seen."""
    direction_shrink: Share = 0.3
    """Pokenet and the GRU: direction components under this share pulled to zero; 0: off."""
    dropout: Annotated[float, Field(ge=0.0, lt=1.0)] = 0.0
    """Pokenet's transformer and the GRU between its layers."""
    workers: Positive = 3
    """Models trained at once, one process each."""
    threads: Count = 1
    """Torch threads of each training (0: one per core)."""

    def cues(self, model: str) -> tuple[str, ...]:
        """The motion cues of ``model``; SystemExit naming the key when it has none."""
        if model not in self.motion_cues:
            raise SystemExit(f"params.yaml: train.motion_cues.{model} missing (every model's cues are named)")
        return self.motion_cues[model]


@dataclass(frozen=True, kw_only=True)
class FinetuneParams(Recipe):
    """Pokenet from the simulated shards fine-tuned on the recordings' shards."""

    init: str
    """The checkpoint fine-tuned (its cues, widths and shrink are kept)."""
    replay: str
    """Shards folder whose train split is mixed into every step (the simulated shards: what the
    init learnt stays in view)."""
    replay_batch: Count = 12
    """Samples of ``replay`` per step; 0: the recordings alone."""

    def train_config(self, model: str) -> TrainConfig:
        """The training loop's config for ``model``, the replay's share included."""
        return dataclasses.replace(super().train_config(model), replay_batch=self.replay_batch)
