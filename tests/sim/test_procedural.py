"""Procedural objects: every category builds, varies with the seed, respects access, and opens outward."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pipeline.geometry import transform_points
from pipeline.sim.procedural import CATEGORIES, generate

#: (fewest, most) operated joints and the joint types each category may have.
EXPECTED = {
    "microwave": ((1, 1), {"revolute"}),
    "laptop": ((1, 1), {"revolute"}),
    "washing_machine": ((1, 1), {"revolute"}),
    "fridge": ((2, 3), {"revolute", "prismatic"}),
    "drawer": ((1, 3), {"prismatic"}),
    "box": ((1, 2), {"revolute"}),
    "furniture": ((2, 3), {"revolute", "prismatic"}),
}


def test_the_seven_categories_exist() -> None:
    assert set(CATEGORIES) == set(EXPECTED)


@pytest.mark.parametrize("category", sorted(EXPECTED))
def test_joint_counts_and_types_per_category(category: str, tmp_path: Path) -> None:
    (low, high), allowed = EXPECTED[category]
    counts = set()
    for seed in range(12):
        obj = generate(category, seed, tmp_path)
        kinds = {obj.articulation.joints[name].type for name in obj.order}
        assert kinds <= allowed
        assert low <= len(obj.order) <= high
        counts.add(len(obj.order))
        if category in ("fridge", "furniture"):
            assert kinds == {"revolute", "prismatic"}
    assert counts == set(range(low, high + 1)), f"{category}: seeds 0-11 gave joint counts {sorted(counts)}"


def test_fridge_drawer_comes_after_the_door_in_front_of_it(tmp_path: Path) -> None:
    for seed in range(20):
        obj = generate("fridge", seed, tmp_path)
        drawer = obj.order.index("crisper_drawer_slide")
        closed = obj.closed_qpos()
        poses = obj.articulation.link_poses(closed)
        op = obj.operations[drawer]
        grasp = transform_points(poses[op.contact.link], op.contact.point)
        meshes = obj.articulation.world_meshes(closed)
        covering = [
            k
            for k, earlier in enumerate(obj.operations)
            if earlier.joint.endswith("door_hinge")
            and meshes[earlier.contact.link].bounds[0][1]
            <= grasp[1]
            <= meshes[earlier.contact.link].bounds[1][1]
            and meshes[earlier.contact.link].bounds[0][2]
            <= grasp[2]
            <= meshes[earlier.contact.link].bounds[1][2]
        ]
        assert covering, f"fridge-{seed}: no door covers the drawer"
        assert min(covering) < drawer, f"fridge-{seed}: drawer operated before its door: {obj.order}"


@pytest.mark.parametrize("category", sorted(EXPECTED))
def test_same_seed_same_object_other_seed_other_object(category: str, tmp_path: Path) -> None:
    first = generate(category, 3, tmp_path / "a").urdf.read_text()
    again = generate(category, 3, tmp_path / "b").urdf.read_text()
    other = generate(category, 4, tmp_path / "c").urdf.read_text()
    assert first == again
    assert first != other


@pytest.mark.parametrize("category", sorted(EXPECTED))
def test_opening_moves_each_grasp_point_away_from_the_body(category: str, tmp_path: Path) -> None:
    for seed in range(6):
        obj = generate(category, seed, tmp_path)
        center, radius = obj.bounds()
        assert 0.1 < radius < 1.5, f"{obj.object_id}: bounding radius {radius:.2f} m"
        for op in obj.operations:
            closed = obj.articulation.link_poses(obj.closed_qpos())[op.contact.link]
            opened = obj.articulation.link_poses(obj.articulation.qpos({op.joint: 0.3 * op.open_limit}))
            start = transform_points(closed, op.contact.point)
            moved = transform_points(opened[op.contact.link], op.contact.point)
            # Doors and drawers come toward the front (+x); lids and flaps rise.
            assert (moved - start)[0] > 1e-3 or (moved - start)[2] > 1e-3, (obj.object_id, op.joint)
            assert np.linalg.norm(start - center) <= radius + 0.05
