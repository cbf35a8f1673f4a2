"""Mapping a function over items in workers, results in item order: the stages' fan-out.

Shared by the stages that render with SAPIEN (simulated samples, recorded sessions, planning
trials), the ground truth per session and the trainings. Each item is seeded by itself alone,
so the results depend neither on the worker count nor on the executor (``executor.kind``:
spawned processes on this machine, or Ray actors on a local Ray or a cluster).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

from pipeline.workers.executor import ExecutorParams
from pipeline.workers.processes import process_map

__all__ = ["PROCESSES", "ExecutorParams", "fan_out"]

Item = TypeVar("Item")
Result = TypeVar("Result")

#: The default: spawned processes on this machine.
PROCESSES = ExecutorParams()


def fan_out(
    function: Callable[[Item], Result],
    items: Sequence[Item],
    workers: int,
    initializer: Callable[..., None] | None = None,
    initargs: tuple[Any, ...] = (),
    executor: ExecutorParams = PROCESSES,
) -> Iterator[Result]:
    """``function`` of each item, in item order, by up to ``workers`` workers of ``executor``,
    each started once with ``initializer(*initargs)``."""
    if executor.kind == "ray":
        from pipeline.workers.ray_actors import ray_map

        yield from ray_map(function, items, workers, executor, initializer, initargs)
    else:
        yield from process_map(function, items, workers, initializer, initargs)
