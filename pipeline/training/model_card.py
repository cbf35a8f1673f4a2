"""A model card beside each checkpoint: what trained it, on which data, and how well it did."""

from __future__ import annotations

import json
import platform
from pathlib import Path
from typing import Any

import torch

from pipeline.io import atomic_write_text
from pipeline.shards.info import DatasetInfo
from pipeline.shards.provenance import git_commit
from pipeline.shards.reader import open_dataset


def data_hashes(root: str | Path, splits: tuple[str, ...] = ("train", "val")) -> dict[str, str]:
    """Content hash (``ShardDataset.content_hash``) of each split of a dataset that exists."""
    present = DatasetInfo.read(Path(root)).splits
    return {
        split: open_dataset(root, split).content_hash() if split in present else "none" for split in splits
    }


def model_card(
    kind: str, params: dict[str, Any], data: dict[str, Any], result: dict[str, Any]
) -> dict[str, Any]:
    """The card's contents: the model, its params, its data (paths and hashes), its training."""
    history = result.get("history", [])
    return {
        "model": kind,
        "params": params,
        "data": data,
        "best_score": result.get("best_score"),
        "final_epoch": history[-1] if history else None,
        "parameters": result.get("parameters"),
        "seconds": result.get("seconds"),
        "device": str(result.get("device")),
        "ranks": result.get("ranks", 1),  # data-parallel processes (torchrun)
        "torch": str(torch.__version__),  # a plain str: checkpoints are read weights-only
        "cpu_kernels": torch.backends.cpu.get_cpu_capability(),  # pipeline.kernels
        "python": platform.python_version(),
        "git_commit": git_commit(),
    }


#: Points per frame assumed when a card does not record them (a checkpoint saved without its params).
DEFAULT_POINTS = 256


def trained_points(card: dict[str, Any]) -> int:
    """Points per frame the card's model was trained on: what it should see when it predicts
    (its motion channels are offsets to nearest points, which shrink as clouds get denser)."""
    return int(card.get("params", {}).get("points", DEFAULT_POINTS))


def write_card(folder: str | Path, card: dict[str, Any]) -> None:
    """``card.json`` and a readable ``card.md`` in ``folder``."""
    folder = Path(folder)
    atomic_write_text(folder / "card.json", json.dumps(card, indent=2, default=str) + "\n")
    final = card.get("final_epoch") or {}
    lines = [
        f"# Model card: {card['model']}",
        "",
        f"- trained on: `{card['data'].get('train')}` (content hashes {card['data'].get('hashes')})",
        f"- starts from: `{card['data'].get('init') or 'random weights'}`",
        f"- parameters: {card.get('parameters')}; device {card.get('device')}; "
        f"{card.get('seconds', 0):.0f} s of training",
        f"- best validation score (total loss): {card.get('best_score')}",
        f"- last epoch: {json.dumps(final)}",
        f"- code: git {card.get('git_commit')}, torch {card.get('torch')} "
        f"({card.get('cpu_kernels')} CPU kernels), python {card.get('python')}",
        "",
        "## Params",
        "",
        "```json",
        json.dumps(card["params"], indent=2, default=str),
        "```",
        "",
    ]
    atomic_write_text(folder / "card.md", "\n".join(lines))
