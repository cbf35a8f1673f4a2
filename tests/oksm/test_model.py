from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest

from pipeline.oksm import (
    OKSM,
    Joint,
    JointType,
    OKSMValidationError,
    load_json,
    oksm_to_dict,
    oksms_from_arrow,
    oksms_to_arrow,
    save_json,
)
from tests.conftest import make_joint, make_oksm


def test_valid_joint_keeps_fields() -> None:
    joint = make_joint("prismatic")
    assert joint.type is JointType.PRISMATIC
    assert joint.frames == 12
    assert joint.limits == (0.0, 0.3)
    np.testing.assert_array_equal(joint.contact_pose, np.eye(4))


@pytest.mark.parametrize(
    ("overrides", "field", "words"),
    [
        ({"direction": [0.0, 0.0, 0.0]}, "direction", "zero vector"),
        ({"direction": [0.0, 0.0, 2.0]}, "direction", "not a unit vector"),
        ({"direction": [np.nan, 0.0, 1.0]}, "direction", "NaN"),
        ({"position": [0.0, np.inf, 0.0]}, "position", "NaN or inf"),
        ({"type": "spherical"}, "type", "unknown joint type"),
        ({"limits": (1.0, -1.0)}, "limits", "reversed"),
        ({"states": np.array([0.0, np.nan])}, "states", "NaN"),
        ({"contact_pose": np.ones((4, 4))}, "contact_pose", "last row"),
        ({"direction": [1.0, 0.0]}, "direction", "expected 3 numbers"),
    ],
)
def test_joint_validation_names_field(overrides: dict[str, object], field: str, words: str) -> None:
    with pytest.raises(OKSMValidationError) as caught:
        make_joint(**overrides)
    assert caught.value.field == field
    assert words in str(caught.value)


def test_with_unit_direction_normalises_but_refuses_zero() -> None:
    joint = Joint.with_unit_direction(
        direction=[0.0, 3.0, 4.0],
        type="revolute",
        position=[0, 0, 0],
        states=[0.0, 0.1],
        limits=(0.0, 0.1),
    )
    np.testing.assert_allclose(joint.direction, [0.0, 0.6, 0.8])
    with pytest.raises(OKSMValidationError, match="zero vector"):
        Joint.with_unit_direction(
            direction=[0, 0, 0],
            type="revolute",
            position=[0, 0, 0],
            states=[0.0],
            limits=(0.0, 0.0),
        )


def test_states_of_wrong_length_are_refused() -> None:
    with pytest.raises(OKSMValidationError, match=r"joints\[1\]\.states: has 5 values, the OKSM has 12"):
        OKSM("o", "fridge", "procedural", 12, (make_joint(frames=12), make_joint(frames=5)))


def test_unknown_source_is_refused() -> None:
    with pytest.raises(OKSMValidationError, match="unknown source"):
        OKSM("o", "fridge", "somewhere", 12, ())


def test_json_round_trip(tmp_path: Path) -> None:
    oksm = make_oksm()
    path = tmp_path / "o.json"
    save_json(oksm, path)
    assert load_json(path) == oksm
    assert [p.name for p in tmp_path.iterdir()] == ["o.json"]  # no temporary left behind


def test_json_and_arrow_share_field_names() -> None:
    oksm = make_oksm()
    table = oksms_to_arrow([oksm])
    plain = oksm_to_dict(oksm)
    assert table.column_names == list(plain)
    joint_type = table.schema.field("joints").type.value_type
    assert [f.name for f in joint_type] == list(plain["joints"][0])


def test_arrow_round_trip_through_parquet(tmp_path: Path) -> None:
    import pyarrow.parquet as pq

    oksms = [make_oksm(), make_oksm(kinds=("prismatic",), category="drawer")]
    pq.write_table(oksms_to_arrow(oksms), tmp_path / "o.parquet")
    assert oksms_from_arrow(pq.read_table(tmp_path / "o.parquet")) == oksms


def test_bad_json_file_error_names_file_and_field(tmp_path: Path) -> None:
    data = oksm_to_dict(make_oksm())
    data["joints"][1]["direction"] = [0.0, 0.0, 0.0]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(OKSMValidationError) as caught:
        load_json(path)
    assert str(path) in str(caught.value)
    assert "joints[1].direction: zero vector" in str(caught.value)


def test_missing_field_and_invalid_json(tmp_path: Path) -> None:
    data = oksm_to_dict(make_oksm())
    del data["joints"][0]["states"]
    (tmp_path / "a.json").write_text(json.dumps(data))
    with pytest.raises(OKSMValidationError, match=r"joints\[0\]: missing field\(s\) \['states'\]"):
        load_json(tmp_path / "a.json")
    (tmp_path / "b.json").write_text("{not json")
    with pytest.raises(OKSMValidationError, match="not valid JSON"):
        load_json(tmp_path / "b.json")


def test_arrow_row_error_names_row() -> None:
    table = oksms_to_arrow([make_oksm(), make_oksm()])
    rows = table.to_pylist()
    rows[1]["joints"][0]["type"] = "ball"
    with pytest.raises(OKSMValidationError, match=r"row 1: joints\[0\]\.type"):
        oksms_from_arrow(pa.Table.from_pylist(rows, schema=table.schema))
