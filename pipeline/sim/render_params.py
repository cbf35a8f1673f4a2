"""The ``render_sim`` params block, typed: the only home of its defaults, checked before any work."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

from pydantic import AfterValidator, ConfigDict, Field

from pipeline.sim.camera import CameraConfig
from pipeline.sim.dataset import SimDatasetConfig
from pipeline.sim.procedural import CATEGORIES
from pipeline.sim.sample import SampleSettings
from pipeline.sim.sampling import NoiseConfig
from pipeline.splits import SPLITS

Count = Annotated[int, Field(ge=0)]
Share = Annotated[float, Field(ge=0.0, le=1.0)]
Positive = Annotated[float, Field(gt=0.0)]


def _split(name: str) -> str:
    if name not in SPLITS:
        raise ValueError(f"unknown split {name!r} (known: {', '.join(SPLITS)})")
    return name


Split = Annotated[str, AfterValidator(_split)]


def _procedural(name: str) -> str:
    if name not in CATEGORIES:
        raise ValueError(f"unknown procedural category {name!r} (known: {', '.join(CATEGORIES)})")
    return name


Category = Annotated[str, AfterValidator(_procedural)]


@dataclass(frozen=True)
class DepthNoise:
    """Depth noise along the pixel ray: sigma(z) = base + quadratic * (z - 0.4)^2."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    base: Annotated[float, Field(ge=0.0)] = 0.0012
    """Standard deviation at 0.4 m, metres."""
    quadratic: Annotated[float, Field(ge=0.0)] = 0.0019
    """Its growth with (depth - 0.4 m)^2, metres per m^2."""
    dropout: Share = 0.01
    """Share of object pixels lost."""


@dataclass(frozen=True)
class RenderSimParams:
    """Simulated demonstrations: procedural objects and PartNet-Mobility objects, to shards."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    output: str
    """Dataset folder written (``train``, ``val``, ``test`` and ``meta/``)."""
    pictures: str
    """Folder of one picture per category."""
    metrics: str
    """Metrics file (counts, refusals, rejected views, speed)."""
    per_category: dict[Category, Count] = field(default_factory=dict)
    """Procedural samples (each a new object) per category."""
    partnet_dirs: tuple[str, ...] = ()
    """Folders searched for PartNet-Mobility objects (``mobility.urdf``); missing ones are skipped."""
    partnet_samples_per_object: dict[Split, Count] = field(
        default_factory=lambda: {"train": 6, "val": 4, "test": 4}
    )
    """Samples of each PartNet-Mobility object, by its split."""
    partnet_split_ratios: dict[Split, Share] = field(
        default_factory=lambda: {"train": 0.6, "val": 0.1, "test": 0.3}
    )
    """Shares of the PartNet-Mobility objects per split, by a hash of the object id."""
    partnet_split_salt: str = "7508"
    """Salt of that hash (``object_split.first_stratified_salt`` of the shared objects)."""
    partnet_unseen: tuple[str, ...] = ("table",)
    """PartNet categories kept out of training whole (the unseen-category test set)."""
    partnet_real_size: bool = True
    """PartNet objects scaled to a real size for their category (``pipeline.sim.real_size``)."""
    split_ratios: dict[Split, Share] = field(
        default_factory=lambda: {"train": 0.48, "val": 0.06, "test": 0.46}
    )
    """Shares of each procedural category's samples per split."""
    held_out: tuple[Category, ...] = ("furniture",)
    """Procedural categories kept out of training (test only)."""
    frames: Annotated[int, Field(ge=2)] = 12
    """Frames per demonstration."""
    points: Annotated[int, Field(ge=1)] = 1024
    """Points per frame after farthest-point sampling."""
    presample: Annotated[int, Field(ge=1)] = 4096
    """Random subset taken before farthest-point sampling."""
    width: Annotated[int, Field(ge=8)] = 320
    """Image width, pixels."""
    height: Annotated[int, Field(ge=8)] = 240
    """Image height, pixels."""
    fovy_deg: Annotated[float, Field(gt=0.0, lt=180.0)] = 50.0
    """Vertical field of view, degrees."""
    shader: Literal["minimal", "default"] = "minimal"
    """SAPIEN camera shader."""
    depth_noise: DepthNoise = field(default_factory=DepthNoise)
    """Depth-noise model."""
    min_opening: Share = 0.4
    """Smallest target opening, share of a joint's range."""
    max_joints: Annotated[int, Field(ge=1)] = 3
    """Most joints per demonstration."""
    object_attempts: Annotated[int, Field(ge=1)] = 4
    """Draws of a PartNet object's joints and order tried when a moving part stays out of view."""
    min_part_share: Share = 0.02
    """Least share of the object's pixels a part must cover while it moves (else another view)."""
    hand_in_cloud: bool = True
    """The demonstrator's hand stays in the clouds (``point_link`` -1), as in every recording."""
    backend: Literal["auto", "sapien", "open3d"] = "auto"
    """Renderer: auto (SAPIEN if a Vulkan device works, else Open3D), sapien or open3d."""
    workers: Annotated[int, Field(ge=1)] = 2
    """Render processes."""
    max_failure_ratio: Share = 0.05
    """The stage fails when more samples than this share fail."""
    seed: Count = 0
    """Base seed of every sample."""

    def dataset_config(self, realdata: Path = Path()) -> SimDatasetConfig:
        """What the dataset holds and how each sample is rendered."""
        settings = SampleSettings(
            frames=self.frames,
            points=self.points,
            presample=self.presample,
            camera=CameraConfig(
                width=self.width, height=self.height, fovy_deg=self.fovy_deg, shader=self.shader
            ),
            noise=NoiseConfig(self.depth_noise.base, self.depth_noise.quadratic, self.depth_noise.dropout),
            min_opening=self.min_opening,
            max_joints=self.max_joints,
            min_part_share=self.min_part_share,
            object_attempts=self.object_attempts,
            real_size=self.partnet_real_size,
            hand_in_cloud=self.hand_in_cloud,
        )
        return SimDatasetConfig(
            per_category=dict(self.per_category),
            partnet_dirs=tuple(str(realdata / folder) for folder in self.partnet_dirs),
            partnet_samples_per_object=dict(self.partnet_samples_per_object),
            split_ratios=dict(self.split_ratios),
            partnet_split_ratios=dict(self.partnet_split_ratios),
            partnet_split_salt=self.partnet_split_salt,
            partnet_unseen=self.partnet_unseen,
            held_out=self.held_out,
            seed=self.seed,
            backend=self.backend,
            workers=self.workers,
            max_failure_ratio=self.max_failure_ratio,
            settings=settings,
        )
