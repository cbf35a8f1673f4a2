"""Pokenet, its GRU ablation and ScrewNet extended to K joints (PyTorch).

Every model maps normalised point sequences (B, T, N, 3) to a ``Prediction`` for K joint
slots ordered by manipulation order (see ``targets`` for the normalisation).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from pipeline.networks.nearest import MOTION_CUES, nearest_points
from pipeline.networks.targets import SLOTS


@dataclass
class Prediction:
    """What a model predicts for a batch (B samples, K slots, T frames), normalised frame."""

    dof_logits: torch.Tensor
    """(B, K) logits of the joint count 1..K."""
    type_logits: torch.Tensor
    """(B, K, 2) logits of revolute / prismatic per slot."""
    directions: torch.Tensor
    """(B, K, 3) axis directions as predicted (not unit: the unit-norm term pulls them to 1)."""
    positions: torch.Tensor
    """(B, K, 3) a point on each axis."""
    states: torch.Tensor
    """(B, K, T) per-frame states: radians, or normalised lengths for prismatic slots."""
    onsets: torch.Tensor
    """(B, K) when each slot's joint starts to move (share of the sequence): the order head."""
    moments: torch.Tensor | None = None
    """(B, K, 3) Plücker moments (ScrewNet only)."""
    rotations: torch.Tensor | None = None
    """(B, K, T) screw rotation per frame, radians (ScrewNet only)."""
    translations: torch.Tensor | None = None
    """(B, K, T) screw translation per frame, normalised (ScrewNet only)."""
    raw_directions: torch.Tensor | None = None
    """(B, K, 3) the direction head's output before ``shrink_small_components`` (Pokenet and
    the GRU), which the direction term also reads: the shrink's slope is near zero for small
    components, so through ``directions`` alone the loss would barely train them."""


#: The cues a model reads unless told otherwise (``train.motion_cues`` names them per model).
DEFAULT_CUES = ("first",)


#: Default ``direction_shrink`` of Pokenet's direction head (see ``shrink_small_components``).
DIRECTION_SHRINK = 0.3

#: Default widths of the per-point MLP's layers (``PointNetEncoder``; ``train.encoder``); the
#: last is the feature's.
ENCODER_WIDTHS = (64, 64, 128)

#: Default dropout of Pokenet's transformer and of the GRU between its layers (``train.dropout``):
#: none, as ScrewNet*'s LSTM has none; augmentation and the weight average regularise.
DROPOUT = 0.0


def shrink_small_components(directions: torch.Tensor, tau: float | torch.Tensor) -> torch.Tensor:
    """(..., 3) directions with every component much smaller than ``tau`` x their length pulled
    smoothly to zero: c - s tanh(c / s), s = tau |d| (the length taken as a constant).

    The object frame is gravity and the object's front, so most true axes lie along one of its
    axes. A linear head's output scatters about such an axis with the input noise (about 1.5°
    on fridges at the default scale); the shrink is cubic near zero (c^3 / 3s^2), so that a
    component of 0.02 at tau = 0.05 comes out as 0.001 (1.1° becomes 0.06°), while components
    well above s pass shifted by s: an output between two axes (the network hedging) is left a
    hedge, and any direction stays reachable. ``tau`` = 0 leaves the directions as they are
    (what it buys: ``evaluate.unshrunk``; reports/experiments.md)."""
    # No branch on tau: reading a buffer's value would stall the GPU on every forward pass.
    # At tau = 0 the scale is 0, and 0 x tanh(...) takes nothing away.
    scale = tau * directions.norm(dim=-1, keepdim=True).detach().clamp_min(1e-6)
    return directions - scale * torch.tanh(directions / scale.clamp_min(1e-12))


def _channels(cues: tuple[str, ...]) -> int:
    """Channels per point with these ``cues`` (xyz plus 3 per cue); unknown or repeated cues refused."""
    unknown = sorted(set(cues) - set(MOTION_CUES))
    if unknown or len(set(cues)) != len(cues):
        raise ValueError(f"motion cues must be distinct ones of {MOTION_CUES}, not {list(cues)}")
    return 3 + 3 * len(cues)


