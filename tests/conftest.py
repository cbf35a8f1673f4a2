"""Shared fixtures: the real data beside the checkout, and small valid objects."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from pipeline.kernels import pin_cpu_kernels
from pipeline.oksm import OKSM, Joint
from pipeline.params import realdata_root
from pipeline.vulkan import use_checkout_vulkan
from pipeline.workers.ray_actors import set_local_environment

set_local_environment()  # before any test imports Ray: a local Ray stays on loopback
REPO = Path(__file__).resolve().parents[1]
REALDATA = REPO / realdata_root(REPO / "params.yaml")


def require(path: Path) -> Path:
    """``path`` if it exists; else skip with the reason, or fail under CI (CI must prove it ran)."""
    if path.exists():
        return path
    message = f"real data not found: {path}"
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(message + " (CI=true: a missing input is a failure, not a skip)")
    pytest.skip(message)


@pytest.fixture
def realdata() -> Path:
    """The shared real-data folder beside the checkout."""
    return require(REALDATA)


def make_joint(kind: str = "revolute", frames: int = 12, **overrides: object) -> Joint:
    """A valid joint with simple numbers; ``overrides`` replace fields."""
    fields: dict[str, object] = {
        "type": kind,
        "direction": np.array([0.0, 0.0, 1.0]) if kind == "revolute" else np.array([1.0, 0.0, 0.0]),
        "position": np.array([0.2, -0.1, 1.5]),
        "states": np.linspace(0.0, 1.2 if kind == "revolute" else 0.3, frames),
        "limits": (0.0, 1.2 if kind == "revolute" else 0.3),
        "link": "door",
    }
    fields.update(overrides)
    return Joint(**fields)  # type: ignore[arg-type]


def make_oksm(
    frames: int = 12, kinds: tuple[str, ...] = ("revolute", "prismatic"), category: str = "fridge"
) -> OKSM:
    """A valid OKSM with one joint per entry of ``kinds``."""
    return OKSM(
        object_id="obj-1",
        category=category,
        source="procedural",
        frames=frames,
        joints=tuple(make_joint(k, frames) for k in kinds),
    )


def pytest_configure(config: pytest.Config) -> None:
    """torch's kernels pinned as the stages pin them, so tests train what the stages would, and
    SAPIEN given the checkout's software Vulkan driver as the stages find it."""
    pin_cpu_kernels()
    use_checkout_vulkan()
