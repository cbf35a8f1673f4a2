"""DVC stage ingest: every session's recordings to ``frame`` tables.

Reads params ``ingest``; writes ``data/frames/<session>/{demo,calibration}``,
``data/frames/report.json`` (per session: frames, unpaired messages, MB/s, or why it was
refused) and ``metrics/ingest.json`` (totals).
A damaged recording (cut short, a chunk failing its CRC) is read as far as it can be and kept
when ``salvage_min_share`` of it was; what it kept and lost goes to its frame table's
``meta/info.json`` (``salvaged``), the report and the metrics.
A session that cannot be read is reported and skipped; with ``strict: true``, or when every
session is refused, the stage fails and leaves the previous ``data/frames`` as it was (the
new one is built in a staging folder beside it and swapped in on success).
"""

from __future__ import annotations

import json
import logging
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pipeline.io import staged_folder
from pipeline.recordings.formats import RecordingError
from pipeline.recordings.frames import ingest_session
from pipeline.recordings.ingest import IngestConfig
from pipeline.recordings.ingest_params import IngestParams
from pipeline.recordings.session_folders import Session, find_sessions
from pipeline.scoring import write_metrics
from pipeline.shards.codecs import Compression
from pipeline.shards.provenance import Provenance
from pipeline.stage import log_as_a_stage, open_stage
from pipeline.workers import fan_out
from pipeline.workers.executor import read_executor

log = logging.getLogger("ingest")


def main() -> None:
    stage = open_stage("ingest", __doc__)
    params, typed = stage.params, stage.typed(IngestParams)
    config, compression = typed.config(), typed.compression
    try:
        sessions = find_sessions(list(typed.folders))
    except RecordingError as error:
        raise SystemExit(f"ingest: {error}") from None
    if not sessions:
        raise SystemExit(f"ingest: no session (a folder holding rig.json) under {', '.join(typed.folders)}")
    executor = read_executor(stage.args.params)
    with staged_folder(typed.output) as output:
        jobs = [IngestJob(session, config, output, params, compression) for session in sessions]
        results = fan_out(ingest_job, jobs, typed.workers, log_as_a_stage, (), executor)
        report = {session.name: result for session, result in zip(sessions, results, strict=True)}
        (output / "report.json").write_text(json.dumps(report, indent=2, default=str) + "\n")
        refused = {name: r["error"] for name, r in report.items() if "error" in r}
        if refused and (typed.strict or len(refused) == len(report)):
            why = "strict: true" if typed.strict else "every session"
            reasons = "; ".join(f"{name}: {error}" for name, error in refused.items())
            raise SystemExit(
                f"ingest: {len(refused)} session(s) refused ({why}); {typed.output} left as it was: {reasons}"
            )
    done = [r for r in report.values() if "error" not in r]
    damages = [d for r in done for d in _damages(r)]
    write_metrics(
        {
            "sessions": len(report),
            "refused": len(refused),
            "salvaged": len(damages),
            "salvaged_messages_kept": sum(int(d["kept_messages"]) for d in damages),
            "salvaged_messages_lost": sum(int(d["lost_messages"] or 0) for d in damages),
            "demo_frames": sum(r["recordings"]["demo"]["frames"] for r in done),
            "mb_per_s": sum(r["mb_per_s"] for r in done) / len(done) if done else 0.0,
        },
        typed.metrics,
    )


def _damages(report: dict[str, Any]) -> list[dict[str, Any]]:
    """What the damaged recordings of a session's report kept and lost."""
    return [r["damage"] for r in report["recordings"].values() if r.get("damage")]


@dataclass(frozen=True)
class IngestJob:
    """One session to ingest, as a worker gets it."""

    session: Session
    config: IngestConfig
    output: Path
    params: dict[str, Any]
    compression: Compression


def ingest_job(job: IngestJob) -> dict[str, Any]:
    """``ingest_one`` of a job (in a worker)."""
    return ingest_one(job.session, job.config, job.output, job.params, job.compression)


def ingest_one(
    session: Session, config: IngestConfig, output: Path, params: dict[str, Any], compression: Compression
) -> dict[str, Any]:
    """One session's frame tables and rig.json into ``output``: its report, or its refusal."""
    try:
        result = ingest_session(session, config, output, Provenance.collect(params=params), compression)
    except RecordingError as error:
        log.error("refused %s: %s", session.name, error)
        return {"error": str(error)}
    shutil.copy2(session.folder / "rig.json", output / session.name / "rig.json")
    frames = {split: r["frames"] for split, r in result["recordings"].items()}
    log.info("%s: %s frames, %.0f MB/s", session.name, frames, result["mb_per_s"])
    return result


if __name__ == "__main__":
    main()
