"""Many recording sessions at once: the record stage's jobs, shared out to worker processes.

Each session is seeded by its own job alone, so the logs are the same whatever the number of
workers; the workers overlap one session's single-threaded image work (supersampling, noise,
message encoding) with another's rendering.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from pipeline.sim import procedural
from pipeline.simrig.session_recorder import RecorderConfig, record_session
from pipeline.workers import PROCESSES, ExecutorParams, fan_out


@dataclass(frozen=True)
class SessionJob:
    """One session the recorder is asked for."""

    category: str
    """Procedural category of the object."""
    seed: int
    """Seeds the object, the rig, the demonstration and the noise."""
    fmt: str
    """Log format: ros1, ros2_sqlite3, ros2_mcap or mcap."""
    folder: Path
    """Session folder the logs and ``rig.json`` go to."""
    truth: Path
    """File the session's truth goes to (read only by the scoring)."""
    config: RecorderConfig
    """The rig and what is recorded (a category may have its own rig placement)."""


def session_jobs(
    categories: Sequence[str],
    per_category: int,
    formats: Sequence[str],
    seed: int,
    folders: tuple[Path, Path],
    config: RecorderConfig,
    elevations: Mapping[str, tuple[float, float]] | None = None,
    layouts: Sequence[str] = ("realsense",),
) -> list[SessionJob]:
    """``per_category`` sessions of each category, formats and topic layouts cycled over them,
    seeds ``1000 seed + k``; named ``<category>-<seed>-<format>`` in ``folders`` (logs, truth).
    A category in ``elevations`` gets its own range of rig elevation (degrees)."""
    unknown = sorted(set(elevations or {}) - set(procedural.CATEGORIES))
    if unknown:
        raise ValueError(
            f"rig elevations given for unknown categories {unknown} (known: {sorted(procedural.CATEGORIES)})"
        )
    jobs = []
    for k, category in enumerate(c for c in categories for _ in range(per_category)):
        fmt, session_seed = formats[k % len(formats)], seed * 1000 + k
        name = f"{category}-{session_seed}-{fmt}"
        placed = replace(config, layout=layouts[k % len(layouts)])
        if elevations and category in elevations:
            placed = replace(placed, rig=replace(config.rig, elevation_deg=elevations[category]))
        jobs.append(
            SessionJob(category, session_seed, fmt, folders[0] / name, folders[1] / f"{name}.json", placed)
        )
    return jobs


def _record(job: SessionJob) -> dict[str, Any]:
    try:
        return record_session(job.folder, job.category, job.seed, job.fmt, job.config, job.truth)
    except Exception as error:  # named, and in a form any worker can send back (with its traceback)
        raise RuntimeError(f"session {job.folder.name}: {type(error).__name__}: {error}") from error


def record_sessions(
    jobs: Sequence[SessionJob], workers: int, executor: ExecutorParams = PROCESSES
) -> Iterator[dict[str, Any]]:
    """Record every job with ``workers`` workers of ``executor``; yields each session's summary in job order.
    A session that fails raises a RuntimeError naming it and its error."""
    yield from fan_out(_record, jobs, workers, executor=executor)
