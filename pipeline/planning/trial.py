"""Planning trials on test samples: for each sample's object, execute the predicted OKSM and the
true one (the upper bound) with the arm, and summarise success per category.

The contact points are the user's input (where to take each part, in the order to operate
them): the true handles of the sample's object, in its manipulation order. Planned joint k
works handle k; a prediction with fewer joints leaves the rest unopened, one with more has
joints with no handle (both count against it).
"""

from __future__ import annotations

import logging
import tempfile
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.evaluation.test_objects import rebuilt_object
from pipeline.oksm import OKSM, oksm_from_dict
from pipeline.planning.adapt import AdaptConfig, straight_pulls
from pipeline.planning.execute import ExecutionConfig, execute
from pipeline.planning.outcome import ExecutionResult, JointOutcome
from pipeline.planning.paths import PathConfig, transform_oksm
from pipeline.planning.robot import RobotConfig
from pipeline.scoring.summary import paired_successes, proportion_ci
from pipeline.workers import PROCESSES, ExecutorParams, fan_out

log = logging.getLogger(__name__)
#: The plans each object is executed with: the predicted OKSM open loop and closed loop
#: (``adapt.py``); the closed loop from straight pulls, with only the prediction's joint
#: count, order and openings (the control: what its axes add); the true OKSM open loop (the
#: upper bound).
PLANS = ("predicted", "adaptive", "straight", "true")
#: Plans executed closed loop.
CLOSED_LOOP = ("adaptive", "straight")
#: Plans whose execution is pictured (the first object of each category).
PICTURED = ("predicted", "adaptive")
#: What a worker needs of a test sample's row (``folder``: a PartNet object's, else empty).
JOB_COLUMNS = ("sample_id", "category", "source", "seed", "camera_pose", "oksm", "folder")
#: Sources whose objects are rebuilt and executed.
SOURCES = ("procedural", "partnet")


@dataclass(frozen=True)
class TrialConfig:
    """Everything a planning trial needs."""

    robot: RobotConfig
    """The arm."""
    paths: PathConfig = field(default_factory=PathConfig)
    """Path steps and targets."""
    execution: ExecutionConfig = field(default_factory=ExecutionConfig)
    """Simulation and success thresholds."""
    adapt: AdaptConfig = field(default_factory=AdaptConfig)
    """How the ``adaptive`` plan refits the predicted joints to the held handle's path."""
    pictures: int = 0
    """Pictures per joint of the first object of each category, each plan of ``PICTURED`` (0: none)."""
    max_joints: int = 3
    """Joints a PartNet object's demonstration operated (as rendered: ``render_sim.max_joints``)."""
    real_size: bool = True
    """Whether PartNet objects were rendered at real sizes (``render_sim.partnet_real_size``)."""


@dataclass
class Trial:
    """One object executed with one plan."""

    sample_id: str
    """The test sample."""
    source: str
    """``procedural`` or ``partnet``."""
    plan: str
    """One of ``PLANS``."""
    result: ExecutionResult
    """What happened."""
    missing: int = 0
    """True joints the plan has no joint for (left unopened)."""

    @property
    def success(self) -> bool:
        """Every true joint opened (and no planned joint failed)."""
        return self.result.success and self.missing == 0


@dataclass(frozen=True)
class _ObjectJob:
    """One object's executions, as a worker process receives them."""

    row: dict[str, Any]
    """The test sample's ``JOB_COLUMNS``."""
    predicted: OKSM
    """Its predicted OKSM (camera frame)."""
    config: TrialConfig
    """The arm, paths and thresholds."""
    pictures: int
    """Pictures per joint of each ``PICTURED`` plan's execution (0: none)."""


