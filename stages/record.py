"""DVC stage record: the recorder's default raw logs, one session per (category, format).

Reads params ``record``; writes session folders under ``data/raw/sim/`` (demonstration and
calibration recordings + ``rig.json``) and the truth of each under ``data/truth/sim/``, which
only the scoring stage reads.
"""

from __future__ import annotations

import logging
from pathlib import Path

from tqdm import tqdm

from pipeline.io import staged_folder
from pipeline.simrig.record_params import RecordParams
from pipeline.simrig.session_jobs import record_sessions, session_jobs
from pipeline.simrig.session_recorder import RecorderConfig
from pipeline.stage import open_stage
from pipeline.workers.executor import ExecutorParams, read_executor

log = logging.getLogger("record")


def main() -> None:
    stage = open_stage("record", __doc__)
    params = stage.typed(RecordParams)
    config = RecorderConfig(
        rig=params.rig(),
        marker_size_m=params.marker_size_m,
        markers_per_link=params.markers_per_link,
        calibration_views=params.calibration_views,
        room=params.room,
        clutter=params.clutter,
    )
    with staged_folder(params.output) as output, staged_folder(params.truth) as truth:
        record(params, config, output, truth, read_executor(stage.args.params))


def record(
    params: RecordParams, config: RecorderConfig, output: Path, truth: Path, executor: ExecutorParams
) -> None:
    """Every session into ``output`` (logs and rig.json) and ``truth`` (the recorder's truth)."""
    jobs = session_jobs(
        params.categories,
        params.per_category,
        params.formats,
        params.seed,
        (output, truth),
        config,
        params.elevation_by_category,
        params.layouts,
    )
    workers = params.workers
    log.info("recording %d sessions with %d worker(s)", len(jobs), workers)
    summaries = record_sessions(jobs, workers, executor)
    for summary in tqdm(summaries, total=len(jobs), desc="record", unit="session"):
        log.info(
            "%s: %d frames, %d markers of %.0f mm",
            summary["session"],
            summary["frames"],
            summary["markers"],
            summary["marker_size_m"] * 1000,
        )


if __name__ == "__main__":
    main()
