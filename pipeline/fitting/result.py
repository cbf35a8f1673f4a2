"""What a joint fit returns: each candidate model's fit and the one selected."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from pipeline.geometry import nearest_point_on_line
from pipeline.oksm import Joint, JointType

Array = NDArray[np.float64]
ModelName = Literal["rigid", "prismatic", "revolute"]
MODELS: tuple[ModelName, ...] = ("rigid", "prismatic", "revolute")


@dataclass(frozen=True)
class FitConfig:
    """Noise model and robustness settings of the joint fitting (after Sturm et al., JAIR 2011)."""

    sigma_position: float = 0.005
    """Position noise floor, metres: residuals below it are not taken as evidence."""
    sigma_rotation: float = np.radians(2.0)
    """Orientation noise floor, radians (pose tracks only)."""
    outlier_ratio: float = 0.05
    """Prior share of outliers in the mixture likelihood (uniform over the track's extent)."""
    ransac_iterations: int = 200
    """Minimal-sample draws per model before the least-squares refinement."""
    inlier_threshold: float = 3.0
    """A frame is an outlier past this many noise sigmas."""
    seed: int = 0
    """Seed of the RANSAC draws, so that fits are repeatable."""
    min_revolute_sweep_deg: float = 20.0
    """Point tracks only: a circle fit sweeping less is no evidence of a hinge.

    One point's path carries no orientation, so a door and a drawer differ only by the
    curvature of the path; a short arc of a large radius is within what a tracker's
    systematic error makes of a straight pull (Sturm's drawer tracks bend by up to 27°).
    Pose tracks see the rotation itself and ignore this.
    """


@dataclass(frozen=True)
class ModelFit:
    """One candidate model fitted to a track."""

    model: ModelName
    """rigid, prismatic or revolute."""
    direction: Array | None
    """Unit axis direction (None for rigid)."""
    position: Array | None
    """A point on the axis, metres (None for rigid; anchored by ``JointFit.to_joint``)."""
    states: Array
    """State per frame relative to frame 0: radians (revolute), metres (prismatic), zeros (rigid)."""
    residuals: Array
    """Per-frame position residual, metres."""
    inliers: NDArray[np.bool_]
    """Frames within ``inlier_threshold`` sigmas of the model."""
    log_likelihood: float
    """Mixture log-likelihood of the track under the model."""
    n_params: int
    """Free parameters, for the BIC penalty."""
    rotation_residuals: Array | None = None
    """Per-frame orientation residual, radians (pose tracks only)."""
    admissible: bool = True
    """False when the model cannot be told apart from a simpler one here (see FitConfig)."""

    @property
    def bic(self) -> float:
        """Bayesian information criterion: -2 log L + k log n (lower is better)."""
        return -2.0 * self.log_likelihood + self.n_params * float(np.log(self.residuals.size))

    @property
    def rms(self) -> float:
        """Root-mean-square position residual over inliers, metres."""
        chosen = self.residuals[self.inliers] if self.inliers.any() else self.residuals
        return float(np.sqrt(np.mean(chosen**2)))


@dataclass(frozen=True)
class JointFit:
    """All candidate fits of one track and the model selected by BIC."""

    fits: dict[ModelName, ModelFit] = field(default_factory=dict)
    """Every model that was fitted."""

    @property
    def best(self) -> ModelFit:
        """The admissible fit with the lowest BIC."""
        return min((f for f in self.fits.values() if f.admissible), key=lambda f: f.bic)

    @property
    def model(self) -> ModelName:
        """Name of the selected model."""
        return self.best.model

    @property
    def scores(self) -> dict[ModelName, float]:
        """BIC of each model (lower is better)."""
        return {name: fit.bic for name, fit in self.fits.items()}

    def to_joint(self, anchor: Array, link: str = "") -> Joint:
        """The selected fit as an OKSM joint, its position the axis point nearest ``anchor``.

        ``anchor`` should be the moving link's centroid in frame 0 (SPEC's reference point).
        Raises ValueError when the selected model is rigid: a rigid link is no joint.
        """
        fit = self.best
        if fit.direction is None or fit.position is None:
            raise ValueError("the track is rigid: no joint to return")
        return Joint(
            type=JointType(fit.model),
            direction=fit.direction,
            position=nearest_point_on_line(anchor, fit.position, fit.direction),
            states=fit.states,
            limits=(float(fit.states.min()), float(fit.states.max())),
            link=link,
        )
