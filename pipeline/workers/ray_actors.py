"""The ``ray`` executor: a function mapped over items by Ray actors, results in item order.

Each actor is one worker: it runs the stage's initializer once (SAPIEN's scene, the software
Vulkan driver) and then item after item, as a spawned process does. An actor that dies is
restarted and its item run again (``retries``); an item that raises raises here, as its own
exception type. A local Ray (``address`` null) lives for one map and listens on loopback only.
"""

from __future__ import annotations

import logging
import os
import sys
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

from pipeline.workers.executor import ExecutorParams

Item = TypeVar("Item")
Result = TypeVar("Result")
log = logging.getLogger(__name__)

#: Environment the workers must share with the stage: the renderer's driver, shader cache, malloc.
FORWARDED_ENV = ("VK_ICD_FILENAMES", "MESA_SHADER_CACHE_DIR", "GLIBC_TUNABLES", "OMP_NUM_THREADS")

#: A local Ray: quiet, and every socket on loopback (without it Ray takes the external address).
LOCAL_ENV = {
    "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",
    "RAY_USAGE_STATS_ENABLED": "0",
    "RAY_AUTH_MODE": "disabled",
}

#: Shared memory a local Ray keeps for results (bytes); more spills to disk.
LOCAL_OBJECT_STORE = 512 * 1024 * 1024


class Worker:
    """One Ray actor: the stage's initializer once, then ``run`` per item."""

    def __init__(self, initializer: Callable[..., None] | None, initargs: tuple[Any, ...]) -> None:
        if initializer is not None:
            initializer(*initargs)

    def run(self, function: Callable[[Any], Any], item: Any) -> tuple[str, Any]:
        """The address of this worker's node, and ``function(item)``."""
        import ray

        return str(ray.util.get_node_ip_address()), function(item)  # type: ignore[no-untyped-call]


def set_local_environment() -> None:
    """``LOCAL_ENV`` into this process's environment (kept where already set). Ray reads it when
    first imported, so this comes before ``import ray``; a Ray imported earlier keeps its own."""
    if "ray" in sys.modules and any(name not in os.environ for name in LOCAL_ENV):
        log.warning("ray was imported before its local settings were made: it may listen beyond loopback")
    for name, value in LOCAL_ENV.items():
        os.environ.setdefault(name, value)


def _connect(params: ExecutorParams, workers: int) -> bool:
    """Start or join Ray unless already connected; whether this call started the connection."""
    if params.address is None:
        set_local_environment()
    import ray

    if ray.is_initialized():
        return False
    env = {name: os.environ[name] for name in FORWARDED_ENV if name in os.environ}
    if params.address is None:
        ray.init(
            num_cpus=workers,
            include_dashboard=False,
            object_store_memory=LOCAL_OBJECT_STORE,
            runtime_env={"env_vars": env},
            logging_level=logging.WARNING,
        )
    else:
        ray.init(address=params.address, runtime_env={"env_vars": env}, logging_level=logging.WARNING)
    return True


def actor_count(params: ExecutorParams, workers: int, items: int) -> int:
    """Actors for ``items``: the executor's ``workers``, else the stage's (local) or the cluster's CPUs."""
    import ray

    if params.workers is not None:
        wanted = params.workers
    elif params.address is None:
        wanted = workers
    else:
        wanted = max(1, int(ray.cluster_resources().get("CPU", 1)))
    return max(1, min(wanted, items))


def ray_map(
    function: Callable[[Item], Result],
    items: Sequence[Item],
    workers: int,
    params: ExecutorParams,
    initializer: Callable[..., None] | None = None,
    initargs: tuple[Any, ...] = (),
) -> Iterator[Result]:
    """``function`` of each item, in item order, by Ray actors (each started with
    ``initializer(*initargs)``); a local Ray gets ``workers`` CPUs."""
    started = _connect(params, params.workers or workers)
    import ray
    from ray.util import ActorPool

    actors: list[Any] = []
    try:
        count = actor_count(params, workers, len(items))
        remote = ray.remote(num_cpus=1, max_restarts=params.retries, max_task_retries=params.retries)(Worker)
        actors = [remote.remote(initializer, initargs) for _ in range(count)]
        log.info("%d item(s) on %d Ray actor(s)", len(items), count)
        pool = ActorPool(actors)
        by_node: Counter[str] = Counter()
        for node, result in pool.map(lambda actor, item: actor.run.remote(function, item), list(items)):
            by_node[node] += 1
            yield result
        log.info("items by Ray node: %s", ", ".join(f"{node} {n}" for node, n in sorted(by_node.items())))
    finally:
        for actor in actors:
            ray.kill(actor, no_restart=True)
        if started:
            ray.shutdown()
