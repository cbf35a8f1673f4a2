"""Which split a real object belongs to, from a hash of its id: stable when objects are added.

Each object's split is read from where the SHA-256 of ``salt:object_id`` falls in [0, 1),
cut by the split ratios, so that adding or removing an object moves no other object. The
ratios apply to every category alike, so each category is split in about those proportions
(stratified in expectation); a category of few objects can come out uneven, which the
dataset card's counts per category show. A category named unseen goes whole to ``test``.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping

SPLITS = ("train", "val", "test")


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
