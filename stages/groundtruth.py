"""DVC stage groundtruth: each ingested session's ground-truth OKSM from its ArUco markers.

Reads params ``groundtruth`` and ``data/frames``; writes ``data/groundtruth/<session>.json``
(extrinsics and where they came from, the OKSM in camera 1's frame, per-part fits, the
parts left out as uncertain and why, marker tracks and triangulated corners) and
``plots/groundtruth/<session>.png``. The recorder's truth is never read here.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

from pipeline.fitting import FitConfig
from pipeline.groundtruth.fit import JointEvidence
from pipeline.groundtruth.groundtruth_params import GroundtruthParams
from pipeline.groundtruth.session import session_ground_truth
from pipeline.io import atomic_write_text, staged_folder
from pipeline.recordings.formats import RecordingError
from pipeline.stage import log_as_a_stage, open_stage
from pipeline.workers import fan_out
from pipeline.workers.executor import read_executor

log = logging.getLogger("groundtruth")


def main() -> None:
    stage = open_stage("groundtruth", __doc__)
    params = stage.typed(GroundtruthParams)
    config, evidence = params.fit_config(), params.evidence()
    frames = Path(params.frames)
    executor = read_executor(stage.args.params)
    with staged_folder(params.output) as output, staged_folder(params.pictures) as pictures:
        roots = sorted(p.parent for p in frames.glob("*/rig.json"))
        jobs = [SessionJob(root, config, evidence, params.corner_scale_m, output, pictures) for root in roots]
        for _ in fan_out(session_job, jobs, params.workers, log_as_a_stage, (), executor):
            pass


@dataclass(frozen=True)
class SessionJob:
    """One session's ground truth to find, as a worker gets it."""

    root: Path
    config: FitConfig
    evidence: JointEvidence
    corner_scale_m: float | None
    output: Path
    pictures: Path


def session_job(job: SessionJob) -> str:
    """``session`` of a job (in a worker); the session's name."""
    session(job)
    return job.root.name


def session(job: SessionJob) -> None:
    """One session's ground truth into the job's ``output`` and its picture into ``pictures``."""
    root, output = job.root, job.output
    try:
        result, _ = session_ground_truth(
            root, job.config, job.pictures / f"{root.name}.png", job.evidence, job.corner_scale_m
        )
    except (ValueError, RecordingError) as error:
        log.error("%s: no ground truth: %s", root.name, error)
        atomic_write_text(
            output / f"{root.name}.json", json.dumps({"session": root.name, "error": str(error)})
        )
        return
    joints = [(j["link"], j["type"]) for j in result["oksm"]["joints"]]
    log.info(
        "%s: extrinsics from %s, %.1f markers a frame, joints in order %s",
        root.name,
        result["extrinsics"]["source"],
        result["markers_per_frame"],
        joints,
    )
    for part, why in result["uncertain"].items():
        log.warning("%s: part %s left out of the ground truth as uncertain: %s", root.name, part, why)
    atomic_write_text(output / f"{root.name}.json", json.dumps(result) + "\n")


if __name__ == "__main__":
    main()
