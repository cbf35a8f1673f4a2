"""Small model inputs and outputs the model tests share."""

from __future__ import annotations

import numpy as np
import torch

from pipeline.networks.architectures import Prediction
from pipeline.networks.targets import SLOTS
from pipeline.oksm import OKSM, oksm_to_dict
from tests.conftest import make_joint

T, N = 12, 64


def moving_rows(count: int, seed: int = 0) -> dict[str, object]:
    """Clouds that move as their OKSM says: a base box and one or two panels turning about
    their axes or sliding (small but real sequences, labels consistent with the points)."""
    rng = np.random.default_rng(seed)
    points, oksms = [], []
    for i in range(count):
        joints = []
        for k in range(1 + i % 2):
            direction = rng.normal(size=3)
            joints.append(
                make_joint(
                    "revolute" if (i + k) % 2 == 0 else "prismatic",
                    T,
                    direction=direction / np.linalg.norm(direction),
                    position=rng.uniform(-0.2, 0.2, 3) + np.array([0, 0, 1.5]),
                )
            )
        oksm = OKSM("obj", "box", "procedural", T, tuple(joints))
        base = rng.uniform(-0.2, 0.2, (N // 2, 3)) + np.array([0, 0, 1.5])
        frames = []
        for t in range(T):
            moving = []
            for joint in oksm.joints:
                part = rng.uniform(-0.1, 0.1, (N // (2 * len(oksm.joints)), 3)) + joint.position + 0.1
                if joint.type.value == "revolute":
                    angle = joint.states[t]
                    axis = joint.direction
                    cross = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
                    turn = np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross
                    part = (part - joint.position) @ turn.T + joint.position
                else:
                    part = part + joint.states[t] * joint.direction
                moving.append(part)
            cloud = np.concatenate([base, *moving])
            frames.append(np.resize(cloud, (N, 3)))
        points.append(np.stack(frames))
        oksms.append(oksm_to_dict(oksm))
    return {"points": torch.as_tensor(np.stack(points), dtype=torch.float32), "oksm": oksms}


def random_prediction(batch_size: int) -> Prediction:
    """Random heads for ``batch_size`` samples (seeded): what a model before training says."""
    generator = torch.Generator().manual_seed(1)

    def draw(*shape: int) -> torch.Tensor:
        return torch.randn(*shape, generator=generator)

    return Prediction(
        draw(batch_size, SLOTS),
        draw(batch_size, SLOTS, 2),
        draw(batch_size, SLOTS, 3),
        draw(batch_size, SLOTS, 3),
        draw(batch_size, SLOTS, T),
        torch.rand(batch_size, SLOTS, generator=generator),
    )
