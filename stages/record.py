"""DVC stage record: the recorder's default raw logs, one session per (category, format).

Reads params ``record``; writes session folders under ``data/raw/sim/`` (demonstration and
calibration recordings + ``rig.json``) and the truth of each under ``data/truth/sim/``, which
only the scoring stage reads.
"""

from __future__ import annotations

import logging
import shutil
from pathlib import Path

from tqdm import tqdm

from pipeline.recorder.record import RecorderConfig
from pipeline.recorder.rig import RigConfig
from pipeline.recorder.sessions import record_sessions, session_jobs
from pipeline.stage import open_stage

log = logging.getLogger("record")


def main() -> None:
    params = open_stage("record", __doc__).params
    rig = RigConfig(
        width=int(params["width"]),
        height=int(params["height"]),
        focal=float(params["focal"]),
        rate_hz=float(params["rate_hz"]),
        baseline=float(params["baseline"]),
        distance_scale=float(params["distance_scale"]),
        elevation_deg=(float(params["elevation_deg"][0]), float(params["elevation_deg"][1])),
        shader=str(params.get("shader", RigConfig.shader)),
    )
    config = RecorderConfig(rig=rig, calibration_views=int(params["calibration_views"]))
    elevations = {
        c: (float(r[0]), float(r[1])) for c, r in (params.get("elevation_by_category") or {}).items()
    }
    output, truth = Path(params["output"]), Path(params["truth"])
    for folder in (output, truth):
        shutil.rmtree(folder, ignore_errors=True)
        folder.mkdir(parents=True)
    jobs = session_jobs(
        list(params["categories"]),
        int(params["per_category"]),
        list(params["formats"]),
        int(params["seed"]),
        (output, truth),
        config,
        elevations,
    )
    workers = int(params["workers"])
    log.info("recording %d sessions with %d worker(s)", len(jobs), workers)
    summaries = record_sessions(jobs, workers)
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
