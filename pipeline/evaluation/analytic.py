"""The analytic reference: the foundation's joint fitting on each sample's segmented links.

Not a learned model: it reads the true per-point link labels (``point_link``), registers each
moving link's cloud from frame to frame with ICP (open3d, point-to-point, each frame started
from the previous one), and hands the link's poses to ``fit_pose_track``. It shows what
perfect segmentation and near-perfect correspondence give; clouds are re-sampled every frame,
so ICP stands in for the point correspondences the fit would want.
"""

from __future__ import annotations

import math

import numpy as np
import open3d as o3d
from numpy.typing import NDArray

from pipeline.fitting import FitConfig, fit_pose_track
from pipeline.geometry import nearest_point_on_line
from pipeline.networks.targets import onset
from pipeline.oksm import OKSM, Joint

Array = NDArray[np.float64]
#: Fewest points of a link in a frame for ICP to register it.
MIN_POINTS = 20


def _cloud(points: Array) -> o3d.geometry.PointCloud:
    return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))


def link_poses(points: Array, labels: NDArray[np.int16], link: int, max_distance: float) -> Array | None:
    """Poses (T, 4, 4) of link ``link`` relative to frame 0 by chained ICP; None when too few points."""
    clouds = [points[t][labels[t] == link] for t in range(len(points))]
    if any(len(c) < MIN_POINTS for c in clouds):
        return None
    source = _cloud(clouds[0])
    poses = [np.eye(4)]
    for target in clouds[1:]:
        result = o3d.pipelines.registration.registration_icp(
            source,
            _cloud(target),
            max_distance,
            poses[-1],
            o3d.pipelines.registration.TransformationEstimationPointToPoint(),
            o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=50),
        )
        poses.append(np.asarray(result.transformation))
    return np.stack(poses)


def analytic_oksm(
    points: Array, labels: NDArray[np.int16], object_id: str, category: str, source: str, slots: int = 3
) -> OKSM:
    """The OKSM fitted to a sample's segmented links (camera frame), joints ordered by onset."""
    on_object = points[0][labels[0] >= 0] if (labels[0] >= 0).any() else points[0]  # without the hand (-1)
    extent = float(np.linalg.norm(on_object.max(axis=0) - on_object.min(axis=0)))
    config = FitConfig(sigma_position=0.004 * max(extent, 0.1), sigma_rotation=math.radians(2.0))
    joints: list[tuple[float, Joint]] = []
    for link in range(1, slots + 1):
        poses = link_poses(points, labels, link, 0.05 * max(extent, 0.1))
        if poses is None:
            continue
        fit = fit_pose_track(poses, config)
        best = fit.best
        if fit.model == "rigid" or best.direction is None or best.position is None:
            continue
        centroid = points[0][labels[0] == link].mean(axis=0)
        states = np.asarray(best.states, np.float64) - float(best.states[0])
        joint = Joint.with_unit_direction(
            type=best.model,
            direction=best.direction,
            position=nearest_point_on_line(centroid, best.position, best.direction),
            states=states,
            limits=(float(states.min()), float(states.max())),
        )
        joints.append((onset(states), joint))
    joints.sort(key=lambda item: item[0])
    return OKSM(object_id, category, source, len(points), tuple(j for _, j in joints))
