"""Which split a real object belongs to, from a hash of its id: stable when objects are added.

Each object's split is read from where the SHA-256 of ``salt:object_id`` falls in [0, 1),
cut by the split ratios, so that adding or removing an object moves no other object. The
ratios apply to every category alike, so each category is split in those proportions in
expectation; with few objects a salt can leave a category uneven. ``stratification_faults``
says where a salt does (the render stage logs it and the dataset card records it), and
``first_stratified_salt`` finds a salt that splits a given set of objects in proportion.
A category named unseen goes whole to ``test``.
"""

from __future__ import annotations

import hashlib
from collections import Counter
from collections.abc import Mapping

from pipeline.splits import SPLITS


def hash_share(object_id: str, salt: str = "") -> float:
    """Where ``object_id`` falls in [0, 1): the first 8 bytes of SHA-256 of ``salt:object_id``."""
    digest = hashlib.sha256(f"{salt}:{object_id}".encode()).digest()
    return int.from_bytes(digest[:8], "big") / 2.0**64


def object_split(object_id: str, ratios: Mapping[str, float], salt: str = "") -> str:
    """The split of ``object_id``: train, val or test in proportion to ``ratios``."""
    unknown = sorted(set(ratios) - set(SPLITS))
    if unknown or any(value < 0 for value in ratios.values()) or sum(ratios.values()) <= 0:
        raise ValueError(f"split ratios must be non-negative shares of {SPLITS}, not {dict(ratios)}")
    total = sum(ratios.values())
    share, edge = hash_share(object_id, salt), 0.0
    for name in SPLITS:
        edge += ratios.get(name, 0.0) / total
        if share < edge:
            return name
    return next(name for name in reversed(SPLITS) if ratios.get(name, 0.0) > 0)


def split_objects(
    categories: Mapping[str, str], ratios: Mapping[str, float], unseen: tuple[str, ...] = (), salt: str = ""
) -> dict[str, str]:
    """Object id -> split, for objects given as id -> category; unseen categories go to test."""
    return {
        object_id: "test" if category in unseen else object_split(object_id, ratios, salt)
        for object_id, category in categories.items()
    }


def stratification_faults(
    categories: Mapping[str, str], ratios: Mapping[str, float], unseen: tuple[str, ...] = (), salt: str = ""
) -> list[str]:
    """Where a split is out of proportion: a seen category whose count in a split is 1 or more
    away from its share of the category, or that has no training object."""
    splits = split_objects(categories, ratios, unseen, salt)
    counts = Counter((category, splits[object_id]) for object_id, category in categories.items())
    sizes = Counter(category for category in categories.values() if category not in unseen)
    total = sum(ratios.values())
    faults = []
    for category, size in sorted(sizes.items()):
        for name in SPLITS:
            target = size * ratios.get(name, 0.0) / total
            if abs(counts[category, name] - target) >= 1:
                faults.append(f"{category}: {counts[category, name]} {name} of {size} (share {target:.1f})")
        if counts[category, "train"] == 0:
            faults.append(f"{category}: no train object of {size}")
    return faults


def first_stratified_salt(
    categories: Mapping[str, str],
    ratios: Mapping[str, float],
    unseen: tuple[str, ...] = (),
    tries: int = 100_000,
) -> str:
    """The first salt "0", "1", ... with no ``stratification_faults`` for these objects."""
    for number in range(tries):
        if not stratification_faults(categories, ratios, unseen, str(number)):
            return str(number)
    raise ValueError(f"no salt of the first {tries} splits these {len(categories)} objects in proportion")
