"""The ``processes`` executor: a function mapped over items by spawned processes on this machine.

A worker whose parent dies (a stage stopped by ``kill`` or a time limit) stops too, instead of
training or rendering on unseen and then waiting for work forever.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any, TypeVar

Item = TypeVar("Item")
Result = TypeVar("Result")

#: Seconds between a worker's checks that its parent is alive.
PARENT_CHECK_S = 1.0


def _exit_with_parent(parent: int) -> None:
    """In a worker: end the process as soon as it is no longer ``parent``'s child (the parent
    died and the worker was handed to init or a subreaper)."""
    while os.getppid() == parent:
        time.sleep(PARENT_CHECK_S)
    os._exit(1)


def _start_worker(parent: int, initializer: Callable[..., None] | None, initargs: tuple[Any, ...]) -> None:
    """A worker's start: watch the parent, then the caller's ``initializer``."""
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()
    if initializer is not None:
        initializer(*initargs)


def process_map(
    function: Callable[[Item], Result],
    items: Sequence[Item],
    workers: int,
    initializer: Callable[..., None] | None = None,
    initargs: tuple[Any, ...] = (),
) -> Iterator[Result]:
    """``function`` of each item, in item order, by up to ``workers`` spawned processes (each
    started with ``initializer(*initargs)``, and stopping when this process dies); in this
    process when one worker or item suffices."""
    if workers <= 1 or len(items) <= 1:
        if initializer is not None:
            initializer(*initargs)
        yield from map(function, items)
        return
    with _spawned(min(workers, len(items)), initializer, initargs) as pool:
        yield from pool.map(function, items, chunksize=1)


def _spawned(
    workers: int, initializer: Callable[..., None] | None, initargs: tuple[Any, ...]
) -> ProcessPoolExecutor:
    """A pool of ``workers`` spawned processes, each watching this one and started with
    ``initializer(*initargs)``."""
    # spawn, not fork: a Vulkan context does not survive a fork.
    return ProcessPoolExecutor(
        workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_start_worker,
        initargs=(os.getpid(), initializer, initargs),
    )


#: A mapper: ``function`` of each item, results in item order.
Mapper = Callable[[Callable[[Any], Any], Sequence[Any]], list[Any]]


def serial(function: Callable[[Any], Any], items: Sequence[Any]) -> list[Any]:
    """The mapper of one worker: ``function`` of each item, here."""
    return list(map(function, items))


@contextlib.contextmanager
def process_pool(workers: int) -> Iterator[Mapper]:
    """A mapper over ``workers`` spawned processes (stopping when this process dies), started
    once and kept for the block, for a stage that maps many small batches; with one worker,
    in this process."""
    if workers <= 1:
        yield serial
        return
    with _spawned(workers, None, ()) as pool:
        yield lambda function, items: list(
            pool.map(function, items, chunksize=max(1, len(items) // (4 * workers)))
        )
