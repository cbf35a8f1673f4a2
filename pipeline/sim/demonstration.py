"""A demonstration: the operated joints opened one after another over a fixed number of frames.

Frame sharing (documented choice): frame 0 shows the object closed; frames 1..F-1 are split
into one contiguous block per joint, as evenly as possible, in manipulation order. Within its
block a joint moves linearly from closed to its target, reaching the target at the block's
last frame, and then stays open. The hand holds the joint of the current block (frame 0: the
first joint).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pipeline.sim.objects import SimObject

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Demonstration:
    """Joint values over the frames of one demonstration."""

    values: Array
    """(frames, operated joints): each operated joint's URDF value per frame."""
    qpos: Array
    """(frames, actuated joints): full configuration per frame, in the URDF's order."""
    held: NDArray[np.int64]
    """(frames,): index of the operation the hand holds in each frame."""

    @property
    def frames(self) -> int:
        """Number of frames."""
        return int(self.values.shape[0])


def plan(obj: SimObject, frames: int, rng: np.random.Generator, min_opening: float = 0.4) -> Demonstration:
    """Open ``obj``'s joints in order, each to a random target in ``[min_opening, 1]`` of its range."""
    count = len(obj.operations)
    if frames < count + 1:
        raise ValueError(f"{frames} frames cannot show {count} joints opening one after another")
    blocks = np.array_split(np.arange(1, frames), count)
    values = np.empty((frames, count))
    held = np.zeros(frames, dtype=np.int64)
    for k, (operation, block) in enumerate(zip(obj.operations, blocks, strict=True)):
        target = operation.closed + rng.uniform(min_opening, 1.0) * (operation.open_limit - operation.closed)
        progress = np.clip((np.arange(frames) - block[0] + 1) / len(block), 0.0, 1.0)
        values[:, k] = operation.closed + progress * (target - operation.closed)
        held[block] = k
    qpos = np.stack([obj.articulation.qpos(dict(zip(obj.order, row, strict=True))) for row in values])
    return Demonstration(values, qpos, held)
