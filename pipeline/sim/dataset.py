"""The simulated dataset: which samples to render, rendering them in parallel, sharding them.

Samples are planned from the config alone (so the same params give the same samples),
rendered by worker processes (each keeps one renderer alive), and written in plan order
whatever order the workers finish in, so the shards' content is deterministic. A sample that
fails is reported with its seed and skipped; the run fails only when the share of failures
passes ``max_failure_ratio``, and even then the samples that worked are written.
"""

from __future__ import annotations

import logging
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from pipeline.sim import partnet
from pipeline.sim.object_split import hash_share, split_objects
from pipeline.sim.procedural import CATEGORIES
from pipeline.sim.render import Renderer, make_renderer, resolve_backend
from pipeline.sim.sample import SampleSettings, SampleTask, Timings, render_sample
from pipeline.splits import split_counts
from pipeline.workers import PROCESSES, ExecutorParams, fan_out

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SimDatasetConfig:
    """What the simulated dataset holds and how it is made."""

    per_category: dict[str, int]
    """Procedural samples per category (each sample is a new object)."""
    partnet_dirs: tuple[str, ...] = ()
    """Folders searched for PartNet-Mobility objects (``mobility.urdf``); missing ones are skipped."""
    partnet_samples_per_object: dict[str, int] = field(
        default_factory=lambda: {"train": 6, "val": 4, "test": 4}
    )
    """Samples of each PartNet-Mobility object by its split (new demonstration and camera each)."""
    split_ratios: dict[str, float] = field(default_factory=lambda: {"train": 0.8, "val": 0.1, "test": 0.1})
    """Share of each split of the procedural samples, per category."""
    partnet_split_ratios: dict[str, float] = field(
        default_factory=lambda: {"train": 0.6, "val": 0.1, "test": 0.3}
    )
    """Share of each split of the PartNet-Mobility objects, by a hash of the object id (``object_split``)."""
    partnet_split_salt: str = ""
    """Salt of that hash: another salt, another split of the same objects."""
    partnet_unseen: tuple[str, ...] = ("table",)
    """PartNet categories kept out of training whole: all their objects go to ``test``."""
    held_out: tuple[str, ...] = ("furniture",)
    """Procedural categories kept out of training: all their samples go to ``test``."""
    seed: int = 0
    """Base seed; sample seeds are derived from it."""
    backend: str = "auto"
    """``auto``, ``sapien`` or ``open3d``."""
    workers: int = 2
    """Workers (1 with ``processes``: render in this process)."""
    executor: ExecutorParams = PROCESSES
    """Where the workers run."""
    max_failure_ratio: float = 0.05
    """Largest share of samples allowed to fail before the run fails."""
    settings: SampleSettings = field(default_factory=SampleSettings)
    """How each sample is rendered."""


@dataclass
class Outcome:
    """What came back for one task."""

    task: SampleTask
    row: dict[str, Any] | None
    error: str | None
    timings: Timings


@dataclass(frozen=True)
class DatasetPlan:
    """What a run renders: its samples, the real objects by split, and the objects refused."""

    tasks: list[SampleTask]
    """Every sample, in the order it is written."""
    objects: dict[str, dict[str, str]]
    """PartNet-Mobility object id -> category, split, set (seen / unseen) and folder."""
    refused: list[dict[str, str]]
    """Objects that cannot be demonstrated: folder and why (``partnet.refusal``)."""


def _object_number(name: str) -> int:
    """A stable number of an object folder: its PartNet id, else a hash of its name."""
    return int(name) if name.isdigit() else int(hash_share(name) * 1e6)


def _partnet_plan(config: SimDatasetConfig) -> DatasetPlan:
    folders = partnet.find_objects(list(config.partnet_dirs))
    refused, usable = [], []
    for folder in folders:
        reason = partnet.refusal(folder)
        if reason is None:
            usable.append(folder)
        else:
            log.warning("refused PartNet-Mobility object %s: %s", folder, reason)
            refused.append({"object_id": folder.name, "folder": str(folder), "error": reason})
    names = [folder.name for folder in usable]
    if len(set(names)) != len(names):
        twice = sorted({name for name in names if names.count(name) > 1})
        raise ValueError(f"PartNet-Mobility object ids found in two folders: {twice} ({config.partnet_dirs})")
    categories = {folder.name: partnet.category_of(folder) for folder in usable}
    splits = split_objects(
        categories, config.partnet_split_ratios, config.partnet_unseen, config.partnet_split_salt
    )
    objects, tasks = {}, []
    for folder in usable:
        object_id, split = folder.name, splits[folder.name]
        unseen = categories[object_id] in config.partnet_unseen
        objects[object_id] = {
            "category": categories[object_id],
            "split": split,
            "set": "unseen" if unseen else "seen",
            "folder": str(folder),
        }
        for k in range(int(config.partnet_samples_per_object.get(split, 0))):
            seed = config.seed * 10**9 + _object_number(object_id) * 100 + k
            tasks.append(
                SampleTask(
                    f"partnet-{object_id}-{k}", categories[object_id], "partnet", seed, split, str(folder)
                )
            )
    return DatasetPlan(tasks, objects, refused)


def plan_tasks(config: SimDatasetConfig) -> list[SampleTask]:
    """Every sample of the dataset, in the order it is written."""
    return plan_dataset(config).tasks


