"""Real check: model selection on Sturm's recorded tracks of real doors and drawers."""

from __future__ import annotations

from pathlib import Path

import pytest

from pipeline.fitting import FitConfig
from pipeline.fitting.track_report import confusion_text, fit_labelled, summary
from pipeline.fitting.tracks import TrackFileError, labelled_tracks, read_track


def test_classification_on_labelled_real_tracks(realdata: Path) -> None:
    root = realdata / "articulation_tracks" / "sturm_tum_articulation"
    tracks = labelled_tracks(root)
    assert len(tracks) >= 50
    results = fit_labelled(tracks, FitConfig())
    metrics = summary(results, root)
    print("\n" + confusion_text(metrics["confusion"]))
    print(
        f"accuracy {metrics['accuracy']['mean']:.3f} on {metrics['tracks']} tracks; wrong: {metrics['wrong']}"
    )
    assert metrics["accuracy"]["mean"] >= 0.95
    assert {label for _, label in tracks} == {"revolute", "prismatic"}


def test_track_reader_errors_name_file_and_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.log"
    bad.write_text("0 0 0\n1 2\n")
    with pytest.raises(TrackFileError, match=r"bad.log:2: 2 columns, expected 3"):
        read_track(bad)
    bad.write_text("0 0 x\n")
    with pytest.raises(TrackFileError, match=r"bad.log:1: not a row of numbers"):
        read_track(bad)
    bad.write_text("")
    with pytest.raises(TrackFileError, match="no data rows"):
        read_track(bad)