class PointNetEncoder(nn.Module):
    """PointNet without transforms: a shared per-point MLP (linear layers on the points'
    ``channels``: xyz and the motion cues), a max over the points, then layer norm on the
    pooled feature. Normalising once per cloud rather than per point (batch norm) trains as
    well on the normalised inputs, and its forward and backward pass on the CPU is about twice
    as fast (176 against 390 ms for 16 x 12 clouds of 256 points, measured side by side). The
    max keeps its indices (``max``, not ``amax``): its backward pass writes the gradient to
    the one point that won, where ``amax`` masks every point by equality and divides by the
    ties, which took half of Pokenet's training step (2.5-3.4x slower forward and backward,
    ``benchmarks/train.py``'s last line)."""

    def __init__(
        self, widths: tuple[int, ...] = ENCODER_WIDTHS, channels: int = _channels(DEFAULT_CUES)
    ) -> None:
        super().__init__()
        if not widths or min(widths) < 1:
            raise ValueError(f"encoder widths must be one or more positive layer widths, not {list(widths)}")
        self.widths = tuple(int(w) for w in widths)
        layers: list[nn.Module] = []
        for inputs, outputs in zip((channels, *self.widths[:-1]), self.widths, strict=True):
            layers += [nn.Linear(inputs, outputs), nn.ReLU()]
        self.mlp = nn.Sequential(*layers[:-1])  # no ReLU after the last layer: the max takes signed features
        self.norm = nn.LayerNorm(self.widths[-1])

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        """(M, N, channels) clouds (points and their motion, ``with_motion``) to (M, width) features."""
        return self.norm(self.mlp(points).max(dim=1).values)


def with_motion(
    points: torch.Tensor,
    cues: tuple[str, ...] = DEFAULT_CUES,
    reference: torch.Tensor | None = None,
    anchors: torch.Tensor | None = None,
) -> torch.Tensor:
    """(B, T, N, 3 + 3 * len(cues)): each point, then per cue its offset from the nearest point
    of frame 0 (``first``) or of the frame before (``before``; frame 0 for itself): from
    ``anchors`` (B, T, N, C, 3), those nearest points found beforehand (``nearest``), else
    searched among ``reference``'s frames (B, T, M, 3; None: among ``points``).

    Near zero on whatever has not moved, the offsets from frame 0 show how far each part has
    come, and those from the frame before which part is moving now: the joints open one after
    another, so the second set tells them apart in time (the manipulation order), which a
    max-pooled global feature would otherwise have to infer from shape alone."""
    _channels(cues)
    if anchors is None:
        anchors = nearest_points(points, points if reference is None else reference, cues)
    if anchors.shape[3] != len(cues):
        raise ValueError(f"anchors for {anchors.shape[3]} cues, not the {len(cues)} of {list(cues)}")
    offsets = points.unsqueeze(3) - anchors  # (B, T, N, C, 3)
    return torch.cat([points, offsets.flatten(3)], dim=-1)


def _frames(
    encoder: PointNetEncoder, points: torch.Tensor, cues: tuple[str, ...], anchors: torch.Tensor | None
) -> torch.Tensor:
    B, T, N, _ = points.shape
    channels = with_motion(points, cues, anchors=anchors)
    return encoder(channels.reshape(B * T, N, channels.shape[-1])).reshape(B, T, -1)


