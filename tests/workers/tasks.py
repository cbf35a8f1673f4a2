"""Small tasks for the executors' tests, in a module that imports nothing heavy (a Ray worker
imports the module of each function it runs)."""

from __future__ import annotations

import os
from pathlib import Path

import ray


def node_address(value: int) -> tuple[int, str]:
    return value * value, str(ray.util.get_node_ip_address())


def mark_set_up(folder: str) -> None:
    Path(folder, f"setup-{os.getpid()}").touch()


def pid(_: int) -> int:
    return os.getpid()


def die_once(folder: str) -> str:
    """Kill this worker the first time it is called with ``folder``; ``"ran"`` after."""
    marker = Path(folder, "died")
    if not marker.exists():
        marker.touch()
        os._exit(1)
    return "ran"


def refuse_three(value: int) -> int:
    if value == 3:
        raise ValueError("item 3 is refused")
    return value
