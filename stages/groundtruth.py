"""DVC stage groundtruth: each ingested session's ground-truth OKSM from its ArUco markers.

Reads params ``groundtruth`` and ``data/frames``; writes ``data/groundtruth/<session>.json``
(extrinsics and where they came from, the OKSM in camera 1's frame, per-part fits, marker
tracks and triangulated corners) and ``plots/groundtruth/<session>.png``. The recorder's
truth is never read here.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

from pipeline.fitting import FitConfig
from pipeline.groundtruth.groundtruth_params import GroundtruthParams
from pipeline.groundtruth.session import session_ground_truth
from pipeline.io import atomic_write_text, staged_folder
from pipeline.recordings.formats import RecordingError
from pipeline.stage import open_stage

log = logging.getLogger("groundtruth")


def main() -> None:
    params = open_stage("groundtruth", __doc__).typed(GroundtruthParams)
    config = params.fit_config()
    frames = Path(params.frames)
    with staged_folder(params.output) as output, staged_folder(params.pictures) as pictures:
        for root in sorted(p.parent for p in frames.glob("*/rig.json")):
            session(root, config, output, pictures)


def session(root: Path, config: FitConfig, output: Path, pictures: Path) -> None:
    """One session's ground truth into ``output`` and its picture into ``pictures``."""
    try:
        result, _ = session_ground_truth(root, config, pictures / f"{root.name}.png")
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
    atomic_write_text(output / f"{root.name}.json", json.dumps(result) + "\n")


if __name__ == "__main__":
    main()
