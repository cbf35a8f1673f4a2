"""The split of real objects by a hash of their id: stable, in proportion, unseen categories whole."""

from __future__ import annotations

from collections import Counter

import pytest

from pipeline.params import read_block
from pipeline.sim import partnet
from pipeline.sim.object_split import (
    first_stratified_salt,
    hash_share,
    object_split,
    split_objects,
    stratification_faults,
)
from pipeline.sim.render_params import RenderSimParams
from tests.conftest import REALDATA, REPO, require

RATIOS = {"train": 0.6, "val": 0.1, "test": 0.3}


def test_adding_objects_moves_no_other_object() -> None:
    before = {str(i): "fridge" if i % 2 else "oven" for i in range(200)}
    after = before | {str(i): "box" for i in range(200, 260)}
    first, second = split_objects(before, RATIOS, salt="1"), split_objects(after, RATIOS, salt="1")
    assert all(second[k] == split for k, split in first.items())
    assert split_objects(before, RATIOS, salt="2") != first  # another salt, another split


def test_every_category_is_split_in_about_the_ratios() -> None:
    objects = {f"{category}-{i}": category for category in ("fridge", "oven") for i in range(400)}
    splits = split_objects(objects, RATIOS)
    for category in ("fridge", "oven"):
        counts = Counter(split for key, split in splits.items() if objects[key] == category)
        for name, share in RATIOS.items():
            assert abs(counts[name] / 400 - share) < 0.07, (category, counts)


def test_unseen_categories_go_whole_to_test() -> None:
    objects = {str(i): "table" if i < 30 else "fridge" for i in range(100)}
    splits = split_objects(objects, RATIOS, unseen=("table",))
    assert {splits[str(i)] for i in range(30)} == {"test"}
    assert "train" in {splits[str(i)] for i in range(30, 100)}


def test_the_hash_is_uniform_and_fixed() -> None:
    shares = [hash_share(str(i)) for i in range(2000)]
    assert min(shares) >= 0 and max(shares) < 1 and abs(sum(shares) / len(shares) - 0.5) < 0.03
    assert hash_share("7310", "1") == hash_share("7310", "1") != hash_share("7310", "")
    assert object_split("x", {"train": 0.0, "test": 1.0}) == "test"


def test_bad_ratios_are_refused() -> None:
    with pytest.raises(ValueError, match="split ratios"):
        object_split("x", {"train": 0.5, "tset": 0.5})
    with pytest.raises(ValueError, match="split ratios"):
        object_split("x", {"train": -1.0, "test": 2.0})


def test_a_split_out_of_proportion_is_named_and_a_salt_in_proportion_found() -> None:
    objects = {
        f"{category}-{i}": category for category, size in (("box", 7), ("oven", 6)) for i in range(size)
    }
    objects["door-0"] = "door"
    faults_by_salt = {str(n): stratification_faults(objects, RATIOS, salt=str(n)) for n in range(40)}
    assert any(faults for faults in faults_by_salt.values())
    fault = next(faults for faults in faults_by_salt.values() if faults)[0]
    assert fault.split(":")[0] in {"box", "oven", "door"} and "of" in fault
    salt = first_stratified_salt(objects, RATIOS)
    assert stratification_faults(objects, RATIOS, salt=salt) == []
    counts = Counter(
        (objects[key], split) for key, split in split_objects(objects, RATIOS, salt=salt).items()
    )
    assert counts["box", "train"] in (4, 5) and counts["door", "train"] == 1
    assert stratification_faults({"t-1": "table"}, RATIOS, unseen=("table",)) == []


def test_the_configured_salt_splits_the_shared_objects_in_proportion() -> None:
    params = read_block(REPO / "params.yaml", "render_sim", RenderSimParams)
    folders = partnet.find_objects([str(require(REALDATA / d)) for d in params.partnet_dirs])
    categories = {f.name: partnet.category_of(f) for f in folders if partnet.refusal(f) is None}
    assert len(categories) >= 70
    faults = stratification_faults(
        categories, params.partnet_split_ratios, tuple(params.partnet_unseen), params.partnet_split_salt
    )
    assert faults == []
