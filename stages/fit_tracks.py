"""DVC stage fit_tracks: classify and fit every labelled real articulation track.

Reads params ``fit_tracks``; writes ``metrics/fit_tracks.json`` (accuracy with its 95% CI,
confusion) and ``plots/fit_tracks/tracks.png`` (tracks with their fitted axes).
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from pipeline.evaluation import write_metrics
from pipeline.fitting import FitConfig
from pipeline.fitting.report import confusion_text, fit_labelled, plot, summary
from pipeline.fitting.tracks import labelled_tracks
from pipeline.stage import open_stage

log = logging.getLogger("fit_tracks")


def main() -> None:
    params = open_stage("fit_tracks", __doc__).params
    root = Path(params["tracks_dir"])
    tracks = labelled_tracks(root)
    if not tracks:
        raise SystemExit(f"fit_tracks: no labelled tracks under {root} (params fit_tracks.tracks_dir)")
    config = FitConfig(
        sigma_position=float(params["sigma_position"]),
        sigma_rotation=float(np.radians(params["sigma_rotation_deg"])),
        outlier_ratio=float(params["outlier_ratio"]),
        min_revolute_sweep_deg=float(params["min_revolute_sweep_deg"]),
        seed=int(params["seed"]),
    )
    log.info("fitting %d labelled tracks under %s", len(tracks), root)
    results = fit_labelled(tracks, config)
    metrics = summary(results, root)
    log.info("confusion:\n%s", confusion_text(metrics["confusion"]))
    log.info("accuracy %.3f on %d tracks", metrics["accuracy"]["mean"], metrics["tracks"])
    write_metrics(metrics, params["metrics"])
    plot(results, Path(params["plot"]))


if __name__ == "__main__":
    main()
