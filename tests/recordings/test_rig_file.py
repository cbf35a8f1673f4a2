"""rig.json checked against its schema: each problem named by its key, the recorder's files pass."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pipeline.recordings.formats import RecordingError
from pipeline.recordings.rig_file import read_rig, rig_problems

GOOD = {
    "dictionary": "DICT_4X4_50",
    "markers": {"0": "base", "1": "door"},
    "base": "base",
    "category": "microwave",
    "board": {"squares_x": 5, "squares_y": 7, "square_length": 0.04, "marker_length": 0.02},
}


def test_a_good_rig_passes_and_reads_back(tmp_path: Path) -> None:
    assert rig_problems(GOOD) == []
    (tmp_path / "rig.json").write_text(json.dumps(GOOD))
    assert read_rig(tmp_path / "rig.json") == GOOD


@pytest.mark.parametrize(
    ("change", "named"),
    [
        (
            {"board": {**GOOD["board"], "squares_x": "five"}},
            "board.squares_x: 'five' is not of type 'integer'",
        ),
        ({"board": {**GOOD["board"], "rows": 7}}, "board: Additional properties are not allowed ('rows'"),
        ({"dictionary": "DICT_4X4_5O"}, "dictionary: 'DICT_4X4_5O' is not one of"),
        ({"markers": {"x1": "door"}}, "markers: 'x1' does not match any of the regexes"),
        ({"base": "body"}, "base: 'body' carries no marker"),
        (
            {"board": {**GOOD["board"], "marker_length": 0.05}},
            "board.marker_length: a marker must be smaller",
        ),
    ],
)
def test_each_problem_names_its_key(change: dict[str, object], named: str) -> None:
    problems = rig_problems({**GOOD, **change})
    assert any(named in problem for problem in problems), problems


def test_a_missing_key_and_a_broken_file_name_the_file(tmp_path: Path) -> None:
    path = tmp_path / "rig.json"
    path.write_text(json.dumps({"markers": {"0": "base"}, "base": "base"}))
    with pytest.raises(RecordingError, match=rf"{path}: \(top level\): 'dictionary' is a required property"):
        read_rig(path)
    path.write_text("{not json")
    with pytest.raises(RecordingError, match="cannot read the rig description"):
        read_rig(path)


def test_a_starting_rig_is_drafted_from_a_recording(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import cv2
    import numpy as np

    from pipeline.calibration.aruco import dictionary
    from pipeline.cli import main
    from pipeline.recordings.writers import RecordingWriter

    def markers(ids: list[int]) -> np.ndarray:
        image = np.full((240, 320), 255, np.uint8)
        for k, marker in enumerate(ids):
            image[40 : 40 + 60, 20 + 90 * k : 80 + 90 * k] = cv2.aruco.generateImageMarker(
                dictionary("DICT_5X5_100"), marker, 60
            )
        return cv2.cvtColor(image, cv2.COLOR_GRAY2RGB)

    K = np.array([[300.0, 0, 160], [0, 300.0, 120], [0, 0, 1]])
    path = tmp_path / "demo.mcap"
    with RecordingWriter(path, "mcap") as writer:
        for i in range(6):
            stamp = 1_000_000_000 + i * 66_666_667
            for camera, ids in (("/cam_a", [3, 61]), ("/cam_b", [61, 7])):
                writer.write(
                    f"{camera}/color/camera_info",
                    writer.camera_info(stamp, camera, 320, 240, K, np.zeros(5)),
                    stamp,
                )
                writer.write(
                    f"{camera}/color/image_raw", writer.image(stamp, camera, markers(ids), "rgb8"), stamp
                )
                depth = np.full((240, 320), 1000, np.uint16)
                writer.write(f"{camera}/depth/image_raw", writer.image(stamp, camera, depth, "16UC1"), stamp)
    out = tmp_path / "rig.json"
    assert main(["rig", str(path), "--out", str(out)]) == 0
    rig = read_rig(out)  # it passes the schema as it is
    assert rig["dictionary"] == "DICT_5X5_100"  # ids up to 61: the 100 of the 5x5 family
    assert rig["markers"] == {"3": "part_3", "7": "part_7", "61": "part_61"} and rig["base"] == "part_3"
    shown = capsys.readouterr().out
    assert "/cam_a: ids {3: 2, 61: 2}" in shown and "/cam_b: ids {7: 2, 61: 2}" in shown
