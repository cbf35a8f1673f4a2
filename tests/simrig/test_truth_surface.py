"""The recorder's truth as a scorer reads it: the hand proxy's points, and a crop's scores."""

from __future__ import annotations

import numpy as np

from pipeline.geometry import make_transform
from pipeline.simrig.truth_surface import crop_scores, in_hand


def test_points_on_the_hand_proxy_are_told_apart_at_its_pose() -> None:
    hand = make_transform(np.eye(3), [0.2, 0.0, 1.0])
    truth = {"frames": [{"hand": hand.tolist()}, {}]}
    points = np.array([[0.2, 0.0, 0.98], [0.2, 0.02, 0.823], [0.2, 0.0, 1.2], [0.0, 0.0, 1.0]])
    assert in_hand(points, truth, 0).tolist() == [True, True, False, False]  # palm, forearm's end
    assert not in_hand(points, truth, 1).any()  # a truth file without the hand's pose


def test_a_crop_keeping_half_the_object_and_a_wall_scores_so() -> None:
    surface = np.stack(np.meshgrid(np.linspace(0, 1, 50), np.linspace(0, 1, 50), [2.0]), -1).reshape(-1, 3)
    wall = surface + np.array([0.0, 0.0, 1.0])
    scene = np.concatenate([surface, wall])
    kept = np.concatenate([surface[surface[:, 0] < 0.5], wall[:500]])
    iou, precision, recall = crop_scores(scene, kept, surface)
    assert np.isclose(recall, 0.5, atol=0.02)
    assert np.isclose(precision, 1250 / 1750, atol=0.02)
    assert np.isclose(iou, 1250 / 3000, atol=0.02)