class Pokenet(nn.Module):
    """Pokenet: per-frame PointNet tokens (each frame's feature and its difference from frame
    0's) plus a learnt time embedding, a transformer encoder over the T frame tokens (or, for
    the ablation, a GRU), mean pooling, and MLP heads.

    Heads, per sample: the joint count (classes 1..K); per slot k (joints in manipulation
    order): the type (revolute / prismatic), the axis direction, a point on the axis, the
    state in every frame, and the onset of the joint's motion, whose ranking is the
    predicted manipulation order.
    """

    def __init__(
        self,
        frames: int,
        temporal: str = "transformer",
        width: int = 128,
        layers: int = 2,
        heads: int = 4,
        dropout: float = DROPOUT,
        slots: int = SLOTS,
        cues: tuple[str, ...] = DEFAULT_CUES,
        direction_shrink: float = DIRECTION_SHRINK,
        encoder: tuple[int, ...] = ENCODER_WIDTHS,
        dense_cues: bool = False,
    ) -> None:
        super().__init__()
        self.frames, self.slots, self.temporal, self.cues = frames, slots, temporal, tuple(cues)
        self.dense_cues = bool(dense_cues)
        self.dropout = float(dropout)
        if not direction_shrink >= 0.0:
            raise ValueError(f"direction_shrink must be >= 0, not {direction_shrink}")
        self.direction_shrink: torch.Tensor
        self.register_buffer("direction_shrink", torch.tensor(float(direction_shrink)))
        self.encoder = PointNetEncoder(encoder, _channels(self.cues))
        self.project = nn.Linear(2 * self.encoder.widths[-1], width)
        self.time = nn.Embedding(frames, width)
        self.sequence: nn.Module
        if temporal == "transformer":
            layer = nn.TransformerEncoderLayer(
                width, heads, 2 * width, dropout, batch_first=True, norm_first=True
            )
            self.sequence = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        elif temporal == "gru":
            self.sequence = nn.GRU(width, width, layers, batch_first=True, dropout=dropout)
        else:
            raise ValueError(f"temporal must be transformer or gru, not {temporal!r}")
        self.trunk = nn.Sequential(nn.Linear(width, 256), nn.ReLU(), nn.Linear(256, 256), nn.ReLU())
        self.dof = nn.Linear(256, slots)
        self.joint_type = nn.Linear(256, slots * 2)
        self.direction = nn.Linear(256, slots * 3)
        self.position = nn.Linear(256, slots * 3)
        self.state = nn.Linear(256, slots * frames)
        self.onset = nn.Linear(256, slots)

    def forward(self, points: torch.Tensor, anchors: torch.Tensor | None = None) -> Prediction:
        """``points`` (B, T, N, 3) normalised; ``anchors`` (B, T, N, C, 3) the nearest points of
        the whole reference frames (``Batch.anchors``), which the motion cues are measured
        against when the model has ``dense_cues`` (else the nearest among ``points``)."""
        B = points.shape[0]
        features = _frames(self.encoder, points, self.cues, anchors if self.dense_cues else None)
        # Each token carries its frame and how it differs from frame 0: the motion, made explicit.
        motion = torch.cat([features, features - features[:, :1]], dim=-1)
        tokens = self.project(motion) + self.time.weight[None]
        encoded = self.sequence(tokens)
        if isinstance(encoded, tuple):  # GRU: (outputs, hidden)
            encoded = encoded[0]
        h = self.trunk(encoded.mean(dim=1))
        K, T = self.slots, self.frames
        raw = self.direction(h).reshape(B, K, 3)
        return Prediction(
            dof_logits=self.dof(h),
            type_logits=self.joint_type(h).reshape(B, K, 2),
            directions=shrink_small_components(raw, self.direction_shrink),
            positions=self.position(h).reshape(B, K, 3),
            states=self.state(h).reshape(B, K, T),
            onsets=torch.sigmoid(self.onset(h)),
            raw_directions=raw,
        )


