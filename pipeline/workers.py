"""Mapping a function over items in spawned worker processes, results in item order.

Shared by the stages that render with SAPIEN (simulated samples, recorded sessions, planning
trials): each item is seeded by itself alone, so the results do not depend on the worker count.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any, TypeVar

Item = TypeVar("Item")
Result = TypeVar("Result")


def spawn_map(
    function: Callable[[Item], Result],
    items: Sequence[Item],
    workers: int,
    initializer: Callable[..., None] | None = None,
    initargs: tuple[Any, ...] = (),
) -> Iterator[Result]:
    """``function`` of each item, in item order, by up to ``workers`` spawned processes (each
    started with ``initializer(*initargs)``); in this process when one worker or item suffices."""
    if workers <= 1 or len(items) <= 1:
        if initializer is not None:
            initializer(*initargs)
        yield from map(function, items)
        return
    # spawn, not fork: a Vulkan context does not survive a fork.
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(
        min(workers, len(items)), mp_context=context, initializer=initializer, initargs=initargs
    ) as pool:
        yield from pool.map(function, items, chunksize=1)
