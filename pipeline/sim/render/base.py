"""What every render back-end does: show an object at a configuration, with the hand, from a camera."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from pipeline.sim.camera import CameraConfig
from pipeline.sim.objects import SimObject

#: ``RenderedFrame.link`` value of pixels that see the floor or nothing.
BACKGROUND = -1
#: ``RenderedFrame.link`` value of pixels that see the hand proxy.
HAND = -2


@dataclass(frozen=True)
class RenderedFrame:
    """One camera image as geometry: per pixel, the camera-frame point and what it hit."""

    xyz: NDArray[np.float32]
    """(height, width, 3) camera-frame points, OpenCV axes, metres; z is the depth (0: no hit)."""
    link: NDArray[np.int32]
    """(height, width) index into the object's ``articulation.links``, or BACKGROUND / HAND."""


class Renderer(Protocol):
    """A back-end; ``load`` an object, ``render`` it any number of times, then ``unload``."""

    name: str

    def load(self, obj: SimObject, camera: CameraConfig) -> None:
        """Build the scene of ``obj`` (with floor and hand) for images of ``camera``'s size."""

    def render(
        self,
        qpos: NDArray[np.float64],
        world_from_hand: NDArray[np.float64] | None,
        world_from_camera: NDArray[np.float64],
    ) -> RenderedFrame:
        """The image at configuration ``qpos`` with the hand at ``world_from_hand`` (None: no hand)."""

    def unload(self) -> None:
        """Free the scene."""