def _object_trials(job: _ObjectJob) -> list[Trial]:
    """Both plans of one object, each on a freshly built scene."""
    row, config = job.row, job.config
    trials = []
    try:
        with tempfile.TemporaryDirectory(prefix="oksm-plan-") as workdir:
            obj = rebuilt_object(row, Path(workdir), config.max_joints, config.real_size)
            world_from_camera = np.asarray(row["camera_pose"], np.float64).reshape(4, 4)
            truth = transform_oksm(oksm_from_dict(row["oksm"]), world_from_camera)
            grasps = [joint.contact_pose for joint in truth.joints]
            for plan_name in PLANS:
                plan = truth if plan_name == "true" else transform_oksm(job.predicted, world_from_camera)
                if plan_name == "straight":
                    plan = straight_pulls(plan, grasps)
                pictures = job.pictures if plan_name in PICTURED else 0
                execution = config.execution
                if plan_name in CLOSED_LOOP:
                    execution = replace(execution, adapt=config.adapt)
                used = min(plan.dof, len(grasps))
                extra = plan.dof - used
                trimmed = OKSM(plan.object_id, plan.category, "prediction", plan.frames, plan.joints[:used])
                result = execute(
                    obj, trimmed, grasps[:used], truth, config.robot, config.paths, execution, pictures
                )
                result.joints += [
                    JointOutcome(used + k, "", plan.joints[used + k].type.value, 0.0, reason="no such handle")
                    for k in range(extra)
                ]
                trial = Trial(
                    str(row["sample_id"]), str(row["source"]), plan_name, result, len(grasps) - used
                )
                trials.append(trial)
    except Exception as error:  # named, and in a form any worker can send back (with its traceback)
        name = f"{type(error).__name__}: {error}"
        raise RuntimeError(f"planning trial of {row['sample_id']}: {name}") from error
    return trials


def run_trials(
    rows: Iterable[dict[str, Any]],
    predicted: dict[str, OKSM],
    config: TrialConfig,
    workers: int = 1,
    executor: ExecutorParams = PROCESSES,
) -> list[Trial]:
    """Execute ``predicted[sample_id]`` (camera frame) and each row's true OKSM on the row's
    object (rebuilt from its category and seed, a PartNet one from its ``folder`` too),
    ``workers`` objects at a time on ``executor`` (each execution builds its own scene, so the outcomes do not
    depend on ``workers``); the grasps are the true handles the demonstration held."""
    jobs, pictured = [], set()
    for row in rows:
        if row["source"] not in SOURCES:
            raise ValueError(f"planning trial of {row['sample_id']}: unknown source {row['source']!r}")
        category = str(row["category"])
        pictures = config.pictures if category not in pictured else 0
        if pictures:
            pictured.add(category)
        kept = {name: row.get(name, "") for name in JOB_COLUMNS}  # not the clouds: workers rebuild it
        jobs.append(_ObjectJob(kept, predicted[row["sample_id"]], config, pictures))
    trials: list[Trial] = []
    for found in fan_out(_object_trials, jobs, workers, executor=executor):
        for trial in found:
            log.info(
                "%s %s: %s (%s)",
                trial.sample_id,
                trial.plan,
                "success" if trial.success else "failure",
                "; ".join(j.reason for j in trial.result.joints if j.reason) or "every joint opened",
            )
        trials += found
    return trials


def _rate(values: list[bool]) -> float:
    return round(float(np.mean(values)), 4) if values else float("nan")


def summarise_sources(trials: list[Trial], sets: dict[str, str] | None = None) -> dict[str, Any]:
    """Per source with trials (procedural, partnet): ``summarise``, each plan's success as a
    share of the true OKSMs' (``success_ratio`` for the predicted one open loop,
    ``<plan>_ratio`` for the closed loops), and the object-by-object tests of ``PAIRS``; with
    ``sets`` (sample id to test set), a source whose trials fall in two sets or more also
    has all of that per set, under ``by_set``."""
    sets = sets or {}
    summary: dict[str, Any] = {}
    for source in SOURCES:
        chosen = [t for t in trials if t.source == source]
        if chosen:
            summary[source] = _summarised(chosen)
            names = sorted({sets[t.sample_id] for t in chosen if t.sample_id in sets})
            if len(names) > 1:
                summary[source]["by_set"] = {
                    name: _summarised([t for t in chosen if sets.get(t.sample_id) == name]) for name in names
                }
    return summary


def _summarised(trials: list[Trial]) -> dict[str, Any]:
    """``summarise`` of ``trials``, the plans' success ratios to the true OKSMs' and ``_paired``."""
    block = summarise(trials)
    true = block["true"]["success"]
    for plan_name in PLANS[:-1]:
        ratio = "success_ratio" if plan_name == "predicted" else f"{plan_name}_ratio"
        block[ratio] = round(block[plan_name]["success"] / true, 4) if true else None
    block["paired"] = _paired(trials)
    return block


