"""The ``record`` params block, typed: the only home of its defaults."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated, Literal

from pydantic import AfterValidator, ConfigDict, Field

from pipeline.recordings.writers import FORMATS
from pipeline.sim.procedural import CATEGORIES
from pipeline.simrig.rig import RigConfig
from pipeline.simrig.topic_layouts import LAYOUTS, check_layout

Positive = Annotated[float, Field(gt=0.0)]


def _category(name: str) -> str:
    if name not in CATEGORIES:
        raise ValueError(f"unknown procedural category {name!r} (known: {', '.join(CATEGORIES)})")
    return name


def _format(name: str) -> str:
    if name not in FORMATS:
        raise ValueError(f"unknown recording format {name!r} (known: {', '.join(FORMATS)})")
    return name


def _range(bounds: tuple[float, float]) -> tuple[float, float]:
    if not 0.0 <= bounds[0] <= bounds[1] < 90.0:
        raise ValueError(f"an elevation range is low <= high in [0, 90) degrees, not {list(bounds)}")
    return bounds


def _ordered(bounds: tuple[float, float]) -> tuple[float, float]:
    if not 0 < bounds[0] <= bounds[1]:
        raise ValueError(f"a range is 0 < low <= high, not {list(bounds)}")
    return bounds


Category = Annotated[str, AfterValidator(_category)]
Layout = Annotated[str, AfterValidator(check_layout)]
Elevation = Annotated[tuple[float, float], AfterValidator(_range)]


@dataclass(frozen=True)
class RecordParams:
    """The recorder: SAPIEN demonstrations with ArUco markers seen by two RGB-D cameras."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    output: str
    """Folder of the session folders (recordings and ``rig.json``)."""
    truth: str
    """Folder of the recorder's truth, read only by ``score_groundtruth``."""
    categories: Annotated[tuple[Category, ...], Field(min_length=1)] = ("microwave", "box", "drawer")
    """Procedural categories recorded."""
    per_category: Annotated[int, Field(gt=0)] = 4
    """Sessions per category."""
    formats: Annotated[tuple[Annotated[str, AfterValidator(_format)], ...], Field(min_length=1)] = FORMATS
    """Log formats, cycled over the sessions."""
    layouts: Annotated[tuple[Layout, ...], Field(min_length=1)] = tuple(LAYOUTS)
    """Camera drivers' topic names and encodings, cycled over the sessions."""
    width: Annotated[int, Field(gt=0)] = 640
    """Image width, pixels."""
    height: Annotated[int, Field(gt=0)] = 480
    """Image height, pixels."""
    focal: Positive = 600.0
    """Focal length, pixels."""
    baseline: Positive = 0.3
    """Distance between the cameras, metres."""
    distance_scale: Positive = 1.0
    """Rig distance, multiple of the one at which the object fills the image."""
    elevation_deg: Elevation = (30.0, 45.0)
    """Range of the rig's angle above the horizontal, degrees."""
    elevation_by_category: dict[Category, Elevation] = field(default_factory=dict)
    """Categories whose rig stands lower or higher than that."""
    rate_hz: Positive = 8.0
    """Frame rate of each camera."""
    shader: Literal["minimal", "default"] = "minimal"
    """SAPIEN camera shader (default: PBR, slower on software Vulkan)."""
    calibration_views: Annotated[int, Field(ge=3)] = 6
    """Board poses of the calibration recording (3 frames each)."""
    marker_size_m: Annotated[tuple[Positive, Positive], AfterValidator(_ordered)] | None = (0.04, 0.06)
    """Printed marker side drawn per session from [low, high], metres (null: 36 px at the object)."""
    markers_per_link: Annotated[tuple[int, int], AfterValidator(_ordered)] = (2, 4)
    """Most markers on one part, drawn per session from [low, high]."""
    room: bool = True
    """Walls behind and beside the object, as in a kitchen."""
    clutter: Annotated[int, Field(ge=0)] = 2
    """Boxes on the floor beside the object (with ``room``)."""
    workers: Annotated[int, Field(gt=0)] = 2
    """Sessions recorded at once (processes); the logs do not depend on it."""
    seed: int = 0
    """Seeds of the sessions."""

    def rig(self) -> RigConfig:
        """The two cameras as these params place them."""
        return RigConfig(
            width=self.width,
            height=self.height,
            focal=self.focal,
            rate_hz=self.rate_hz,
            baseline=self.baseline,
            distance_scale=self.distance_scale,
            elevation_deg=self.elevation_deg,
            shader=self.shader,
        )
