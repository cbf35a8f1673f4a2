"""DVC stage fit_tracks: classify and fit every labelled real articulation track.

Reads params ``fit_tracks``; writes ``metrics/fit_tracks.json`` (accuracy with its 95% CI,
confusion) and ``plots/fit_tracks/tracks.png`` (tracks with their fitted axes).
"""

from __future__ import annotations

import logging
from pathlib import Path

from pipeline.fitting.fit_params import FitTracksParams
from pipeline.fitting.track_report import confusion_text, fit_labelled, plot, summary
from pipeline.fitting.tracks import labelled_tracks
from pipeline.scoring import write_metrics
from pipeline.stage import open_stage

log = logging.getLogger("fit_tracks")


def main() -> None:
    stage = open_stage("fit_tracks", __doc__)
    params = stage.typed(FitTracksParams)
    root = stage.realdata / params.tracks_dir
    tracks = labelled_tracks(root)
    if not tracks:
        raise SystemExit(
            f"fit_tracks: no labelled tracks under {root} (params realdata and fit_tracks.tracks_dir)"
        )
    config = params.fit_config()
    log.info("fitting %d labelled tracks under %s", len(tracks), root)
    results = fit_labelled(tracks, config)
    metrics = summary(results, root)
    log.info("confusion:\n%s", confusion_text(metrics["confusion"]))
    log.info("accuracy %.3f on %d tracks", metrics["accuracy"]["mean"], metrics["tracks"])
    write_metrics(metrics, params.metrics)
    plot(results, Path(params.plot))


if __name__ == "__main__":
    main()
