"""The estimated front against the true one: the faces the operated parts are on, turns counted."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pipeline.evaluation.front_error import (
    face_yaw,
    front_error,
    front_errors,
    object_faces,
    summarize_fronts,
)
from pipeline.networks.targets import object_frame
from pipeline.sim import partnet, procedural
from pipeline.sim.camera import CameraConfig
from pipeline.sim.render import make_renderer
from pipeline.sim.sample import SampleSettings, SampleTask, render_sample
from tests.conftest import REALDATA, require
from tests.sim.conftest import require_sapien

MICROWAVE = REALDATA / "partnet_mobility" / "7310"


@pytest.mark.parametrize("face", [(1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0)])
def test_a_faces_yaw_is_where_the_object_frame_puts_x(face: tuple[float, float, float]) -> None:
    """The object frame built at a face's yaw turns that face onto +x, from every camera the
    renderer would draw around it."""
    normal = np.asarray(face)
    rng = np.random.default_rng(3)
    for _ in range(20):
        pose = CameraConfig().sample_pose(rng, np.array([0.0, 0.0, 0.5]), 0.6, normal)
        frame = object_frame(pose, np.empty((0, 0, 3)), face_yaw(normal, pose))
        np.testing.assert_allclose(frame @ (pose[:3, :3].T @ normal), [1.0, 0.0, 0.0], atol=1e-9)


def test_the_faces_are_where_the_hand_pulls_the_parts(tmp_path: Path) -> None:
    """Doors and drawers are on the builder's +X and on PartNet-Mobility's -X; a lid has no face."""
    for category in ("microwave", "drawer", "fridge"):
        faces = object_faces(procedural.generate(category, 4, tmp_path))
        np.testing.assert_array_equal(np.asarray(faces), [[1.0, 0.0, 0.0]])
    assert object_faces(procedural.generate("laptop", 4, tmp_path)) == []
    door = partnet.load_object(require(MICROWAVE), np.random.default_rng(0), 3, tmp_path)
    np.testing.assert_array_equal(np.asarray(object_faces(door)), [[-1.0, 0.0, 0.0]])


def test_quarter_and_half_turns_and_untold_fronts_are_counted() -> None:
    offsets = [0.5, -90.0, 180.0, 30.0, None]
    yaws = [None if off is None else 0.3 + math.radians(off) for off in offsets]
    errors = [front_error(f"s{k}", "fridge" if k < 3 else "drawer", yaw, [0.3]) for k, yaw in enumerate(yaws)]
    assert all(e is not None for e in errors)
    told = [e.error_deg for e in errors if e is not None]
    assert [round(e, 3) for e in told[:4]] == [0.5, 90.0, 180.0, 30.0] and math.isnan(told[4])
    overall = summarize_fronts(e for e in errors if e is not None)["overall"]
    assert overall["samples"] == 5 and overall["untold"] == 1
    assert (overall["quarter_turns"], overall["half_turns"]) == (1, 1)
    assert overall["off_share"]["mean"] == pytest.approx(4 / 5)  # 90, 180 and 30 over 20°, and the untold
    assert overall["error_deg"]["mean"] == pytest.approx((0.5 + 90 + 180 + 30) / 4, abs=1e-3)


def test_the_nearest_face_counts_and_a_sample_without_one_is_not_scored() -> None:
    both_sides = front_error("table", "table", math.pi - 0.1, [0.0, math.pi])
    assert both_sides is not None and both_sides.error_deg == pytest.approx(math.degrees(0.1))
    assert front_error("box", "box", 0.0, []) is None


def test_rendered_doors_fronts_are_found_on_both_sources(tmp_path: Path) -> None:
    """A procedural microwave and a PartNet-Mobility one rendered by SAPIEN: the front
    estimated from their clouds is the face their doors are on; a recording is passed over."""
    require_sapien()
    settings = SampleSettings(points=512, camera=CameraConfig(width=160, height=120))
    renderer = make_renderer("sapien")
    rows = []
    try:
        for task in (
            SampleTask("microwave-0", "microwave", "procedural", 5, "test"),
            SampleTask("partnet-7310-0", "microwave", "partnet", 5, "test", folder=str(require(MICROWAVE))),
        ):
            rows.append({**render_sample(task, settings, renderer, tmp_path).row, "folder": task.folder})
    finally:
        renderer.unload()
    rows.append({**rows[0], "source": "recording"})
    errors = list(front_errors(rows))
    assert [e.sample_id for e in errors] == ["microwave-0", "partnet-7310-0"]
    assert all(e.error_deg < 3.0 for e in errors), errors
