"""Rigid, prismatic and revolute models of a link's pose track (N, 4, 4) relative to its parent.

The likelihood of a frame joins its translation residual (sigma_position) and its rotation
residual (sigma_rotation); outliers are uniform over the track's extent and over SO(3).
Relative motions are taken between frames far apart in time, so that the noise of any one
reference frame does not bias the axis.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from pipeline.fitting.likelihood import extent_volume, robust_sigma
from pipeline.fitting.points import fit_prismatic as fit_point_prismatic
from pipeline.fitting.result import FitConfig, ModelFit, ModelName
from pipeline.geometry import rotation_about_axis, unit

Array = NDArray[np.float64]

#: Volume of the rotation-vector ball of radius pi, the outlier density's support in SO(3).
_SO3_VOLUME = 4.0 / 3.0 * np.pi**4


def _log_likelihood(
    translation_residuals: Array, rotation_residuals: Array, points: Array, config: FitConfig
) -> tuple[float, NDArray[np.bool_]]:
    sigma_t = robust_sigma(translation_residuals, config.sigma_position)
    sigma_r = robust_sigma(rotation_residuals, config.sigma_rotation)
    log_gauss = (
        -0.5 * (translation_residuals / sigma_t) ** 2
        - 0.5 * (rotation_residuals / sigma_r) ** 2
        - 3.0 * np.log(2.0 * np.pi * sigma_t * sigma_r)
    )
    log_outlier = -np.log(extent_volume(points, 20.0 * config.sigma_position) * _SO3_VOLUME)
    g = config.outlier_ratio
    terms = np.stack([log_gauss + np.log1p(-g), np.full_like(log_gauss, log_outlier + np.log(g))])
    log_likelihood = float(np.sum(np.logaddexp(terms[0], terms[1])))
    inliers = (translation_residuals <= config.inlier_threshold * sigma_t) & (
        rotation_residuals <= config.inlier_threshold * sigma_r
    )
    return log_likelihood, inliers


def _fit(
    model: ModelName,
    poses: Array,
    predicted: Array,
    states: Array,
    direction: Array | None,
    position: Array | None,
    n_params: int,
    config: FitConfig,
) -> ModelFit:
    translation_residuals = np.linalg.norm(predicted[:, :3, 3] - poses[:, :3, 3], axis=1)
    rotation_error = Rotation.from_matrix(predicted[:, :3, :3]).inv() * Rotation.from_matrix(poses[:, :3, :3])
    rotation_residuals = rotation_error.magnitude()
    log_likelihood, inliers = _log_likelihood(
        translation_residuals, rotation_residuals, poses[:, :3, 3], config
    )
    return ModelFit(
        model=model,
        direction=direction,
        position=position,
        states=states,
        residuals=translation_residuals,
        inliers=inliers,
        log_likelihood=log_likelihood,
        n_params=n_params,
        rotation_residuals=rotation_residuals,
    )


def _mean_pose(poses: Array) -> tuple[Rotation, Array]:
    return Rotation.from_matrix(poses[:, :3, :3]).mean(), np.median(poses[:, :3, 3], axis=0)


def fit_rigid(poses: Array, config: FitConfig) -> ModelFit:
    """The link does not move: the mean rotation and the median translation."""
    rotation, translation = _mean_pose(poses)
    predicted = np.repeat(np.eye(4)[None], len(poses), axis=0)
    predicted[:, :3, :3] = rotation.as_matrix()
    predicted[:, :3, 3] = translation
    return _fit("rigid", poses, predicted, np.zeros(len(poses)), None, None, 6, config)


def fit_prismatic(poses: Array, config: FitConfig, rng: np.random.Generator) -> ModelFit:
    """The link translates along a line with a fixed orientation."""
    line = fit_point_prismatic(poses[:, :3, 3], config, rng)
    assert line.direction is not None and line.position is not None
    rotation, _ = _mean_pose(poses)
    predicted = np.repeat(np.eye(4)[None], len(poses), axis=0)
    predicted[:, :3, :3] = rotation.as_matrix()
    offset = poses[:, :3, 3] - line.position
    predicted[:, :3, 3] = line.position + np.outer(offset @ line.direction, line.direction)
    return _fit("prismatic", poses, predicted, line.states, line.direction, line.position, 8, config)


def _pairs(count: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Frame pairs half a track apart: their relative motions carry the largest angles."""
    gap = max(count // 2, 1)
    first = np.arange(count - gap)
    return first, first + gap


def fit_revolute(poses: Array, config: FitConfig, rng: np.random.Generator) -> ModelFit:
    """The link turns about a fixed line: direction from relative rotations, point by least squares."""
    rotations = Rotation.from_matrix(poses[:, :3, :3])
    first, second = _pairs(len(poses))
    relative = rotations[second] * rotations[first].inv()
    rotvecs = relative.as_rotvec()
    keep = np.ones(len(rotvecs), dtype=bool)
    for _ in range(3):  # trim outlying pairs, then re-estimate
        _, _, vt = np.linalg.svd(rotvecs[keep], full_matrices=False)
        direction = unit(vt[0])
        off_axis = np.linalg.norm(rotvecs - np.outer(rotvecs @ direction, direction), axis=1)
        scale = max(float(np.median(off_axis[keep])) * 1.4826, config.sigma_rotation / 4)
        keep = off_axis <= config.inlier_threshold * scale
        if keep.sum() < 2:
            keep[:] = True
            break
    # (I - R_ij) p = t_j - R_ij t_i for each pair ij: the fixed point of the relative motions.
    R = relative.as_matrix()[keep]
    lhs = (np.eye(3)[None] - R).reshape(-1, 3)
    rhs = (poses[second][keep, :3, 3] - np.einsum("nij,nj->ni", R, poses[first][keep, :3, 3])).reshape(-1)
    point = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
    states = (rotations * rotations[0].inv()).as_rotvec() @ direction
    states -= states[0]
    if states[np.argmax(np.abs(states))] < 0:
        direction, states = -direction, -states
    # Reference pose: the one that, turned back by each frame's state, best explains all frames.
    back = rotation_about_axis(direction, point, -states) @ poses
    reference_rotation, reference_translation = _mean_pose(back)
    reference = np.eye(4)
    reference[:3, :3] = reference_rotation.as_matrix()
    reference[:3, 3] = reference_translation
    predicted = rotation_about_axis(direction, point, states) @ reference
    del rng  # the pairwise estimate needs no random draws
    return _fit("revolute", poses, predicted, states, direction, point, 10, config)
