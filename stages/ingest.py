"""DVC stage ingest: every session's recordings to ``frame`` tables.

Reads params ``ingest``; writes ``data/frames/<session>/{demo,calibration}``,
``data/frames/report.json`` (per session: frames, unpaired messages, MB/s, or why it was
refused) and ``metrics/ingest.json`` (totals).
A session that cannot be read is reported and skipped; with ``strict: true`` the stage fails.
"""

from __future__ import annotations

import json
import logging
import shutil
from pathlib import Path

from pipeline.evaluation import write_metrics
from pipeline.recordings.formats import RecordingError
from pipeline.recordings.frames import check_frame_compression, ingest_session
from pipeline.recordings.ingest import CameraTopics, IngestConfig
from pipeline.recordings.sessions import find_sessions
from pipeline.shards.provenance import Provenance
from pipeline.stage import open_stage

log = logging.getLogger("ingest")


def main() -> None:
    stage = open_stage("ingest", __doc__)
    params, args = stage.params, stage.args
    cameras = params.get("cameras")
    config = IngestConfig(
        cameras=tuple(CameraTopics(**c) for c in cameras) if cameras else None,  # type: ignore[arg-type]
        pair_tolerance_ms=float(params["pair_tolerance_ms"]),
    )
    compression = params["compression"]
    try:
        check_frame_compression(compression)
    except ValueError as error:
        raise SystemExit(f"{args.params}: ingest.{error}") from None
    output = Path(params["output"])
    shutil.rmtree(output, ignore_errors=True)
    output.mkdir(parents=True)
    report: dict[str, object] = {}
    failed = 0
    for session in find_sessions(list(params["folders"])):
        provenance = Provenance.collect(params=params)
        try:
            result = ingest_session(session, config, output, provenance, compression)
        except RecordingError as error:
            log.error("refused %s: %s", session.name, error)
            report[session.name] = {"error": str(error)}
            failed += 1
            continue
        shutil.copy2(session.folder / "rig.json", output / session.name / "rig.json")
        frames = {split: r["frames"] for split, r in result["recordings"].items()}
        log.info("%s: %s frames, %.0f MB/s", session.name, frames, result["mb_per_s"])
        report[session.name] = result
    (output / "report.json").write_text(json.dumps(report, indent=2, default=str) + "\n")
    done = [r for r in report.values() if isinstance(r, dict) and "error" not in r]
    write_metrics(
        {
            "sessions": len(report),
            "refused": failed,
            "demo_frames": sum(r["recordings"]["demo"]["frames"] for r in done),
            "mb_per_s": sum(r["mb_per_s"] for r in done) / len(done) if done else 0.0,
        },
        params["metrics"],
    )
    if failed and params.get("strict"):
        raise SystemExit(f"ingest: {failed} session(s) refused (strict: true); see {params['metrics']}")


if __name__ == "__main__":
    main()
