"""The ``plan`` params block, typed: the only home of its defaults."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

from pydantic import ConfigDict, Field

from pipeline.planning.adapt import AdaptConfig
from pipeline.planning.execute import ExecutionConfig
from pipeline.planning.paths import PathConfig
from pipeline.planning.robot import RobotConfig
from pipeline.refinement.frame_axes import SNAP_DEG
from pipeline.refinement.refine import Refinement

Positive = Annotated[float, Field(gt=0.0)]
Count = Annotated[int, Field(ge=0)]


@dataclass(frozen=True)
class RobotParams:
    """The robot that executes the OKSMs."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    urdf: str
    """Its URDF, under ``realdata``."""
    end_effector: str = "right_gripper_tip"
    """The link that grasps."""
    home: tuple[float, ...] = (0.0, -1.18, 0.0, 2.18, 0.0, 0.57, 3.3161, 0.0, 0.0)
    """First IK seed, one value per joint."""


@dataclass(frozen=True)
class AdaptParams:
    """Closed-loop execution: the predicted joints refitted to the held handle's path."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    refit_every: Annotated[int, Field(gt=0)] = 2
    """Waypoints between two refits."""
    min_travel: Positive = 0.005
    """Distance (m) the held point goes from the grasp before the first refit."""
    min_arc_deg: Positive = 3.0
    """Arc (deg) a fitted circle spans before it is taken as a hinge."""
    min_radius: Positive = 0.05
    """Smallest hinge radius (m) taken."""
    max_radius: Positive = 2.0
    """Largest hinge radius (m); a flatter path is a slide."""
    max_residual: Positive = 0.003
    """RMS distance (m) of the held points from an accepted circle or line."""
    give: Positive = 0.015
    """Deviation (m) before any refit at which the plan counts as resisted and the hand probes."""
    stall_waypoints: Annotated[int, Field(gt=0)] = 10
    """Waypoints over which a held point that moved less than ``stall_travel`` has stopped."""
    stall_travel: Positive = 0.002
    """Travel (m) under which the mechanism counts as at its end, and the hand stops."""

    def config(self) -> AdaptConfig:
        """These params as the execution takes them."""
        return AdaptConfig(
            self.refit_every,
            self.min_travel,
            self.min_arc_deg,
            self.min_radius,
            self.max_radius,
            self.max_residual,
            self.give,
            self.stall_waypoints,
            self.stall_travel,
        )


@dataclass(frozen=True)
class PlanParams:
    """Execution of predicted and true OKSMs by the paper's robot in SAPIEN."""

    __pydantic_config__ = ConfigDict(extra="forbid")
    data: str
    """Simulated shards: the objects of its test split, rebuilt as rendered."""
    model: str
    """Checkpoint whose predictions are executed."""
    robot: RobotParams
    """The robot."""
    metrics: str
    """Metrics file (success per source, predicted and true OKSMs)."""
    report: str
    """Markdown report of every trial."""
    pictures: str
    """Folder of frames of one predicted execution per category."""
    per_category: Count = 3
    """Procedural test objects per category."""
    partnet_per_category: Count = 2
    """PartNet-Mobility test objects per category (seen and unseen), one sample each."""
    draws: Annotated[int, Field(gt=0)] = 2
    """Point subsets the model sees of each object, predictions combined."""
    mirror: bool = True
    """Each also seen mirrored, as ``evaluate.mirror``."""
    snap_deg: Annotated[float, Field(ge=0.0, le=90.0)] = SNAP_DEG
    """Predicted directions this near an object-frame axis put on it, as ``evaluate.snap_deg``."""
    turn_check: bool = True
    """Each predicted hinge checked against the clouds, as ``evaluate.turn_check``."""
    hinge_fit: bool = True
    """Each predicted hinge line fitted to the clouds, as ``evaluate.hinge_fit``."""
    step_deg: Positive = 1.0
    """Arc step of a revolute joint, degrees."""
    step_m: Positive = 0.01
    """Line step of a prismatic joint, metres."""
    target_deg: Positive | None = None
    """Opening of every revolute joint; null: the OKSM's demonstrated limit."""
    target_m: Positive | None = None
    """Opening of every prismatic joint, metres; null: the demonstrated limit."""
    success_share: Annotated[float, Field(gt=0.0, le=1.0)] = 0.9
    """Share of the target opening that counts as opened."""
    max_deviation: Positive = 0.03
    """Largest planned-vs-handle deviation of a success, metres."""
    adapt: AdaptParams = AdaptParams()
    """How the closed-loop (``adaptive``) execution of the predicted OKSMs refits them."""
    pictures_per_joint: Count = 6
    """Frames of one predicted execution per category."""
    shader: Literal["minimal", "default"] = "minimal"
    """SAPIEN camera shader of those pictures."""
    workers: Annotated[int, Field(gt=0)] = 2
    """Objects executed side by side, one process each."""

    def robot_config(self, realdata: Path) -> RobotConfig:
        """The robot as these params name it (its URDF under ``realdata``)."""
        urdf = str(realdata / self.robot.urdf)
        return RobotConfig(urdf=urdf, end_effector=self.robot.end_effector, home=self.robot.home)

    def refinement(self) -> Refinement:
        """What is done to the predicted OKSMs after the network."""
        return Refinement(self.snap_deg, self.turn_check, self.hinge_fit)

    def path_config(self) -> PathConfig:
        """How joint paths are stepped and how far."""
        return PathConfig(
            step_deg=self.step_deg, step_m=self.step_m, target_deg=self.target_deg, target_m=self.target_m
        )

    def execution_config(self) -> ExecutionConfig:
        """How a trial is executed and judged."""
        return ExecutionConfig(
            success_share=self.success_share, max_deviation=self.max_deviation, shader=self.shader
        )
