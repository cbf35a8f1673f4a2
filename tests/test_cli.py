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


def test_predict_a_recording_and_refuse_a_broken_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``oksm predict`` on a recording the recorder made (no truth read): a valid OKSM JSON,
    a picture, and a cloud cut to the object; a truncated recording gets a clear error."""
    from pipeline.networks.architectures import build_model
    from pipeline.recordings.prediction_input import recording_input
    from pipeline.simrig.rig import RigConfig
    from pipeline.simrig.session_recorder import RecorderConfig, record_session
    from pipeline.training.loop import save_checkpoint
    from tests.sim.conftest import require_sapien

    require_sapien()
    config = RecorderConfig(rig=RigConfig(rate_hz=8.0), calibration_views=3)
    record_session(tmp_path / "s", "microwave", 3, "mcap", config, tmp_path / "truth.json")
    recording = tmp_path / "s" / "demo.mcap"
    model = tmp_path / "model.pt"
    save_checkpoint(build_model("pokenet", 12), "pokenet", 12, model, {})
    out = tmp_path / "out"
    assert main(["predict", str(recording), "--model", str(model), "--out", str(out)]) == 0
    assert main(["validate", str(out / "demo.oksm.json")]) == 0
    assert (out / "demo.png").stat().st_size > 10_000
    assert "joint(s) predicted" in capsys.readouterr().out
    cloud = recording_input(recording).points
    assert cloud.shape == (12, 1024, 3)
    assert float((cloud[0].max(axis=0) - cloud[0].min(axis=0)).max()) < 1.2  # the object, not the room
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(recording.read_bytes()[: recording.stat().st_size // 3])
    assert main(["predict", str(broken), "--model", str(model), "--out", str(out)]) == 1
    assert "broken.mcap" in capsys.readouterr().err


def test_evaluate_scores_models_on_any_dataset_and_names_what_is_wrong(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``oksm evaluate`` on a sequence dataset the writer made: the stage's metrics tree per
    model (overall and per category), the Markdown table, and clear refusals."""
    from pipeline.networks.architectures import build_model
    from pipeline.shards import DatasetWriter, Provenance
    from pipeline.training.loop import save_checkpoint
    from tests.shards.helpers import DIMS, sample_rows

    data = tmp_path / "dev"
    rows = sample_rows(9)
    for row in rows[::3]:
        row["source"] = "partnet"
    with DatasetWriter(data, "sequence", DIMS, Provenance()) as writer:
        writer.write_rows("test", rows)
    model = tmp_path / "model.pt"
    save_checkpoint(build_model("pokenet", 12), "pokenet", 12, model, {"params": {"points": 32}})
    metrics = tmp_path / "scores.json"
    assert main(["evaluate", f"mine={model}", "--data", str(data), "--json", str(metrics)]) == 0
    captured = capsys.readouterr()
    assert "| overall | mine | 9 |" in captured.out and "| drawer | mine | 3 |" in captured.out
    assert "mine: 9 samples" in captured.err
    assert "against each model" not in captured.out  # one model: nothing to pair
    scores = json.loads(metrics.read_text())["mine"]
    assert scores["overall"]["samples"] == 9
    assert set(scores["per_category"]) == {"drawer", "fridge", "microwave"}
    direction = scores["overall"]["direction_deg"]["axis_1"]
    assert direction["n"] == 9 and 0.0 <= direction["mean"] <= 90.0
    kept = {row["category"] for row in rows if row["source"] == "procedural"}
    only_procedural = ["--source", "procedural", "--draws", "2", "--json", str(metrics)]
    assert main(["evaluate", f"mine={model}", "--data", str(data), *only_procedural]) == 0
    assert "mine: 6 samples" in capsys.readouterr().err
    assert set(json.loads(metrics.read_text())["mine"]["per_category"]) == kept
    # Two models: the first against the second, sample by sample; the same model twice ties.
    assert main(["evaluate", f"mine={model}", f"again={model}", "--data", str(data)]) == 0
    paired = capsys.readouterr().out.split("## mine against each model")[1]
    assert "| overall | again | 9 | 0.00 ± 0.00 | 0.00 / 0.00 | - |" in paired

    assert main(["evaluate", str(model), "--data", str(tmp_path / "nothing")]) == 1
    assert "info.json: missing" in capsys.readouterr().err
    assert main(["evaluate", str(model), "--data", str(data), "--split", "val"]) == 1
    refusal = "needs a sequence table with a val split (table 'sequence', splits test)"
    assert refusal in capsys.readouterr().err
    assert main(["evaluate", str(model), str(model), "--data", str(data)]) == 2
    assert "models named alike" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # argparse's refusal, exit status 2
        main(["evaluate", str(model), "--data", str(data), "--snap-deg", "100"])
    assert "--snap-deg: must be in [0, 90] degrees, not 100" in capsys.readouterr().err
    broken = tmp_path / "broken.pt"
    broken.write_bytes(b"not a checkpoint")
    assert main(["evaluate", str(broken), "--data", str(data)]) == 2
    assert "broken.pt: not a readable checkpoint" in capsys.readouterr().err
