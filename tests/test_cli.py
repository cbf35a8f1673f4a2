from __future__ import annotations

import json
from pathlib import Path

import pytest

from pipeline.cli import main
from pipeline.oksm import oksm_to_dict, save_json
from tests.conftest import make_oksm


def test_fit_prints_model(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    track = tmp_path / "slide.log"
    track.write_text("\n".join(f"{0.01 * i:.3f} 0.1 1.0" for i in range(40)))
    assert main(["fit", str(track)]) == 0
    out = capsys.readouterr().out
    assert "slide.log: prismatic" in out and "axis direction" in out


def test_validate_reports_bad_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    good, bad = tmp_path / "good.json", tmp_path / "bad.json"
    save_json(make_oksm(), good)
    data = oksm_to_dict(make_oksm())
    data["joints"][0]["limits"] = [1.0, 0.0]
    bad.write_text(json.dumps(data))
    assert main(["validate", str(good), str(bad)]) == 1
    captured = capsys.readouterr()
    assert "good.json: ok (fridge, 2 joints, 12 frames)" in captured.out
    assert "bad.json: joints[0].limits: reversed" in captured.err


def test_schema_lists_units(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["schema", "sequence"]) == 0
    assert "points" in capsys.readouterr().out


def test_shards_on_missing_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["shards", str(tmp_path)]) == 1
    assert "info.json: missing" in capsys.readouterr().err


def test_render_draws_a_sample_and_writes_valid_labels(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    picture, labels = tmp_path / "fridge.png", tmp_path / "fridge.json"
    code = main(
        [
            "render",
            "fridge",
            "--seed",
            "1",
            "--backend",
            "open3d",
            "--picture",
            str(picture),
            "--oksm",
            str(labels),
        ]
    )
    assert code == 0
    assert picture.stat().st_size > 10_000
    assert main(["validate", str(labels)]) == 0
    assert "fridge-1: fridge" in capsys.readouterr().out


def test_render_refuses_an_unknown_object(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["render", "toaster"]) == 2
    assert "neither a category" in capsys.readouterr().err
