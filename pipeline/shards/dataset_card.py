"""The dataset card written into every dataset folder (``README.md``): what a row is, every
field with its unit, the splits and their counts, where the data came from, how to load it,
and the terms that come with PartNet-Mobility samples."""

from __future__ import annotations

import json

from pipeline.shards.info import DatasetInfo
from pipeline.shards.schema import TableSchema

#: Terms of use that PartNet-Mobility derived samples carry (SAPIEN dataset terms).
PARTNET_TERMS = (
    "Samples whose `source` is `partnet` are rendered from PartNet-Mobility objects (the SAPIEN "
    "dataset). They carry its terms of use: academic, non-commercial research and education "
    "only; no redistribution of the models themselves; cite SAPIEN (Xiang et al., CVPR 2020), "
    "PartNet (Mo et al., CVPR 2019) and ShapeNet (Chang et al., 2015). Procedural samples and "
    "recordings made by this pipeline carry the project's licence."
)


def _kind(spec: dict[str, object], shapes: dict[str, list[int]]) -> str:
    """The field's type, fixed-size arrays with their bound shape (e.g. float32[12, 1024, 3])."""
    kind = spec["type"]
    if isinstance(kind, dict) and "fixed" in kind:
        shape = shapes.get(str(spec["name"])) or list(kind.get("shape") or [])
        return f"{kind['fixed']}[{', '.join(str(d) for d in shape)}]"
    return kind if isinstance(kind, str) else json.dumps(kind)


def _objects_section(info: DatasetInfo) -> list[str]:
    """Objects split by object: counts per category and split, the rule, the ids of each split."""
    if not info.objects:
        return []
    categories = sorted({entry["category"] for entry in info.objects.values()})
    splits = sorted({entry["split"] for entry in info.objects.values()})
    lines = ["", "## Objects by split", "", info.object_split_rule, ""]
    lines += ["| category | set | " + " | ".join(splits) + " |", "|---|---|" + "---|" * len(splits)]
    for category in categories:
        entries = [e for e in info.objects.values() if e["category"] == category]
        counts = " | ".join(str(sum(e["split"] == split for e in entries)) for split in splits)
        lines.append(f"| {category} | {entries[0]['set']} | {counts} |")
    lines.append("")
    for split in splits:
        ids = sorted(i for i, e in info.objects.items() if e["split"] == split)
        lines.append(f"- {split}: {', '.join(ids)}")
    return lines


def dataset_card(info: DatasetInfo, schema: TableSchema) -> str:
    """The card of a dataset as Markdown."""
    dims = ", ".join(f"{name} = {value}" for name, value in sorted(info.dimensions.items()))
    lines = [
        f"# Dataset: `{schema.name}` rows, schema v{schema.version}",
        "",
        f"{schema.description} Dimensions: {dims}.",
        "Written by the oksm pipeline; `meta/info.json` holds the same facts for programs and "
        "`meta/stats.json` per-column statistics.",
        "",
        "## Splits",
        "",
        "| split | samples | shards | MB | per category |",
        "|---|---|---|---|---|",
    ]
    for name, split in sorted(info.splits.items()):
        counts = ", ".join(f"{c} {n}" for c, n in sorted(split.per_category.items()))
        megabytes = split.bytes / 1e6
        lines.append(f"| {name} | {split.samples} | {len(split.shards)} | {megabytes:.1f} | {counts} |")
    lines += _objects_section(info)
    lines += ["", "## Fields", "", "| field | type | unit | meaning |", "|---|---|---|---|"]
    for spec in schema.fields:
        meaning = str(spec.get("description", "")).replace("|", "\\|")
        kind, unit = _kind(dict(spec), info.shapes), spec.get("unit") or ""
        lines.append(f"| `{spec['name']}` | {kind} | {unit} | {meaning} |")
    provenance = info.provenance
    lines += [
        "",
        "## Provenance",
        "",
        f"- package version {provenance.get('package_version', '?')}, git commit "
        f"`{provenance.get('git_commit', '?')}`",
        f"- inputs (sha256): {len(provenance.get('inputs', {}))} listed in `meta/info.json`",
        "- the params that made it are in `meta/info.json` (`provenance.params`)",
        "",
        "## Loading",
        "",
        "```python",
        "import pandas as pd, pyarrow.dataset as ds",
        'frame = pd.read_parquet("<this folder>/train")            # pandas',
        'table = ds.dataset("<this folder>/train", format="parquet").to_table()  # pyarrow',
        "from pipeline.shards.torch_dataset import ShardStream     # PyTorch, streamed, schema checked",
        'stream = ShardStream("<this folder>", "train", batch_size=16, shuffle=True)',
        "```",
        "",
        "Fixed-size arrays are stored flat (row-major); `meta/info.json` `shapes` gives each one's shape.",
        "",
        "## Licence",
        "",
        PARTNET_TERMS,
        "",
    ]
    return "\n".join(lines)
