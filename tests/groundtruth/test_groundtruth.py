"""The real-data path on recordings the recorder makes: triangulation accuracy, the ground-truth
OKSM against the recorder's truth, the order of a two-joint demonstration, real shards."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from pipeline.groundtruth.score import corner_errors_mm, score_oksm
from pipeline.groundtruth.session import session_ground_truth
from pipeline.oksm import oksm_from_dict
from pipeline.recordings.frames import ingest_session
from pipeline.recordings.ingest import IngestConfig
from pipeline.recordings.session_folders import open_session
from pipeline.shards.provenance import Provenance
from pipeline.simrig.rig import RigConfig
from pipeline.simrig.session_recorder import RecorderConfig, record_session
from tests.sim.conftest import require_sapien


def _record(root: Path, category: str, seed: int, fmt: str) -> Path:
    """A session recorded and ingested under ``root``: its frames folder ``root/frames/s``."""
    require_sapien()
    config = RecorderConfig(rig=RigConfig(rate_hz=10.0), calibration_views=6)
    record_session(root / "raw" / "s", category, seed, fmt, config, root / "truth.json")
    ingest_session(open_session(root / "raw" / "s"), IngestConfig(), root / "frames", Provenance())
    shutil.copy(root / "raw" / "s" / "rig.json", root / "frames" / "s" / "rig.json")
    return root / "frames" / "s"


def _session(root: Path, category: str, seed: int, fmt: str) -> tuple[dict[str, Any], dict[str, Any], Any]:
    result, frames = session_ground_truth(_record(root, category, seed, fmt))
    return result, json.loads((root / "truth.json").read_text()), frames


@pytest.fixture(scope="module")
def microwave_frames(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A one-door microwave about 1 m from the rig, recorded as a ROS 1 bag and ingested."""
    return _record(tmp_path_factory.mktemp("microwave"), "microwave", 3, "ros1")


@pytest.fixture(scope="module")
def microwave(microwave_frames: Path) -> tuple[dict[str, Any], dict[str, Any], Any]:
    """Its ground truth, the recorder's truth and the marker frames."""
    result, frames = session_ground_truth(microwave_frames)
    return result, json.loads((microwave_frames.parents[1] / "truth.json").read_text()), frames


def test_calibration_recovers_the_extrinsics_that_tf_static_gets_wrong(microwave: Any) -> None:
    from scipy.spatial.transform import Rotation

    result, truth, _ = microwave
    estimated, true = (
        np.asarray(result["extrinsics"]["camera2_from_camera1"]),
        np.asarray(truth["camera2_from_camera1"]),
    )
    assert result["extrinsics"]["source"] == "charuco"
    assert np.linalg.norm(estimated[:3, 3] - true[:3, 3]) < 0.002  # tf_static is 10 mm off on purpose
    assert np.degrees(Rotation.from_matrix(estimated[:3, :3] @ true[:3, :3].T).magnitude()) < 0.1  # and 1 deg


def test_triangulated_corners_are_accurate(microwave: Any) -> None:
    _, truth, frames = microwave
    errors = corner_errors_mm(frames, truth)
    assert len(errors) > 400
    assert np.median(errors) < 2.0, np.median(errors)


def test_the_door_is_found_with_its_axis_and_states(microwave: Any) -> None:
    result, truth, _ = microwave
    score = score_oksm(oksm_from_dict(result["oksm"]), truth)
    assert score["dof_right"] and score["order_right"]
    (joint,) = score["joints"]
    assert joint["type_right"] and joint["direction_deg"] < 1.0 and joint["position_mm"] < 5.0
    assert joint["state_error"] < 1.0  # degrees


def test_a_lid_is_tracked_through_its_whole_opening(tmp_path: Path) -> None:
    """A lid's top turns away from the rig after a few tens of degrees and its inside faces it
    only far later; tabs on its front edge keep it in view in between."""
    result, truth, _ = _session(tmp_path, "box", 1, "ros2_mcap")
    lid = result["tracks"]["lid"]
    assert sum(pose is not None for pose in lid) >= 0.9 * len(lid)
    (joint,) = score_oksm(oksm_from_dict(result["oksm"]), truth)["joints"]
    assert joint["type_right"] and joint["direction_deg"] < 1.0 and joint["position_mm"] < 5.0
    assert joint["state_error"] < 1.0  # degrees


def test_the_order_of_a_two_joint_demonstration(tmp_path: Path) -> None:
    """A cabinet with a door and a drawer opened one after the other, recorded as plain MCAP."""
    result, truth, _ = _session(tmp_path, "furniture", 7, "mcap")
    score = score_oksm(oksm_from_dict(result["oksm"]), truth)
    true_order = [j["link"] for j in truth["oksm"]["joints"]]
    assert sorted(true_order) == ["door_2", "drawer_1"]
    assert [j["link"] for j in result["oksm"]["joints"]] == true_order
    assert score["order_right"] and score["dof_right"]
    assert all(j["type_right"] and j["direction_deg"] < 3.0 for j in score["joints"])


def test_a_killed_groundtruth_stage_leaves_the_last_output_and_a_rerun_recovers(
    microwave_frames: Path, tmp_path: Path
) -> None:
    import signal
    import subprocess
    import sys
    import time

    frames = tmp_path / "frames"
    frames.mkdir()
    for name in ("s1", "s2", "s3"):
        (frames / name).symlink_to(microwave_frames, target_is_directory=True)
    output, pictures = tmp_path / "gt", tmp_path / "pictures"
    for folder in (output, pictures):
        folder.mkdir()
        (folder / "kept.txt").write_text("from the last run")
    params = tmp_path / "params.yaml"
    params.write_text(f"groundtruth:\n  frames: {frames}\n  output: {output}\n  pictures: {pictures}\n")
    command = [sys.executable, "stages/groundtruth.py", "--params", str(params)]
    cwd = Path(__file__).parents[2]
    stage = subprocess.Popen(command, cwd=cwd, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300
    while not list(tmp_path.glob(".gt.staging-new-*/s1.json")) and time.monotonic() < deadline:
        time.sleep(0.05)
    stage.send_signal(signal.SIGKILL)  # session 1 written into staging, the others not
    stage.wait()
    assert stage.returncode == -signal.SIGKILL
    for folder in (output, pictures):
        assert [p.name for p in folder.iterdir()] == ["kept.txt"]
    rerun = subprocess.run(command, cwd=cwd, capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stderr
    assert sorted(p.name for p in output.iterdir()) == ["s1.json", "s2.json", "s3.json"]
    assert sorted(p.name for p in pictures.iterdir()) == ["s1.png", "s2.png", "s3.png"]
    assert not list(tmp_path.glob(".*staging*"))  # the killed run's staging folders are gone
