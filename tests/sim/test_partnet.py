"""Real PartNet-Mobility objects: each loads, renders, and its labels carry the URDF's and the
original annotation's axes into the camera frame; a broken object is a clear error."""

from __future__ import annotations

import math
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pipeline.geometry import axis_angle_deg, invert
from pipeline.oksm import oksm_from_dict
from pipeline.sim import partnet
from pipeline.sim.render.base import Renderer
from pipeline.sim.sample import SampleSettings, SampleTask, render_sample
from pipeline.sim.sim_error import SimError
from tests.conftest import require
from tests.sim.conftest import PARTNET

OBJECTS = sorted(p.parent.name for p in PARTNET.glob("*/mobility.urdf")) if PARTNET.is_dir() else []


def test_the_shared_objects_are_found_through_symbolic_links_too(tmp_path: Path) -> None:
    require(PARTNET)
    assert len(partnet.find_objects([PARTNET])) == len(OBJECTS) == 8
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "7310").symlink_to(PARTNET.resolve() / "7310")
    (tmp_path / "all").symlink_to(PARTNET.resolve())
    assert partnet.find_objects([tmp_path / "mine"]) == [tmp_path / "mine" / "7310"]
    assert len(partnet.find_objects([tmp_path / "all"])) == 8


def _root_rotation(urdf: Path) -> np.ndarray:
    """Rotation of the fixed joint under the root link ``base`` (the Y-up to Z-up turn), from the XML."""
    for joint in ET.parse(urdf).getroot().iter("joint"):
        if joint.find("parent").get("link") == "base":  # type: ignore[union-attr]
            rpy = [float(v) for v in (joint.find("origin").get("rpy") or "0 0 0").split()]  # type: ignore[union-attr]
            return Rotation.from_euler("xyz", rpy).as_matrix()
    return np.eye(3)


def _urdf_axes(urdf: Path) -> dict[str, tuple[str, np.ndarray, tuple[float, float] | None]]:
    """Child link -> (type, axis as written, limits) of every movable joint, read from the XML."""
    found = {}
    for joint in ET.parse(urdf).getroot().iter("joint"):
        if joint.get("type") in ("revolute", "prismatic", "continuous"):
            axis = np.array([float(v) for v in joint.find("axis").get("xyz").split()])  # type: ignore[union-attr]
            limit = joint.find("limit")
            limits = None if limit is None else (float(limit.get("lower", 0)), float(limit.get("upper", 0)))
            found[joint.find("child").get("link")] = (joint.get("type"), axis, limits)  # type: ignore[union-attr,index]
    return found


@pytest.mark.parametrize("object_id", OBJECTS)
def test_object_loads_renders_and_its_axes_match_urdf_and_annotation(
    object_id: str, sapien_renderer: Renderer, settings: SampleSettings, workdir: Path
) -> None:
    folder = require(PARTNET / object_id)
    task = SampleTask(f"partnet-{object_id}-0", "?", "partnet", 7, "test", str(folder))
    sample = render_sample(task, settings, sapien_renderer, workdir)
    oksm = oksm_from_dict(sample.row["oksm"])
    camera_from_world = invert(np.asarray(sample.row["camera_pose"], dtype=np.float64))[:3, :3]
    root = _root_rotation(folder / "mobility.urdf")
    urdf = _urdf_axes(folder / "mobility.urdf")
    annotation = partnet.mobility_annotations(folder)
    assert 1 <= oksm.dof <= 3 and oksm.category == partnet.category_of(folder)
    labels = np.asarray(sample.row["point_link"])
    for k, joint in enumerate(oksm.joints, start=1):
        kind, axis, limits = urdf[joint.link]
        # In this data set every link below the root keeps the root's orientation.
        expected = camera_from_world @ root @ (axis / np.linalg.norm(axis))
        assert (
            min(axis_angle_deg(joint.direction, expected), 180 - axis_angle_deg(joint.direction, expected))
            < 0.05
        )
        original = camera_from_world @ root @ annotation[joint.link].direction
        assert (
            min(axis_angle_deg(joint.direction, original), 180 - axis_angle_deg(joint.direction, original))
            < 0.05
        )
        assert joint.type.value == ("prismatic" if kind == "prismatic" else "revolute")
        assert annotation[joint.link].joint == ("slider" if kind == "prismatic" else "hinge")
        if limits is not None:
            span = limits[1] - limits[0]
            assert 0 < joint.limits[1] - joint.limits[0] <= span + 1e-9
        assert (labels == k).sum() > 0, f"{object_id}: part {k} ({joint.link}) never seen"


@pytest.mark.parametrize("object_id", OBJECTS)
def test_urdf_limits_equal_the_annotation_up_to_sign_and_turns(object_id: str) -> None:
    """The README's quirk: URDF axis and limits may both be re-signed against mobility_v2.json."""
    import json

    folder = require(PARTNET / object_id)
    entries = {f"link_{e['id']}": e for e in json.loads((folder / "mobility_v2.json").read_text())}
    for link, (kind, _axis, limits) in _urdf_axes(folder / "mobility.urdf").items():
        raw = entries[link]["jointData"]["limit"]
        if limits is None or raw.get("noLimit"):
            continue
        a, b = (
            (math.radians(raw["a"]), math.radians(raw["b"])) if kind != "prismatic" else (raw["a"], raw["b"])
        )
        turn = 2 * math.pi if kind != "prismatic" else math.inf
        candidates = [sorted((a, b)), sorted((-a, -b))]
        assert any(
            all(
                abs(math.remainder(x - y, turn) if turn != math.inf else x - y) < 1e-3
                for x, y in zip(c, limits, strict=True)
            )
            for c in candidates
        ), (object_id, link, limits, (raw["a"], raw["b"]))


def test_a_missing_mesh_is_an_error_naming_object_and_file(tmp_path: Path) -> None:
    folder = tmp_path / "7310"
    shutil.copytree(require(PARTNET / "7310"), folder)
    victim = sorted((folder / "textured_objs").glob("*.obj"))[0]
    victim.unlink()
    with pytest.raises(SimError) as caught:
        partnet.load_object(folder, np.random.default_rng(0))
    assert "7310" in str(caught.value) and victim.name in str(caught.value)


def test_a_broken_urdf_is_an_error_naming_object_and_file(tmp_path: Path) -> None:
    folder = tmp_path / "12248"
    shutil.copytree(require(PARTNET / "12248"), folder)
    (folder / "mobility.urdf").write_text("<robot name='x'><link name='base'>")
    with pytest.raises(SimError) as caught:
        partnet.load_object(folder, np.random.default_rng(0))
    assert "12248" in str(caught.value) and "mobility.urdf" in str(caught.value)
