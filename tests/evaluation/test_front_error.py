"""The estimated front against the true one: the source's convention, turns counted."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pipeline.evaluation.front_error import (
    WORLD_FRONT,
    front_error,
    front_errors,
    summarize_fronts,
    true_front_yaw,
)
from pipeline.networks.targets import object_frame
from pipeline.sim.camera import CameraConfig
from pipeline.sim.render import make_renderer
from pipeline.sim.sample import SampleSettings, SampleTask, render_sample
from tests.conftest import REALDATA, require
from tests.sim.conftest import require_sapien


@pytest.mark.parametrize("source", sorted(WORLD_FRONT))
def test_the_true_front_is_the_object_frames_x(source: str) -> None:
    """The object frame built at the true yaw turns the source's world front onto +x, from
    every camera the renderer would draw around it."""
    front = np.asarray(WORLD_FRONT[source])
    rng = np.random.default_rng(3)
    for _ in range(20):
        pose = CameraConfig().sample_pose(rng, np.array([0.0, 0.0, 0.5]), 0.6, front)
        yaw = true_front_yaw(source, pose)
        assert yaw is not None
        frame = object_frame(pose, np.empty((0, 0, 3)), yaw)
        np.testing.assert_allclose(frame @ (pose[:3, :3].T @ front), [1.0, 0.0, 0.0], atol=1e-9)


def _row(yaw: float | None, category: str = "fridge", source: str = "procedural") -> dict[str, object]:
    pose = CameraConfig().sample_pose(np.random.default_rng(1), np.zeros(3), 0.5, np.array([1.0, 0.0, 0.0]))
    truth = true_front_yaw("procedural", pose)
    assert truth is not None
    return {
        "sample_id": f"{category}-{yaw}",
        "category": category,
        "source": source,
        "camera_pose": pose.astype(np.float32),
        "front_yaw": None if yaw is None else truth + math.radians(yaw),
    }


def test_quarter_and_half_turns_and_untold_fronts_are_counted() -> None:
    rows = [_row(0.5), _row(-90.0), _row(180.0), _row(30.0, "drawer"), _row(None, "drawer")]
    errors = list(front_errors(rows))
    assert [round(e.error_deg, 3) for e in errors[:4]] == [0.5, 90.0, 180.0, 30.0]
    assert math.isnan(errors[4].error_deg)
    summary = summarize_fronts(errors)
    overall = summary["overall"]
    assert overall["samples"] == 5 and overall["untold"] == 1
    assert (overall["quarter_turns"], overall["half_turns"]) == (1, 1)
    assert overall["off_share"]["mean"] == pytest.approx(4 / 5)  # 90, 180, 30 over 20° and the untold one
    assert overall["error_deg"]["mean"] == pytest.approx((0.5 + 90 + 180 + 30) / 4, abs=1e-3)
    assert summary["per_category"]["drawer"]["samples"] == 2


def test_lids_and_sources_without_a_front_are_not_scored() -> None:
    assert front_error(_row(90.0, "box")) is None
    assert front_error(_row(90.0, "laptop", "partnet")) is None
    assert front_error(_row(90.0, "fridge", "recording")) is None
    assert true_front_yaw("recording", np.eye(4)) is None


def test_rendered_doors_fronts_are_found_on_both_sources(tmp_path: Path) -> None:
    """A procedural microwave and a PartNet-Mobility one rendered by SAPIEN: the front
    estimated from their clouds is the source's convention's."""
    require_sapien()
    folder = require(REALDATA / "partnet_mobility" / "7310")
    settings = SampleSettings(points=512, camera=CameraConfig(width=160, height=120))
    renderer = make_renderer("sapien")
    try:
        for task in (
            SampleTask("microwave-0", "microwave", "procedural", 5, "test"),
            SampleTask("partnet-7310-0", "microwave", "partnet", 5, "test", folder=str(folder)),
        ):
            row = render_sample(task, settings, renderer, tmp_path).row
            found = front_error(row)
            assert found is not None and found.error_deg < 3.0, (task.sample_id, found)
    finally:
        renderer.unload()
