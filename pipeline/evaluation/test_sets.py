"""Every model on every test set, with the paper's metrics (``pipeline.scoring``)."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from pipeline.evaluation.analytic import analytic_oksm
from pipeline.evaluation.frame_axes import frame_axes_oksm
from pipeline.networks.predict import predict
from pipeline.networks.targets import BATCH_COLUMNS, object_frame
from pipeline.oksm import OKSM, oksm_from_dict
from pipeline.refinement.refine import Refinement, refined_item
from pipeline.scoring.comparison import SampleComparison, compare
from pipeline.shards.info import DatasetInfo
from pipeline.shards.reader import open_dataset
from pipeline.training.loop import load_checkpoint
from pipeline.training.model_card import DEFAULT_POINTS, trained_points
from pipeline.workers.processes import Mapper, serial

#: Columns evaluation reads: the model inputs, the ids and categories of the reports,
#: ``point_link`` for the analytic reference and the camera for the pictures.
COLUMNS = [*BATCH_COLUMNS, "sample_id", "object_id", "category", "source", "point_link", "camera_intrinsics"]
#: Model sources that name a reference rather than a checkpoint: the joint fitting on the true
#: segmentation (``analytic``) and the true axes on the object frame's (``frame_axes``).
REFERENCES = ("analytic", "frame_axes")


@dataclass(frozen=True)
class TestSet:
    """Samples of one split of a dataset, optionally filtered."""

    name: str
    """Name in the metrics (e.g. ``sim_test``)."""
    root: str
    """Dataset folder."""
    split: str
    """Split read."""
    keep: Callable[[dict[str, Any]], bool] | None = None
    """Which rows (category, source, ...) belong to the set; None keeps all."""


@dataclass
class Evaluated:
    """One sample's prediction against its truth."""

    sample_id: str
    category: str
    predicted: OKSM
    true: OKSM
    comparison: SampleComparison
    points: np.ndarray | None
    """(T, N, 3) the sample's points (camera frame), kept for the first ``keep_points``
    samples of a set only (for pictures; a whole test set's clouds would fill the memory)."""
    intrinsics: np.ndarray
    """(3, 3) K of the sample's camera."""


def load_predictor(source: str | Path, points: int | None = None) -> tuple[nn.Module | str, int]:
    """The predictor a model source names (a checkpoint path, or one of ``REFERENCES``) and the
    points per frame it should see: ``points`` when given, else as many as the checkpoint was
    trained on (``DEFAULT_POINTS`` for a reference). A broken checkpoint: ValueError."""
    if str(source) in REFERENCES:
        return str(source), points or DEFAULT_POINTS
    model, card = load_checkpoint(source)
    return model, points or trained_points(card)


def _groups(test_set: TestSet, columns: Sequence[str] = COLUMNS) -> Iterator[dict[str, Any]]:
    """The set's rows, ``columns`` of them (``category`` and ``source`` among them), a row group at a time."""
    if test_set.split not in DatasetInfo.read(Path(test_set.root)).splits:
        return  # a split that holds no samples (few recordings): the set is empty
    dataset = open_dataset(test_set.root, test_set.split)
    for group in dataset.iter_arrays(columns):
        keep = [
            i
            for i in range(len(group["sample_id"]))
            if test_set.keep is None or test_set.keep({k: group[k][i] for k in ("category", "source")})
        ]
        if keep:
            yield {
                k: (v[keep] if isinstance(v, np.ndarray) else [v[i] for i in keep]) for k, v in group.items()
            }


def evaluate(
    predictor: nn.Module | str,
    test_set: TestSet,
    points: int = DEFAULT_POINTS,
    batch_size: int = 32,
    keep_points: int = 1,
    draws: int = 1,
    seed: int = 0,
    mirror: bool = False,
    refinement: Refinement | None = None,
    mapper: Mapper = serial,
) -> list[Evaluated]:
    """Predict every sample of ``test_set`` with a model, or with a reference (``"analytic"``:
    the fit on the true segmentation; ``"frame_axes"``: the true axes turned onto the object
    frame's), and compare each prediction with the truth (slot pairing); a model
    sees ``draws`` point subsets of each sample (each also mirrored with ``mirror``), its
    predictions combined (``predict``), drawn from a generator seeded with ``seed``; a model's
    predictions are then refined by ``refinement`` when one is given, a batch at a time
    through ``mapper`` (``workers.processes.process_pool``'s; by default in this process)."""
    results: list[Evaluated] = []
    generator = torch.Generator().manual_seed(seed)
    for group in _groups(test_set):
        for start in range(0, len(group["sample_id"]), batch_size):
            rows = {k: v[start : start + batch_size] for k, v in group.items()}
            truths = [oksm_from_dict(o) for o in rows["oksm"]]
            if isinstance(predictor, str):
                predicted = _reference(predictor, rows, truths)
            else:
                predicted = predict(
                    predictor,
                    np.array(rows["points"]),
                    [t.object_id for t in truths],
                    [t.category for t in truths],
                    [t.source for t in truths],
                    points,
                    generator,
                    np.array(rows["camera_pose"]),
                    np.array(rows["front_yaw"]),
                    draws,
                    mirror,
                )
                if refinement is not None:
                    jobs = [(refinement, p, *_clouds_and_frame(rows, k)) for k, p in enumerate(predicted)]
                    predicted = mapper(refined_item, jobs)
            for k, (p, t) in enumerate(zip(predicted, truths, strict=True)):
                results.append(
                    Evaluated(
                        str(rows["sample_id"][k]),
                        t.category,
                        p,
                        t,
                        compare(p, t),
                        np.asarray(rows["points"][k]) if len(results) < keep_points else None,
                        np.asarray(rows["camera_intrinsics"][k], np.float64),
                    )
                )
    return results


