"""One camera's view of a door's two small markers: the planar PnP ambiguity is resolved by the
door's last pose, and a pose that jumps away from it, or an ambiguous view with none, is refused."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from pipeline.geometry import make_transform
from pipeline.groundtruth.pnp import candidates, jump, single_camera_pose

K = np.array([[600.0, 0, 320], [0, 600.0, 240], [0, 0, 1]])
D = np.zeros(5)


def _square(x: float, size: float = 0.04) -> NDArray[np.float64]:
    h = size / 2
    return np.array([[x - h, h, 0], [x + h, h, 0], [x + h, -h, 0], [x - h, -h, 0]])


#: Two 4 cm markers 10 cm apart on a door: a planar layout, small in the image.
LAYOUT = np.concatenate([_square(-0.05), _square(0.05)])


def _views(trials: int, seed: int = 0) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """(true camera_from_layout, its corners' pixels with 0.7 px noise) of doors 1.2-2 m away,
    turned 30-70° from the camera."""
    rng = np.random.default_rng(seed)
    views = []
    for _ in range(trials):
        turn = Rotation.from_euler("xyz", [rng.uniform(-30, 30), rng.uniform(30, 70), 0], degrees=True)
        pose = make_transform(turn, [rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2), rng.uniform(1.2, 2.0)])
        camera = LAYOUT @ pose[:3, :3].T + pose[:3, 3]
        pixels = camera @ K.T
        views.append((pose, pixels[:, :2] / pixels[:, 2:] + rng.normal(0, 0.7, (len(LAYOUT), 2))))
    return views


def test_the_last_pose_resolves_the_ambiguity_that_flips_plain_pnp() -> None:
    flipped_plain = flipped = refused = 0
    views = _views(200)
    for pose, pixels in views:
        _, rvec, tvec = cv2.solvePnP(LAYOUT, pixels, K, D, flags=cv2.SOLVEPNP_ITERATIVE)
        plain = make_transform(Rotation.from_rotvec(rvec.reshape(3)), tvec.reshape(3))
        flipped_plain += jump(pose, plain)[1] > 20
        last = make_transform(
            Rotation.from_matrix(pose[:3, :3]) * Rotation.from_euler("y", 5, degrees=True),
            pose[:3, 3] + [0.02, 0, 0],
        )  # a frame before: 2 cm and 5° away
        found = single_camera_pose(LAYOUT, pixels, K, D, last, frames_since=1)
        if found is None:
            refused += 1
            continue
        flipped += jump(pose, found)[1] > 20
        best = min(jump(pose, p)[1] for p, _ in candidates(LAYOUT, pixels, K, D, last))
        assert jump(pose, found)[1] <= best + 1.0  # the candidate chosen is as good as the best one
    assert flipped_plain >= 0.1 * len(views)  # without a guess about one view in six flips
    assert flipped == 0
    assert refused < 0.3 * len(views)


def test_a_pose_that_jumps_from_the_last_one_is_refused() -> None:
    pose, pixels = _views(1, seed=3)[0]
    far = pose.copy()
    far[:3, 3] += [0.8, 0.0, 0.0]
    assert single_camera_pose(LAYOUT, pixels, K, D, far, frames_since=1) is None
    assert single_camera_pose(LAYOUT, pixels, K, D, pose, frames_since=1) is not None


def test_an_ambiguous_view_without_a_last_pose_is_refused_or_right() -> None:
    answered = 0
    for pose, pixels in _views(100, seed=5):
        found = single_camera_pose(LAYOUT, pixels, K, D)
        if found is not None:
            answered += 1
            assert jump(pose, found)[1] <= 20  # never the flipped solution
    assert answered < 100  # some views are refused as ambiguous