def plan_dataset(config: SimDatasetConfig) -> DatasetPlan:
    """The samples of the dataset (procedural first, then PartNet-Mobility), its real objects'
    splits and the objects refused."""
    unknown = sorted(set(config.per_category) - set(CATEGORIES))
    if unknown:
        raise ValueError(f"unknown categories in per_category: {unknown} (known: {', '.join(CATEGORIES)})")
    rng = np.random.default_rng(config.seed)
    tasks = []
    for category in CATEGORIES:
        count = int(config.per_category.get(category, 0))
        splits = ["test"] * count if category in config.held_out else split_counts(count, config.split_ratios)
        splits = [splits[i] for i in rng.permutation(count)]
        for k, split in enumerate(splits):
            seed = config.seed * 1_000_000 + k
            tasks.append(SampleTask(f"{category}-{seed}", category, "procedural", seed, split))
    real = _partnet_plan(config)
    return DatasetPlan(tasks + real.tasks, real.objects, real.refused)


# --- workers ---------------------------------------------------------------------------------
_worker: dict[str, Any] = {}


def _init_worker(backend: str, settings: SampleSettings, root: str) -> None:
    logging.basicConfig(level=logging.WARNING)
    _worker["renderer"] = make_renderer(backend)
    _worker["settings"] = settings
    Path(root).mkdir(parents=True, exist_ok=True)  # a Ray worker on another machine makes its own
    _worker["workdir"] = Path(tempfile.mkdtemp(dir=root))  # this worker's generated URDFs


def _run_task(task: SampleTask) -> Outcome:
    renderer: Renderer = _worker["renderer"]
    try:
        sample = render_sample(task, _worker["settings"], renderer, _worker["workdir"])
    except Exception as error:  # any failure of one object is reported, not fatal
        return Outcome(task, None, f"{type(error).__name__}: {error}", Timings())
    return Outcome(task, sample.row, None, sample.timings)


def render_tasks(tasks: Sequence[SampleTask], config: SimDatasetConfig, backend: str) -> Iterator[Outcome]:
    """Outcomes of ``tasks`` in plan order, rendered by ``config.workers`` processes; the
    workers' generated files live in one temporary folder this process removes at the end."""
    with tempfile.TemporaryDirectory(prefix="oksm-sim-") as root:
        yield from fan_out(
            _run_task, tasks, config.workers, _init_worker, (backend, config.settings, root), config.executor
        )


@dataclass
class RunReport:
    """What a run did, for the metrics file and the log."""

    backend: str
    samples: int = 0
    failures: list[dict[str, Any]] = field(default_factory=list)
    refused: list[dict[str, str]] = field(default_factory=list)
    """PartNet-Mobility objects refused before rendering (``DatasetPlan.refused``)."""
    objects: dict[str, dict[str, str]] = field(default_factory=dict)
    """The real objects by split (``DatasetPlan.objects``)."""
    seconds: float = 0.0
    timings: dict[str, float] = field(default_factory=dict)
    rejected_views: int = 0
    """Camera poses rejected over the samples written (``Timings.rejected_views``)."""

    def as_metrics(self, workers: int) -> dict[str, Any]:
        """Counts, failure share and throughput."""
        planned = self.samples + len(self.failures)
        return {
            "backend": self.backend,
            "samples": self.samples,
            "failed": len(self.failures),
            "failure_ratio": len(self.failures) / planned if planned else 0.0,
            "views_rejected": self.rejected_views,
            "partnet_objects": len(self.objects),
            "partnet_refused": len(self.refused),
            "partnet_objects_by_split": {
                split: sum(entry["split"] == split for entry in self.objects.values())
                for split in sorted({entry["split"] for entry in self.objects.values()})
            },
            "sequences_per_second": self.samples / self.seconds if self.seconds else 0.0,
            "sequences_per_second_per_worker": self.samples / self.seconds / max(workers, 1)
            if self.seconds
            else 0.0,
            "seconds_per_sequence": {k: v / max(self.samples, 1) for k, v in self.timings.items()},
        }


def render_dataset(
    config: SimDatasetConfig,
    write_row: Callable[[str, dict[str, Any]], None],
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> RunReport:
    """Render every planned sample and hand each row, in plan order, to ``write_row(split, row)``."""
    plan = plan_dataset(config)
    tasks = plan.tasks
    backend = resolve_backend(config.backend)
    report = RunReport(
        backend,
        refused=plan.refused,
        objects=plan.objects,
        timings={"build": 0.0, "render": 0.0, "sample": 0.0},
    )
    log.info("rendering %d samples with %s on %d worker(s)", len(tasks), backend, config.workers)
    start = time.perf_counter()
    progress = tqdm(render_tasks(tasks, config, backend), total=len(tasks), unit="seq", desc="render")
    for outcome in progress:
        if outcome.row is None:
            task = outcome.task
            log.warning("skipped %s (%s, seed %d): %s", task.sample_id, task.source, task.seed, outcome.error)
            report.failures.append(
                {
                    "sample_id": task.sample_id,
                    "seed": task.seed,
                    "source": task.source,
                    "folder": task.folder,
                    "error": outcome.error,
                }
            )
            continue
        write_row(outcome.task.split, outcome.row)
        if on_row is not None:
            on_row(outcome.row)
        report.samples += 1
        for key in report.timings:
            report.timings[key] += getattr(outcome.timings, key)
        report.rejected_views += outcome.timings.rejected_views
    report.seconds = time.perf_counter() - start
    return report
