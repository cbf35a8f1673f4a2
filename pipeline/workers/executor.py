"""The ``executor`` params block, typed: where a stage's fan-out runs (this machine or Ray)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import yaml
from pydantic import ConfigDict, Field

from pipeline.params import validate_block


@dataclass(frozen=True)
class ExecutorParams:
    """Where the stages' items (samples, sessions, trials, trainings) are worked on.

    The outputs do not depend on it: each item is seeded by itself and the stage alone writes
    the results, in item order. So it is not a DVC param of any stage (``dvc repro -f`` reruns
    a stage elsewhere)."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    kind: Literal["processes", "ray"] = "processes"
    """processes: spawned processes on this machine, nothing to start; ray: Ray Core actors."""
    address: str | None = None
    """ray: null starts a local Ray for the stage; else the cluster to join (``auto``, ``ray://head:10001``)."""
    workers: Annotated[int, Field(gt=0)] | None = None
    """ray: actors at once; null: the stage's own ``workers`` (local) or the cluster's CPUs."""
    retries: Annotated[int, Field(ge=0)] = 2
    """ray: times an item whose worker died is run again on a fresh worker."""


def read_executor(path: str | Path) -> ExecutorParams:
    """The ``executor`` block of a params file (none: processes); a bad value names the key."""
    path = Path(path)
    data = yaml.safe_load(path.read_text()) or {}
    return validate_block(data.get("executor") or {}, ExecutorParams, "executor", path)