class ScrewNetK(nn.Module):
    """ScrewNet (Jain et al.) extended to K joints: a per-frame PointNet encoder (in place of
    the original's depth-image CNN, so that both models see the same clouds), an LSTM over the
    frames, and per slot a screw: a Plücker line (direction l, moment m) and the per-frame
    configuration (rotation about and translation along it). The K-joint extension adds a
    joint count and a type per slot; its slots are its order (no order head)."""

    def __init__(
        self,
        frames: int,
        width: int = 256,
        layers: int = 2,
        slots: int = SLOTS,
        cues: tuple[str, ...] = DEFAULT_CUES,
        encoder: tuple[int, ...] = ENCODER_WIDTHS,
        dense_cues: bool = False,
    ) -> None:
        super().__init__()
        self.frames, self.slots, self.cues = frames, slots, tuple(cues)
        self.dense_cues = bool(dense_cues)
        self.encoder = PointNetEncoder(encoder, _channels(self.cues))
        self.lstm = nn.LSTM(self.encoder.widths[-1], width, layers, batch_first=True)
        self.trunk = nn.Sequential(nn.Linear(width, 256), nn.ReLU())
        self.dof = nn.Linear(256, slots)
        self.joint_type = nn.Linear(256, slots * 2)
        self.line = nn.Linear(256, slots * 6)
        self.configuration = nn.Linear(256, slots * frames * 2)

    def forward(self, points: torch.Tensor, anchors: torch.Tensor | None = None) -> Prediction:
        """As ``Pokenet.forward``."""
        B = points.shape[0]
        K, T = self.slots, self.frames
        anchors = anchors if self.dense_cues else None
        outputs, _ = self.lstm(_frames(self.encoder, points, self.cues, anchors))
        h = self.trunk(outputs[:, -1])
        line = self.line(h).reshape(B, K, 6)
        direction, moment = line[..., :3], line[..., 3:]
        unit = direction / direction.norm(dim=-1, keepdim=True).clamp_min(1e-6)
        configuration = self.configuration(h).reshape(B, K, T, 2)
        rotations, translations = configuration[..., 0], configuration[..., 1]
        type_logits = self.joint_type(h).reshape(B, K, 2)
        prismatic = type_logits.argmax(dim=-1, keepdim=True) == 1
        order = torch.arange(K, dtype=points.dtype, device=points.device) / K
        return Prediction(
            dof_logits=self.dof(h),
            type_logits=type_logits,
            directions=direction,
            positions=torch.cross(unit, moment, dim=-1),  # the line's point nearest the origin
            states=torch.where(prismatic, translations, rotations),
            onsets=order.expand(B, K),
            moments=moment,
            rotations=rotations,
            translations=translations,
        )


def anchored_cues(model: nn.Module) -> tuple[str, ...]:
    """The cues whose nearest points in the whole frames a model reads (``anchors``): its own
    with ``dense_cues``, else none (it searches among the points it sees)."""
    return tuple(getattr(model, "cues", ())) if getattr(model, "dense_cues", False) else ()


def build_model(
    kind: str,
    frames: int,
    cues: tuple[str, ...] = DEFAULT_CUES,
    direction_shrink: float = DIRECTION_SHRINK,
    encoder: tuple[int, ...] = ENCODER_WIDTHS,
    dropout: float = DROPOUT,
    dense_cues: bool = False,
) -> nn.Module:
    """``pokenet``, ``gru`` (Pokenet with a GRU) or ``screwnet``, reading the motion ``cues``
    of ``with_motion`` (against every point of a frame with ``dense_cues``, else against the
    points it sees) besides the points through a per-point MLP of these ``encoder`` widths;
    ``direction_shrink`` and ``dropout``: Pokenet's and the GRU's (ScrewNet* keeps its Plücker
    line as Jain et al. predict it, and its LSTM has no dropout)."""
    encoder = tuple(encoder)
    if kind in ("pokenet", "gru"):
        temporal = "transformer" if kind == "pokenet" else "gru"
        return Pokenet(
            frames,
            temporal,
            dropout=dropout,
            cues=cues,
            direction_shrink=direction_shrink,
            encoder=encoder,
            dense_cues=dense_cues,
        )
    if kind == "screwnet":
        return ScrewNetK(frames, cues=cues, encoder=encoder, dense_cues=dense_cues)
    raise ValueError(f"unknown model {kind!r} (pokenet, gru or screwnet)")
