"""DVC stage score_groundtruth: the marker ground truth against the recorder's truth.

Reads ``data/groundtruth`` and ``data/truth/sim``; writes ``metrics/groundtruth.json``:
3-D corner error (median, 95th percentile, mm), part motion error (mm, deg), axis direction
(deg), position (mm) and state errors, DoF and order correctness, over all sessions, and the
parts left out as uncertain (a left-out joint makes its session's DoF wrong).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.groundtruth.links import PartTrack
from pipeline.groundtruth.score import marker_corners_camera1, pose_errors, score_oksm
from pipeline.groundtruth.scoring_params import ScoreGroundtruthParams
from pipeline.oksm import oksm_from_dict
from pipeline.scoring import write_metrics
from pipeline.stage import open_stage

log = logging.getLogger("score_groundtruth")


def _stats(values: list[float]) -> dict[str, float]:
    array = np.asarray(values, dtype=float)
    if not array.size:
        return {"median": float("nan"), "p95": float("nan"), "n": 0}
    return {"median": float(np.median(array)), "p95": float(np.percentile(array, 95)), "n": int(array.size)}


def main() -> None:
    params = open_stage("score_groundtruth", __doc__).typed(ScoreGroundtruthParams)
    corners: list[float] = []
    motion_mm: list[float] = []
    motion_deg: list[float] = []
    joints: list[dict[str, Any]] = []
    orders: list[bool] = []
    dofs: list[bool] = []
    sessions: dict[str, dict[str, bool]] = {}
    uncertain = 0
    for truth_file in sorted(Path(params.truth).glob("*.json")):
        truth = json.loads(truth_file.read_text())
        estimate_file = Path(params.groundtruth) / truth_file.name
        estimate: dict[str, Any] = (
            json.loads(estimate_file.read_text()) if estimate_file.exists() else {"error": "missing"}
        )
        if "error" in estimate:
            orders.append(False)
            dofs.append(False)
            sessions[truth_file.stem] = {"order_right": False, "dof_right": False}
            continue
        for index, frame in enumerate(estimate["corners"]):
            true = marker_corners_camera1(truth, index)
            for marker, points in frame.items():
                corners += (np.linalg.norm(np.asarray(points) - true[int(marker)], axis=1) * 1000).tolist()
        tracks = {}
        for name, poses in estimate["tracks"].items():
            track = PartTrack(name, {int(i): np.asarray(c) for i, c in estimate["layouts"][name].items()})
            track.poses = [None if p is None else np.asarray(p) for p in poses]
            tracks[name] = track
        translation, rotation = pose_errors(tracks, truth)
        motion_mm += translation.tolist()
        motion_deg += rotation.tolist()
        uncertain += len(estimate.get("uncertain", {}))
        score = score_oksm(oksm_from_dict(estimate["oksm"]), truth)
        joints += [j for j in score["joints"] if j.get("matched")]
        orders.append(score["order_right"])
        dofs.append(score["dof_right"])
        sessions[truth_file.stem] = {"order_right": score["order_right"], "dof_right": score["dof_right"]}
    metrics = {
        "sessions": len(orders),
        "corner_error_mm": _stats(corners),
        "part_motion_error_mm": _stats(motion_mm),
        "part_motion_error_deg": _stats(motion_deg),
        "axis_direction_deg": _stats([j["direction_deg"] for j in joints]),
        "axis_position_mm": _stats([j["position_mm"] for j in joints]),
        # A slider's axis may be any parallel line: only hinges have a position markers can pin down.
        "axis_position_mm_revolute": _stats([j["position_mm"] for j in joints if j["state_unit"] == "deg"]),
        "state_error_deg": _stats([j["state_error"] for j in joints if j["state_unit"] == "deg"]),
        "state_error_cm": _stats([j["state_error"] for j in joints if j["state_unit"] == "cm"]),
        "type_accuracy": float(np.mean([j["type_right"] for j in joints])) if joints else 0.0,
        "dof_accuracy": float(np.mean(dofs)) if dofs else 0.0,
        "order_accuracy": float(np.mean(orders)) if orders else 0.0,
        "uncertain_parts": uncertain,
        "per_session": sessions,
    }
    write_metrics(metrics, params.metrics)
    log.info(
        "corner error median %.2f mm, axis direction median %.2f deg, order right %d/%d",
        _stats(corners)["median"],
        _stats([j["direction_deg"] for j in joints])["median"],
        sum(orders),
        len(orders),
    )


if __name__ == "__main__":
    main()