def _clouds_and_frame(rows: dict[str, Any], index: int) -> tuple[np.ndarray, np.ndarray]:
    """Row ``index``'s clouds (T, N, 3) and object frame (3, 3): what its refinement reads."""
    points = np.asarray(rows["points"][index], np.float64)
    pose = rows["camera_pose"][index]
    world_from_camera = None if pose is None else np.asarray(pose, np.float64).reshape(4, 4)
    yaw = rows["front_yaw"][index]
    return points, object_frame(world_from_camera, points, None if yaw is None else float(yaw))


def _reference(name: str, rows: dict[str, Any], truths: list[OKSM]) -> list[OKSM]:
    """The OKSMs reference ``name`` (one of ``REFERENCES``) gives for a batch of rows."""
    if name == "analytic":
        return [
            analytic_oksm(p.astype(np.float64), link, t.object_id, t.category, t.source)
            for p, link, t in zip(rows["points"], rows["point_link"], truths, strict=True)
        ]
    if name == "frame_axes":
        return [
            frame_axes_oksm(
                t,
                np.asarray(p, np.float64),
                None if pose is None else np.asarray(pose, np.float64).reshape(4, 4),
                None if yaw is None else float(yaw),
            )
            for t, p, pose, yaw in zip(
                truths, rows["points"], rows["camera_pose"], rows["front_yaw"], strict=True
            )
        ]
    raise ValueError(f"unknown reference {name!r} (known: {REFERENCES})")


def by_sample(evaluated: list[Evaluated]) -> dict[str, SampleComparison]:
    """Sample id -> comparison, for pairing two models' results (``paired_summary``)."""
    found = {e.sample_id: e.comparison for e in evaluated}
    if len(found) != len(evaluated):
        raise ValueError(f"{len(evaluated) - len(found)} sample ids occur twice in one test set")
    return found


def set_rows(test_set: TestSet, columns: Sequence[str]) -> Iterator[dict[str, Any]]:
    """The set's rows one at a time, ``columns`` of them (``category`` and ``source`` among them)."""
    for group in _groups(test_set, columns):
        for i in range(len(group["sample_id"])):
            yield {k: v[i] for k, v in group.items()}


def unseen_categories(root: str | Path) -> set[str]:
    """The real-object categories a dataset kept out of training whole (``meta/info.json``)."""
    try:
        objects = DatasetInfo.read(Path(root)).objects
    except FileNotFoundError:
        return set()
    return {entry["category"] for entry in objects.values() if entry.get("set") == "unseen"}


def _source_and_categories(
    source: str, categories: set[str], inside: bool
) -> Callable[[dict[str, Any]], bool]:
    """Rows of ``source`` whose category is (``inside``) or is not among ``categories``."""
    return lambda row: bool(row["source"] == source and (row["category"] in categories) == inside)


def default_test_sets(sim: str | Path, real: str | Path, held_out: tuple[str, ...]) -> list[TestSet]:
    """The sets that decide: PartNet-Mobility test objects of the categories trained on
    (``partnet_test``) and of the category kept out (``partnet_unseen``), the recordings' test
    split; and the procedural test objects of the training categories (``sim_test``) and of
    the held-out ones (``held_out``), the regression checks."""
    unseen = unseen_categories(sim)
    return [
        TestSet("partnet_test", str(sim), "test", _source_and_categories("partnet", unseen, False)),
        TestSet("partnet_unseen", str(sim), "test", _source_and_categories("partnet", unseen, True)),
        TestSet("sim_test", str(sim), "test", _source_and_categories("procedural", set(held_out), False)),
        TestSet("held_out", str(sim), "test", _source_and_categories("procedural", set(held_out), True)),
        TestSet("recordings", str(real), "test"),
    ]
