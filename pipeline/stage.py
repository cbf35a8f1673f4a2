"""The opening every DVC stage script shares: its arguments, logging and its params block."""

from __future__ import annotations

import argparse
import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from pipeline.kernels import pin_cpu_kernels
from pipeline.params import load_params, realdata_root, validate_block
from pipeline.vulkan import use_checkout_vulkan

T = TypeVar("T")


@dataclass(frozen=True)
class Stage:
    """A stage script's command line and its block of the params file."""

    name: str
    """The stage's params block name."""
    params: dict[str, Any]
    """The stage's params block, as written."""
    args: argparse.Namespace
    """Its parsed command line (``--params`` and any the script added)."""

    def typed(self, definition: type[T]) -> T:
        """The stage's block validated as its typed ``definition`` (SystemExit naming a bad key)."""
        return validate_block(self.params, definition, self.name, self.args.params)

    def block(self, name: str) -> dict[str, Any]:
        """Another block of the same params file (a stage that reads one of another's keys)."""
        return load_params(self.args.params, name)

    @property
    def realdata(self) -> Path:
        """The real-data folder of the params file (``realdata``): paths into it are relative to it."""
        return realdata_root(self.args.params)

    def typed_block(self, name: str, definition: type[T]) -> T:
        """Another block of the same params file, validated as its typed ``definition``."""
        return validate_block(self.block(name), definition, name, self.args.params)


def log_as_a_stage() -> None:
    """Log at INFO with the logger's name, as every stage does (also a worker's initializer)."""
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")


def open_stage(
    block: str,
    description: str | None,
    *,
    pins_torch: bool = False,
    add_arguments: Callable[[argparse.ArgumentParser], None] | None = None,
) -> Stage:
    """Parse ``--params`` (and what ``add_arguments`` adds), log at INFO and read ``block``;
    ``pins_torch``: pin torch's CPU kernels first, so trainings repeat on any machine."""
    if pins_torch:
        pin_cpu_kernels()
    use_checkout_vulkan()  # before any renderer starts: stages run from a shell setup.sh never touched
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--params", default="params.yaml")
    if add_arguments is not None:
        add_arguments(parser)
    args = parser.parse_args()
    log_as_a_stage()
    return Stage(block, load_params(args.params, block), args)
