"""Render back-ends behind one interface, and the choice between them.

``make_renderer("auto")`` takes SAPIEN when a Vulkan device works (probed in a child process,
because a failing Vulkan driver can crash the interpreter) and otherwise Open3D ray casting,
saying so in one log line.
"""

from __future__ import annotations

import logging
import subprocess
import sys
from functools import cache

from pipeline.sim.render.base import BACKGROUND, HAND, RenderedFrame, Renderer

__all__ = [
    "BACKENDS",
    "BACKGROUND",
    "HAND",
    "RenderedFrame",
    "Renderer",
    "make_renderer",
    "resolve_backend",
    "sapien_works",
]

log = logging.getLogger(__name__)

#: Back-end names a param may give.
BACKENDS = ("auto", "sapien", "open3d")

_PROBE = """
import sapien
scene = sapien.Scene()
camera = scene.add_camera("probe", 8, 8, 1.0, 0.01, 10.0)
scene.update_render()
camera.take_picture()
camera.get_picture("Position")
"""


@cache
def sapien_works() -> tuple[bool, str]:
    """Whether SAPIEN can render here, and the error if not."""
    try:
        result = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, timeout=300)
    except subprocess.TimeoutExpired:
        return False, "SAPIEN render probe timed out"
    if result.returncode == 0:
        return True, ""
    lines = [line for line in (result.stderr or "").strip().splitlines() if line.strip()]
    return False, lines[-1] if lines else f"exit status {result.returncode}"


def resolve_backend(name: str) -> str:
    """``sapien`` or ``open3d``: ``auto`` becomes SAPIEN if it works here, else Open3D (logged)."""
    if name not in BACKENDS:
        raise ValueError(f"unknown render back-end {name!r} (known: {', '.join(BACKENDS)})")
    if name != "auto":
        return name
    works, error = sapien_works()
    if works:
        return "sapien"
    log.warning("no working Vulkan device for SAPIEN (%s): rendering with Open3D ray casting instead", error)
    return "open3d"


def make_renderer(name: str) -> Renderer:
    """A renderer of back-end ``name`` (``sapien`` or ``open3d``; resolve ``auto`` first)."""
    if name == "sapien":
        from pipeline.sim.render.sapien_renderer import SapienRenderer

        return SapienRenderer()
    if name == "open3d":
        from pipeline.sim.render.open3d_renderer import Open3DRenderer

        return Open3DRenderer()
    raise ValueError(f"unknown render back-end {name!r}: resolve 'auto' with resolve_backend() first")
