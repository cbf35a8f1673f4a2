"""The ground truth of one ingested session: extrinsics, triangulated markers, part tracks, OKSM."""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.calibration.charuco import BoardSpec, stereo_extrinsics
from pipeline.fitting import FitConfig
from pipeline.groundtruth.fit import JointEvidence, ground_truth_oksm
from pipeline.groundtruth.links import track_parts
from pipeline.groundtruth.session_pictures import plot_session
from pipeline.groundtruth.triangulate import FrameMarkers, StereoCameras, triangulate_frame
from pipeline.oksm import oksm_to_dict
from pipeline.recordings.rig_file import read_rig
from pipeline.shards.reader import open_dataset

log = logging.getLogger(__name__)


def _rows(root: Path, split: str, columns: list[str]) -> Any:
    dataset = open_dataset(root, split)
    for group in dataset.iter_arrays(columns):
        for k in range(len(group[columns[0]])):
            yield {name: group[name][k] for name in columns}


def session_ground_truth(
    root: Path,
    config: FitConfig | None = None,
    picture: Path | None = None,
    evidence: JointEvidence | None = None,
    corner_scale_m: float | None = 0.002,
) -> tuple[dict[str, Any], list[FrameMarkers]]:
    """Ground truth of the session dataset ``root`` (``frame`` table + ``rig.json``); with
    ``picture``, also a PNG of it there. ``uncertain`` lists the parts left out for weak evidence;
    ``corner_scale_m`` is ``ground_truth_oksm``'s."""
    rig = read_rig(root / "rig.json")
    first = next(_rows(root, "demo", ["intrinsics", "distortion", "camera2_from_camera1"]))
    (K1, K2), (d1, d2) = first["intrinsics"], first["distortion"]
    extrinsics = {"source": "tf_static", "camera2_from_camera1": first["camera2_from_camera1"].tolist()}
    splits = json.loads((root / "meta" / "info.json").read_text())["splits"]
    if "calibration" in splits and "board" not in rig:
        log.warning(
            "%s: a calibration recording but no board in rig.json: extrinsics from /tf_static", root.name
        )
    if "calibration" in splits and "board" in rig:
        pairs = [(row["rgb"][0], row["rgb"][1]) for row in _rows(root, "calibration", ["rgb"])]
        matrix, rms, views = stereo_extrinsics(pairs, BoardSpec(**rig["board"]), ((K1, d1), (K2, d2)))
        extrinsics = {
            "source": "charuco",
            "camera2_from_camera1": matrix.tolist(),
            "rms_px": rms,
            "views": views,
        }
    cameras = StereoCameras(K1, d1, K2, d2, np.asarray(extrinsics["camera2_from_camera1"]))
    frames: list[FrameMarkers] = []
    ends: list[Any] = []  # camera 1's first and last images, for the picture
    for row in _rows(root, "demo", ["rgb"]):
        frames.append(triangulate_frame(row["rgb"][0], row["rgb"][1], cameras, rig["dictionary"]))
        ends = [ends[0] if ends else np.array(row["rgb"][0]), row["rgb"][0]]
    parts = {int(marker): part for marker, part in rig["markers"].items()}
    tracks = track_parts(frames, parts, cameras)
    oksm, fits = ground_truth_oksm(
        tracks,
        rig["base"],
        root.name,
        rig.get("category", "unknown"),
        config,
        evidence=evidence,
        corner_scale_m=corner_scale_m,
    )
    result = {
        "session": root.name,
        "extrinsics": extrinsics,
        "oksm": oksm_to_dict(oksm),
        "parts": [vars(fit) for fit in fits],
        "uncertain": {fit.part: fit.uncertain for fit in fits if fit.uncertain},
        "markers_per_frame": float(np.mean([len(f.points) for f in frames])),
        "tracks": {
            name: [None if p is None else p.tolist() for p in track.poses] for name, track in tracks.items()
        },
        "layouts": {
            name: {str(i): c.tolist() for i, c in track.layout.items()} for name, track in tracks.items()
        },
        "corners": [{str(i): c.tolist() for i, c in f.points.items()} for f in frames],
        "camera1_intrinsics": np.asarray(K1).tolist(),
    }
    if picture is not None:
        plot_session((ends[0], np.array(ends[-1])), np.asarray(K1), result, picture)
    return result, frames
