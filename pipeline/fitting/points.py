"""Rigid, prismatic and revolute models of a single 3-D point track (N, 3).

Each model: RANSAC on minimal samples for robustness, then a least-squares refinement on
the inliers (scipy), then per-frame states and the mixture likelihood of all frames.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from pipeline.fitting.likelihood import extent_volume, mixture_log_likelihood, robust_sigma
from pipeline.fitting.result import FitConfig, ModelFit, ModelName
from pipeline.geometry import unit

Array = NDArray[np.float64]


def _finish(
    model: ModelName,
    points: Array,
    residuals: Array,
    states: Array,
    direction: Array | None,
    position: Array | None,
    n_params: int,
    config: FitConfig,
) -> ModelFit:
    sigma = robust_sigma(residuals, config.sigma_position)
    inliers = residuals <= config.inlier_threshold * sigma
    volume = extent_volume(points, 20.0 * config.sigma_position)
    log_likelihood = mixture_log_likelihood(residuals, sigma, config.outlier_ratio, volume)
    return ModelFit(
        model=model,
        direction=direction,
        position=position,
        states=states,
        residuals=residuals,
        inliers=inliers,
        log_likelihood=log_likelihood,
        n_params=n_params,
    )


def fit_rigid(points: Array, config: FitConfig) -> ModelFit:
    """The point does not move: its coordinate-wise median."""
    centre = np.median(points, axis=0)
    residuals = np.linalg.norm(points - centre, axis=1)
    return _finish("rigid", points, residuals, np.zeros(len(points)), None, None, 3, config)


def _line_residuals(points: Array, origin: Array, direction: Array) -> Array:
    offset = points - origin
    return np.linalg.norm(offset - np.outer(offset @ direction, direction), axis=1)


def _pca_line(points: Array) -> tuple[Array, Array]:
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    return centre, vt[0]


def fit_prismatic(points: Array, config: FitConfig, rng: np.random.Generator) -> ModelFit:
    """The point moves along a line; states are signed distances from frame 0."""
    threshold = config.inlier_threshold * config.sigma_position
    best_cost, best = np.inf, _pca_line(points)
    for _ in range(config.ransac_iterations):
        i, j = rng.choice(len(points), size=2, replace=False)
        chord = points[j] - points[i]
        if np.linalg.norm(chord) < 1e-9:
            continue
        residuals = _line_residuals(points, points[i], unit(chord))
        cost = float(np.sum(np.minimum(residuals, threshold) ** 2))  # MSAC
        if cost < best_cost:
            best_cost, best = cost, (points[i], unit(chord))
    inliers = _line_residuals(points, *best) <= threshold
    if inliers.sum() >= 2:
        best = _pca_line(points[inliers])
    origin, direction = best
    states = (points - points[0]) @ direction
    if states[np.argmax(np.abs(states))] < 0:  # positive states = the way it was opened
        direction, states = -direction, -states
    residuals = _line_residuals(points, origin, direction)
    return _finish("prismatic", points, residuals, states, direction, origin, 4, config)


def _circumcircle(a: Array, b: Array, c: Array) -> tuple[Array, Array, float] | None:
    """Centre, plane normal and radius of the circle through three points (None if collinear)."""
    ab, ac = b - a, c - a
    normal = np.cross(ab, ac)
    area2 = float(normal @ normal)
    if area2 < 1e-12:
        return None
    centre = a + (np.cross(normal, ab) * (ac @ ac) + np.cross(ac, normal) * (ab @ ab)) / (2 * area2)
    return centre, normal / np.sqrt(area2), float(np.linalg.norm(a - centre))


def _circle_residuals(points: Array, centre: Array, normal: Array, radius: float) -> Array:
    offset = points - centre
    height = offset @ normal
    in_plane = np.linalg.norm(offset - np.outer(height, normal), axis=1)
    return np.hypot(in_plane - radius, height)


def _normal_from_angles(theta: float, phi: float) -> Array:
    return np.array([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)])


def _refine_circle(
    points: Array, centre: Array, normal: Array, radius: float, scale: float
) -> tuple[Array, Array, float]:
    theta0 = float(np.arccos(np.clip(normal[2], -1, 1)))
    phi0 = float(np.arctan2(normal[1], normal[0]))

    def residuals(x: Array) -> Array:
        n = _normal_from_angles(x[3], x[4])
        offset = points - x[:3]
        height = offset @ n
        in_plane = np.linalg.norm(offset - np.outer(height, n), axis=1)
        return np.concatenate([in_plane - x[5], height])

    x0 = np.concatenate([centre, [theta0, phi0, radius]])
    solution = least_squares(residuals, x0, loss="soft_l1", f_scale=scale, max_nfev=200)
    x = solution.x
    return x[:3], _normal_from_angles(x[3], x[4]), float(abs(x[5]))


def fit_revolute(points: Array, config: FitConfig, rng: np.random.Generator) -> ModelFit:
    """The point moves on a circle; the axis is its normal through its centre."""
    threshold = config.inlier_threshold * config.sigma_position
    best_cost, best = np.inf, None
    for _ in range(config.ransac_iterations):
        sample = rng.choice(len(points), size=3, replace=False)
        circle = _circumcircle(*points[sample])
        if circle is None:
            continue
        residuals = _circle_residuals(points, *circle)
        cost = float(np.sum(np.minimum(residuals, threshold) ** 2))
        if cost < best_cost:
            best_cost, best = cost, circle
    if best is None:  # every sample collinear: a degenerate, very large circle
        centre, direction = _pca_line(points)
        best = (centre + 1e3 * np.cross(direction, [0.0, 0.0, 1.0]), np.array([0.0, 0.0, 1.0]), 1e3)
    inliers = _circle_residuals(points, *best) <= threshold
    chosen = points[inliers] if inliers.sum() >= 3 else points
    centre, normal, radius = _refine_circle(chosen, *best, scale=config.sigma_position)
    offset = points - centre
    offset -= np.outer(offset @ normal, normal)
    reference = unit(offset[0])
    angles = np.arctan2(np.cross(reference, offset) @ normal, offset @ reference)
    states = np.unwrap(angles)
    states -= states[0]
    if states[np.argmax(np.abs(states))] < 0:
        normal, states = -normal, -states
    residuals = _circle_residuals(points, centre, normal, radius)
    return _finish("revolute", points, residuals, states, normal, centre, 6, config)
