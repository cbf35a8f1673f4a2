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
