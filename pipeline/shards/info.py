"""A dataset's metadata: ``meta/info.json`` (counts, shapes, schema) and ``meta/stats.json``."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from pipeline.io import atomic_write_text

INFO_PATH = "meta/info.json"
STATS_PATH = "meta/stats.json"
#: The dataset card (Markdown), at the dataset folder's top.
CARD_PATH = "README.md"
#: Where a split's shards live inside the dataset folder.
SHARD_TEMPLATE = "{split}/shard-{index:05d}.parquet"


@dataclass
class SplitInfo:
    """What one split holds."""

    samples: int = 0
    """Rows in the split."""
    shards: list[str] = field(default_factory=list)
    """Shard files, relative to the dataset folder, in order."""
    bytes: int = 0
    """Total size of the shard files."""
    per_category: dict[str, int] = field(default_factory=dict)
    """Rows per category (when the table has a ``category`` column)."""


@dataclass
class DatasetInfo:
    """Typed form of ``meta/info.json``."""

    table: str
    """Schema name of the rows (``sequence``, ``frame``)."""
    schema_version: int
    """Version of that schema."""
    dimensions: dict[str, int]
    """Bound named dimensions (frames, points, ...)."""
    shapes: dict[str, list[int]]
    """Shape of each fixed-size array column."""
    shard_template: str = SHARD_TEMPLATE
    """Path template of the shards, relative to the dataset folder."""
    splits: dict[str, SplitInfo] = field(default_factory=dict)
    """Per-split counts and files."""
    provenance: dict[str, Any] = field(default_factory=dict)
    """Inputs, params, package version and commit that made the data."""
    objects: dict[str, dict[str, str]] = field(default_factory=dict)
    """Objects split by object (PartNet-Mobility): id -> ``category``, ``split``, ``set``
    (``seen`` or ``unseen`` category) and ``folder``; empty when the table has none."""
    object_split_rule: str = ""
    """How ``objects`` were split, in words (ratios, salt, unseen categories)."""
    salvaged: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Split -> what was kept and lost of its damaged recording (``salvage.Damage.summary``)."""

    def write(self, root: str | Path) -> None:
        """Write ``meta/info.json`` under ``root``."""
        atomic_write_text(Path(root) / INFO_PATH, json.dumps(asdict(self), indent=2) + "\n")

    @classmethod
    def read(cls, root: str | Path) -> DatasetInfo:
        """Read ``meta/info.json`` under ``root``."""
        path = Path(root) / INFO_PATH
        try:
            raw = json.loads(path.read_text())
            raw["splits"] = {name: SplitInfo(**split) for name, split in raw.get("splits", {}).items()}
            return cls(**raw)
        except FileNotFoundError:
            raise FileNotFoundError(f"{path}: missing; is {root} a dataset folder?") from None
        except (json.JSONDecodeError, TypeError) as error:
            raise ValueError(f"{path}: not a valid dataset info file: {error}") from None

    @property
    def samples(self) -> int:
        """Rows over all splits."""
        return sum(split.samples for split in self.splits.values())
