"""Every params block has one typed definition: the default params pass it, a bad value or an
unknown key is refused in one line naming the file and the key, and no stage reads a raw key."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from pipeline.evaluation.evaluate_params import EvaluateParams
from pipeline.evaluation.readme_params import ReadmeParams
from pipeline.fitting.fit_params import FitTracksParams
from pipeline.groundtruth.groundtruth_params import GroundtruthParams
from pipeline.groundtruth.scoring_params import ScoreGroundtruthParams, ShardRealParams
from pipeline.params import default_of, realdata_root, validate_block
from pipeline.planning.plan_params import PlanParams
from pipeline.recordings.ingest_params import IngestParams
from pipeline.sim.render_params import RenderSimParams
from pipeline.simrig.record_params import RecordParams
from pipeline.training.train_params import FinetuneParams, TrainParams
from pipeline.workers.executor import ExecutorParams
from tests.conftest import REALDATA, REPO

DEFINITIONS: dict[str, type] = {
    "executor": ExecutorParams,
    "fit_tracks": FitTracksParams,
    "render_sim": RenderSimParams,
    "record": RecordParams,
    "ingest": IngestParams,
    "groundtruth": GroundtruthParams,
    "score_groundtruth": ScoreGroundtruthParams,
    "shard_real": ShardRealParams,
    "train": TrainParams,
    "finetune": FinetuneParams,
    "evaluate": EvaluateParams,
    "plan": PlanParams,
    "readme": ReadmeParams,
}

#: Per block, a value of the wrong kind and the key the error must name.
BAD_VALUES: dict[str, tuple[str, object]] = {
    "executor": ("kind", "spark"),
    "fit_tracks": ("outlier_ratio", 1.5),
    "render_sim": ("frames", "twelve"),
    "record": ("formats", ["ros1", "rosbag9"]),
    "ingest": ("pair_tolerance_ms", -5),
    "groundtruth": ("sigma_position", 0.0),
    "score_groundtruth": ("metrics", ["a", "b"]),
    "shard_real": ("frames_per_sample", 1),
    "train": ("motion_cues", {"pokenet": ["frist"]}),
    "finetune": ("epochs", 0),
    "evaluate": ("draws", -1),
    "plan": ("shader", "vulkan9"),
    "readme": ("sets", []),
}


def _blocks() -> dict[str, dict[str, object]]:
    return dict(yaml.safe_load((REPO / "params.yaml").read_text()))


def test_every_block_of_the_params_file_has_a_definition() -> None:
    blocks = {name for name, value in _blocks().items() if isinstance(value, dict)}
    assert blocks == set(DEFINITIONS)


@pytest.mark.parametrize("block", sorted(DEFINITIONS))
def test_the_default_block_passes_and_a_bad_value_names_its_key(block: str) -> None:
    raw = _blocks()[block]
    assert isinstance(raw, dict)
    validate_block(raw, DEFINITIONS[block], block)
    key, value = BAD_VALUES[block]
    with pytest.raises(SystemExit, match=rf"^params\.yaml: {block}\.{key}\b"):
        validate_block({**raw, key: value}, DEFINITIONS[block], block)
    with pytest.raises(SystemExit, match=rf"{block}\.no_such_key: Unexpected"):
        validate_block({**raw, "no_such_key": 1}, DEFINITIONS[block], block)


def test_one_place_names_the_real_data() -> None:
    assert REPO / realdata_root(REPO / "params.yaml") == REALDATA
    text = "\n".join(p.read_text() for p in [REPO / "params.yaml", REPO / "dvc.yaml"])
    assert text.count("shared/realdata") == 1
    code = [p for root in ("pipeline", "stages", "benchmarks", "tests") for p in (REPO / root).rglob("*.py")]
    named = re.compile(r"shared/realdata|\"shared\"\s*/\s*\"realdata\"")
    assert [str(p) for p in code if p.name != "test_params.py" and named.search(p.read_text())] == []


def test_no_stage_or_library_reads_a_raw_params_key() -> None:
    raw = re.compile(r"params\.get\(|params\[\"")
    code = [p for root in ("pipeline", "stages") for p in (REPO / root).rglob("*.py")]
    assert [str(p) for p in code if raw.search(p.read_text())] == []


def test_command_defaults_are_the_definitions() -> None:
    assert default_of(EvaluateParams, "draws") == 2
    with pytest.raises(KeyError, match="no plain default"):
        default_of(EvaluateParams, "models")


def test_a_missing_realdata_key_is_named(tmp_path: Path) -> None:
    params = tmp_path / "params.yaml"
    params.write_text("train: {}\n")
    with pytest.raises(SystemExit, match="realdata: missing"):
        realdata_root(params)
