"""Predictions over several point draws, and mirrored views: combined per slot, the axis sign
aligned first."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

from pipeline.networks.architectures import build_model
from pipeline.networks.augment import MIRROR, AugmentConfig, augment
from pipeline.networks.predict import combine_draws, predict, unmirror
from pipeline.networks.targets import make_batch
from tests.networks.helpers import T, moving_rows, random_prediction


def test_draws_that_flip_an_axis_are_turned_back_before_they_are_averaged() -> None:
    first = random_prediction(2)
    flipped = replace(first, directions=-first.directions, states=-first.states)
    combined = combine_draws([first, flipped])
    assert torch.allclose(combined.directions, first.directions)  # a plain mean would be zero
    assert torch.allclose(combined.states, first.states)
    assert torch.allclose(combined.positions, first.positions)
    assert combine_draws([first]) is first


def test_class_heads_are_averaged_as_probabilities() -> None:
    sure = replace(random_prediction(1), dof_logits=torch.tensor([[8.0, 0.0, 0.0]]))
    unsure = replace(sure, dof_logits=torch.tensor([[0.0, 1.0, 0.0]]))
    assert combine_draws([sure, unsure, unsure]).dof_logits.argmax(-1).item() == 0
    assert combine_draws([unsure, unsure]).dof_logits.argmax(-1).item() == 1


def _predict(model: torch.nn.Module, points: np.ndarray, count: int, draws: int) -> list[np.ndarray]:
    oksms = predict(model, points, ["a", "b"], ["box"] * 2, ["procedural"] * 2, count, draws=draws)
    return [np.concatenate([np.r_[j.direction, j.position] for j in o.joints]) for o in oksms]


def test_more_draws_see_other_points_deterministically() -> None:
    torch.manual_seed(0)
    model = build_model("pokenet", T)
    points = moving_rows(2)["points"].numpy()  # type: ignore[union-attr]
    one, again = _predict(model, points, 16, 1), _predict(model, points, 16, 1)
    four, four_again = _predict(model, points, 16, 4), _predict(model, points, 16, 4)
    assert all(np.array_equal(a, b) for a, b in zip(one, again, strict=True))
    assert all(np.array_equal(a, b) for a, b in zip(four, four_again, strict=True))
    assert any(a.shape != b.shape or not np.allclose(a, b) for a, b in zip(one, four, strict=True))
    every = points.shape[2]  # a draw of every point is the same each time: one is enough
    whole = zip(_predict(model, points, every, 1), _predict(model, points, every, 4), strict=True)
    assert all(np.allclose(a, b) for a, b in whole)
    with pytest.raises(ValueError, match="draws must be at least 1"):
        _predict(model, points, 16, 0)


def test_a_model_with_dense_cues_is_shown_every_point_of_each_frame() -> None:
    points = np.asarray(moving_rows(2)["points"])
    torch.manual_seed(0)
    dense = build_model("pokenet", T, dense_cues=True)
    plain = build_model("pokenet", T)
    plain.load_state_dict(
        dense.state_dict()
    )  # the same weights: only what the cues are measured against differs
    subset = _predict(dense, points, 16, 1)
    assert any(not np.allclose(a, b) for a, b in zip(subset, _predict(plain, points, 16, 1), strict=True))
    every = points.shape[2]  # shown every point, the points are their own whole frames
    whole = zip(_predict(dense, points, every, 1), _predict(plain, points, every, 1), strict=True)
    assert all(np.allclose(a, b) for a, b in whole)


def test_a_prediction_on_the_mirrored_sample_turns_back_to_the_sample() -> None:
    batch = make_batch(moving_rows(4))  # revolute and prismatic slots, one or two joints
    mirror_only = AugmentConfig(jitter=0.0, dropout=0.0, rotate_deg=0.0, mirror=1.0)
    mirrored = augment(batch, mirror_only, torch.Generator().manual_seed(0))
    assert torch.allclose(mirrored.points, batch.points * MIRROR)  # the mirror training sees
    perfect = replace(  # what a perfect model says of the mirrored sample, a screw included
        random_prediction(4),
        type_logits=torch.nn.functional.one_hot(mirrored.types, 2).float() * 10,
        directions=mirrored.directions,
        positions=mirrored.positions,
        states=mirrored.states,
        moments=torch.linalg.cross(mirrored.positions, mirrored.directions, dim=-1),
        rotations=mirrored.states,
    )
    back = unmirror(perfect)
    present = batch.mask > 0
    assert torch.allclose(back.directions[present], batch.directions[present], atol=1e-6)
    assert torch.allclose(back.positions[present], batch.positions[present], atol=1e-6)
    assert torch.allclose(back.states[present], batch.states[present], atol=1e-6)
    revolute = present & (batch.types == 0)
    assert revolute.any() and (present & (batch.types == 1)).any()
    assert not torch.allclose(mirrored.states[revolute], batch.states[revolute])  # turned back, not kept
    moments = torch.linalg.cross(batch.positions, batch.directions, dim=-1)
    assert back.moments is not None and torch.allclose(back.moments[present], moments[present], atol=1e-6)
    assert back.rotations is not None and torch.allclose(
        back.rotations[revolute], batch.states[revolute], atol=1e-6
    )


def test_mirrored_views_are_combined_deterministically() -> None:
    torch.manual_seed(0)
    model = build_model("pokenet", T)
    points = moving_rows(2)["points"].numpy()  # type: ignore[union-attr]

    def directions(mirror: bool) -> list[np.ndarray]:
        oksms = predict(
            model, points, ["a", "b"], ["box"] * 2, ["procedural"] * 2, 16, draws=2, mirror=mirror
        )
        return [np.concatenate([j.direction for j in o.joints]) for o in oksms]

    plain, mirrored, again = directions(False), directions(True), directions(True)
    assert all(np.array_equal(a, b) for a, b in zip(mirrored, again, strict=True))
    assert any(a.shape != b.shape or not np.allclose(a, b) for a, b in zip(plain, mirrored, strict=True))