#: Plans compared object by object (exact McNemar tests): each against the true OKSM, and
#: the closed loop on the predicted axes against the straight pulls.
PAIRS = (("predicted", "true"), ("adaptive", "true"), ("straight", "true"), ("adaptive", "straight"))


def _paired(trials: list[Trial]) -> dict[str, dict[str, float | int]]:
    """``paired_successes`` of each pair of ``PAIRS``, over the objects both plans ran on."""
    by_plan = {name: {t.sample_id: t.success for t in trials if t.plan == name} for name in PLANS}
    paired = {}
    for first, second in PAIRS:
        objects = sorted(set(by_plan[first]) & set(by_plan[second]))
        if objects:
            record = paired_successes(
                [by_plan[first][o] for o in objects], [by_plan[second][o] for o in objects]
            )
            paired[f"{first}_vs_{second}"] = {
                k: float(f"{v:.3g}") if isinstance(v, float) else v for k, v in record.items()
            }
    return paired


def summarise(trials: list[Trial]) -> dict[str, Any]:
    """Per plan: success rate overall and per category, and the execution measures."""
    summary: dict[str, Any] = {}
    for plan_name in PLANS:
        chosen = [t for t in trials if t.plan == plan_name]
        by_category: dict[str, list[bool]] = defaultdict(list)
        for trial in chosen:
            by_category[trial.result.category].append(trial.success)
        joints = [j for t in chosen for j in t.result.joints if j.target > 0]
        summary[plan_name] = {
            "objects": len(chosen),
            "success": _rate([t.success for t in chosen]),
            "success_ci95": _interval([t.success for t in chosen]),
            "success_by_category": {name: _rate(v) for name, v in sorted(by_category.items())},
            "unreachable": sum(not t.result.reachable for t in chosen),
            "opening_share_mean": round(float(np.mean([j.share for j in joints])), 4) if joints else None,
            "ik_failure_share": round(
                sum(j.ik_failures for j in joints) / max(1, sum(j.waypoints for j in joints)), 4
            ),
            "deviation_cm_median": _median([100 * j.deviation for j in joints]),
            "deviation_cm_max": _max([100 * j.deviation for j in joints]),
            "path_error_cm_median": _median([100 * j.path_error for j in joints]),
            "force_n_median": _median([j.force for j in joints]),
            "force_n_max": _max([j.force for j in joints]),
            "refits_mean": round(float(np.mean([j.refits for j in joints])), 2) if joints else None,
        }
    return summary


def _interval(flags: list[bool]) -> list[float] | None:
    """The Wilson 95 % interval of a success rate."""
    found = proportion_ci(flags)
    low, high = found["ci95_low"], found["ci95_high"]
    return None if low is None or high is None else [round(float(low), 4), round(float(high), 4)]


def _median(values: list[float]) -> float | None:
    return round(float(np.median(values)), 3) if values else None


def _max(values: list[float]) -> float | None:
    return round(float(np.max(values)), 3) if values else None


def report(trials: list[Trial]) -> str:
    """A Markdown table: one line per object and plan, with why it failed."""
    lines = [
        "| sample | category | plan | result | opening reached | IK failures | deviation (cm) "
        "| force (N) | why |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for trial in trials:
        joints = trial.result.joints
        reasons = [f"joint {j.index + 1}: {j.reason}" for j in joints if j.reason]
        if trial.missing:
            reasons.append(f"{trial.missing} true joint(s) not predicted")
        if not trial.result.reachable:
            reasons.insert(0, "the arm cannot reach every grasp from any placement tried")
        lines.append(
            f"| {trial.sample_id} | {trial.result.category} | {trial.plan} | "
            f"{'success' if trial.success else 'failure'} | "
            + ", ".join(f"{100 * j.share:.0f}%" for j in joints if j.target > 0)
            + f" | {sum(j.ik_failures for j in joints)} | "
            + ", ".join(f"{100 * j.deviation:.1f}" for j in joints if j.target > 0)
            + " | "
            + ", ".join(f"{j.force:.0f}" for j in joints if j.target > 0)
            + f" | {'; '.join(reasons)} |"
        )
    return "\n".join(lines) + "\n"
