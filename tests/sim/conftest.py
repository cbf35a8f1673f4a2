"""Fixtures of the simulation tests: one SAPIEN renderer for the session, small settings."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

from pipeline.sim.camera import CameraConfig
from pipeline.sim.render import make_renderer, sapien_works
from pipeline.sim.render.base import Renderer
from pipeline.sim.sample import SampleSettings
from pipeline.sim.sampling import NoiseConfig
from tests.conftest import REALDATA

PARTNET = REALDATA / "partnet_mobility"
#: No depth noise and no dropout: rendered points are exactly on the surfaces.
NOISELESS = NoiseConfig(base=0.0, quadratic=0.0, dropout=0.0)


def require_sapien() -> None:
    """Skip when SAPIEN cannot render here; under CI=true, fail (CI must prove SAPIEN ran)."""
    works, error = sapien_works()
    if works:
        return
    message = f"SAPIEN cannot render here ({error}); scripts/setup.sh installs a software Vulkan driver"
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(message + " (CI=true: a missing renderer is a failure)")
    pytest.skip(message)


@pytest.fixture(scope="session")
def sapien_renderer() -> Iterator[Renderer]:
    """The SAPIEN back-end, created once (its first picture costs seconds)."""
    require_sapien()
    renderer = make_renderer("sapien")
    yield renderer
    renderer.unload()


@pytest.fixture(scope="session")
def open3d_renderer() -> Renderer:
    """The Open3D ray-casting back-end."""
    return make_renderer("open3d")


@pytest.fixture
def settings() -> SampleSettings:
    """Smaller images and clouds than the default, noise on."""
    return SampleSettings(points=256, camera=CameraConfig(width=160, height=120))


@pytest.fixture
def workdir(tmp_path: Path) -> Path:
    """Where procedural URDFs are written."""
    return tmp_path
