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

from pipeline.recordings.formats import RecordingError
from pipeline.recordings.frames import ingest_session
from pipeline.recordings.ingest_params import IngestParams
from pipeline.recordings.session_folders import find_sessions
from pipeline.scoring import write_metrics
from pipeline.shards.provenance import Provenance
from pipeline.stage import open_stage

log = logging.getLogger("ingest")


def main() -> None:
    stage = open_stage("ingest", __doc__)
    params, typed = stage.params, stage.typed(IngestParams)
    config, compression = typed.config(), typed.compression
    sessions = find_sessions(list(typed.folders))
    if not sessions:
        raise SystemExit(f"ingest: no session (a folder holding rig.json) under {', '.join(typed.folders)}")
    output = Path(typed.output)
    shutil.rmtree(output, ignore_errors=True)
    output.mkdir(parents=True)
    report: dict[str, object] = {}
    failed = 0
    for session in sessions:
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
        typed.metrics,
    )
    if failed and (typed.strict or failed == len(report)):
        why = "strict: true" if typed.strict else "every session"
        raise SystemExit(f"ingest: {failed} session(s) refused ({why}); see {output / 'report.json'}")


if __name__ == "__main__":
    main()
