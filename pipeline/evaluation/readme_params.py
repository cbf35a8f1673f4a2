"""The ``readme`` params block, typed: the only home of its defaults."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from pydantic import ConfigDict, Field


@dataclass(frozen=True)
class ReadmeParams:
    """The README's results section, regenerated from a run's metrics."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    readme: str
    """The README whose results section is replaced."""
    evaluate: str
    """Folder of the evaluate stage's ``<model>.json``."""
    plan: str
    """The plan stage's metrics file."""
    source_picture: str
    """Picture of a prediction made by the evaluate stage."""
    picture: str
    """Where that picture is copied, kept in git so that the README shows it."""
    models: Annotated[tuple[str, ...], Field(min_length=1)]
    """Models in the table, in order."""
    sets: Annotated[tuple[str, ...], Field(min_length=1)]
    """Test sets in the table, in order."""
    featured: str = "pokenet"
    """The model set against each other one, per category (as ``evaluate.featured``)."""
    paired_set: str = "partnet_test"
    """The test set of that comparison."""
