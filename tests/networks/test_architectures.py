"""Pokenet and its baselines: shapes, masking, the loss's invariances, overfitting, checkpoints."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation
from torch import nn

from pipeline.geometry import make_transform
from pipeline.networks.architectures import (
    Prediction,
    build_model,
    shrink_small_components,
    with_motion,
)
from pipeline.networks.augment import AugmentConfig, augment
from pipeline.networks.losses import LossWeights, loss_terms, total_loss
from pipeline.networks.nearest import MOTION_CUES
from pipeline.networks.predict import to_oksms
from pipeline.networks.targets import SLOTS, make_batch, object_frame, take_points, with_nearest
from pipeline.training.loop import load_checkpoint, save_checkpoint
from pipeline.training.model_card import DEFAULT_POINTS, trained_points
from tests.networks.helpers import N, T, moving_rows, random_prediction


def test_the_motion_channels_are_offsets_from_the_nearest_points_of_frame_0_and_the_frame_before() -> None:
    points = torch.as_tensor(moving_rows(3)["points"])  # type: ignore[arg-type]
    channels = with_motion(points, MOTION_CUES).numpy()
    clouds = points.numpy()
    assert channels.shape == (*clouds.shape[:3], 9)
    for b in range(len(clouds)):
        for t in range(T):
            for reference, columns in ((clouds[b, 0], slice(3, 6)), (clouds[b, max(t - 1, 0)], slice(6, 9))):
                _, nearest = cKDTree(reference).query(clouds[b, t])
                expected = clouds[b, t] - reference[nearest]
                np.testing.assert_allclose(channels[b, t, :, columns], expected, atol=1e-6)
    np.testing.assert_array_equal(channels[..., :3], clouds)
    assert np.abs(channels[:, 1:, :, 3:6]).max() > 0.01  # the panels move: not all zeros


def test_the_motion_cues_are_measured_against_every_point_of_a_frame() -> None:
    rows = moving_rows(3)
    batch = make_batch(with_nearest(MOTION_CUES)(rows))  # as a training stream decodes its rows
    subset = take_points(batch, 16, torch.Generator().manual_seed(0))
    assert subset.anchors is not None and subset.anchors.shape == (3, T, 16, 2, 3)
    dense = with_motion(subset.points, MOTION_CUES, anchors=subset.anchors)
    torch.testing.assert_close(dense, with_motion(subset.points, MOTION_CUES, reference=batch.points))
    clouds, seen, found = batch.points.numpy(), subset.points.numpy(), dense.numpy()
    for b in range(len(clouds)):
        for t in range(T):
            for reference, columns in ((clouds[b, 0], slice(3, 6)), (clouds[b, max(t - 1, 0)], slice(6, 9))):
                _, nearest = cKDTree(reference).query(seen[b, t])
                np.testing.assert_allclose(
                    found[b, t, :, columns], seen[b, t] - reference[nearest], atol=1e-6
                )
    # The base's points are the same in every frame: against the whole of frame 0 they have not
    # moved at all, against the 16 points drawn of it they seem to.
    base = clouds[:, 0, None, : N // 2]  # (B, 1, 32, 3)
    still = (np.abs(seen[:, :, :, None] - base[:, :, None]).sum(-1) < 1e-7).any(-1)  # (B, T, 16)
    sparse = with_motion(subset.points, ("first",)).numpy()
    assert still[:, 1:].sum() > 20
    assert np.abs(found[..., 3:6][still]).max() < 1e-6
    assert np.linalg.norm(sparse[..., 3:][still], axis=-1).mean() > 0.02
    with pytest.raises(ValueError, match="anchors for 2 cues"):
        with_motion(subset.points, ("first",), anchors=subset.anchors)


def test_each_motion_cue_can_be_left_out() -> None:
    points = torch.as_tensor(moving_rows(2)["points"])  # type: ignore[arg-type]
    both = with_motion(points, MOTION_CUES)
    torch.testing.assert_close(with_motion(points, ("first",)), both[..., :6], rtol=0, atol=0)
    before = with_motion(points, ("before",))
    torch.testing.assert_close(before, torch.cat([both[..., :3], both[..., 6:]], dim=-1), rtol=0, atol=0)
    assert with_motion(points, ()).shape[-1] == 3
    for kind in ("pokenet", "gru", "screwnet"):
        assert build_model(kind, T, ("before",))(points).directions.shape == (len(points), SLOTS, 3)
    with pytest.raises(ValueError, match="motion cues"):
        with_motion(points, ("first", "first"))
    with pytest.raises(ValueError, match="motion cues"):
        build_model("pokenet", T, ("velocity",))


@pytest.mark.parametrize("kind", ["pokenet", "gru", "screwnet"])
def test_every_head_has_its_shape(kind: str) -> None:
    batch = make_batch(moving_rows(4))
    prediction = build_model(kind, T)(batch.points)
    assert prediction.dof_logits.shape == (4, SLOTS)
    assert prediction.type_logits.shape == (4, SLOTS, 2)
    assert prediction.directions.shape == prediction.positions.shape == (4, SLOTS, 3)
    assert prediction.states.shape == (4, SLOTS, T)
    assert prediction.onsets.shape == (4, SLOTS)
    assert torch.isfinite(total_loss(loss_terms(prediction, batch), LossWeights()))


def test_targets_are_normalised_and_masked() -> None:
    rows = moving_rows(2)
    batch = make_batch(rows)
    assert batch.mask.tolist() == [[1, 0, 0], [1, 1, 0]]
    assert batch.dof.tolist() == [0, 1]
    assert torch.allclose(batch.points[:, 0].mean(dim=1), torch.zeros(2, 3), atol=1e-5)
    assert torch.allclose(batch.points[:, 0].norm(dim=-1).amax(dim=1), torch.ones(2))
    first = rows["oksm"][0]["joints"][0]  # type: ignore[index]
    turned = batch.rotation[0] @ torch.tensor(first["position"], dtype=torch.float32)  # no pose: -y up
    expected = (turned - batch.center[0]) / batch.scale[0]
    assert torch.allclose(batch.positions[0, 0], expected, atol=1e-5)
    assert torch.allclose(batch.rotation[0] @ torch.tensor([0.0, -1.0, 0.0]), torch.tensor([0.0, 0.0, 1.0]))


def test_absent_joints_do_not_count() -> None:
    batch = make_batch(moving_rows(2))
    prediction = random_prediction(2)
    before = loss_terms(prediction, batch)
    changed = replace(prediction, directions=prediction.directions.clone(), states=prediction.states.clone())
    changed.directions[0, 1:] = 100.0  # sample 0 has one joint: slots 2 and 3 are absent
    changed.states[0, 1:] = -50.0
    after = loss_terms(changed, batch)
    for name in ("direction", "position", "state", "unit", "order", "type"):
        assert torch.isclose(before[name], after[name]), name


def test_the_direction_term_ignores_the_axis_sign_and_the_states_follow_it() -> None:
    batch = make_batch(moving_rows(3))
    truth = {"directions": batch.directions.clone(), "states": batch.states.clone()}
    prediction = replace(random_prediction(3), **truth)
    flipped = replace(prediction, directions=-prediction.directions, states=-prediction.states)
    for name in ("direction", "state", "position"):
        assert torch.isclose(loss_terms(prediction, batch)[name], loss_terms(flipped, batch)[name]), name
    assert float(loss_terms(flipped, batch)["direction"]) < 2e-3  # radians (acos clamped below 1)
    assert float(loss_terms(replace(flipped, states=prediction.states), batch)["state"]) > 0.01


def test_the_direction_term_also_reads_the_raw_output_under_the_shrink() -> None:
    """The shrink flattens small components away, so an output off the axis by a little looks
    exact through the shrunk direction alone: the term on the raw output still sees it."""
    batch = make_batch(moving_rows(3))
    exact = replace(random_prediction(3), directions=batch.directions.clone())
    assert float(loss_terms(exact, batch)["direction"]) < 2e-3
    noise = torch.randn(batch.directions.shape, generator=torch.Generator().manual_seed(0))
    off = replace(exact, raw_directions=batch.directions + 0.1 * noise)
    assert float(loss_terms(off, batch)["direction"]) > 0.02
    for kind in ("pokenet", "gru"):
        prediction = build_model(kind, T, direction_shrink=0.3)(batch.points)
        assert prediction.raw_directions is not None
        shrunk = shrink_small_components(prediction.raw_directions, 0.3)
        torch.testing.assert_close(shrunk, prediction.directions)
    assert build_model("screwnet", T)(batch.points).raw_directions is None


def test_augmentation_turns_the_labels_with_the_points() -> None:
    batch = make_batch(moving_rows(2))
    turned = augment(
        batch, AugmentConfig(jitter=0.0, dropout=0.0, rotate_deg=40.0), torch.Generator().manual_seed(3)
    )
    # The axis of joint 1 is the same line in the points' frame: a point on it stays on it.
    before = batch.points[0, 0, 0] - batch.positions[0, 0]
    after = turned.points[0, 0, 0] - turned.positions[0, 0]
    assert torch.isclose(before.norm(), after.norm(), atol=1e-5)
    assert torch.isclose(
        (before * batch.directions[0, 0]).sum(), (after * turned.directions[0, 0]).sum(), atol=1e-5
    )
    assert not torch.allclose(turned.points, batch.points)
    # The whole frames' nearest points, which the motion cues are measured against, turn with the
    # points seen and follow them where the dropout copies some.
    subset = take_points(
        make_batch(with_nearest(MOTION_CUES)(moving_rows(2))), 16, torch.Generator().manual_seed(0)
    )
    config = AugmentConfig(jitter=0.0, dropout=0.5, rotate_deg=40.0, mirror=0.5)
    moved = augment(subset, config, torch.Generator().manual_seed(3))
    assert moved.anchors is not None and subset.anchors is not None
    cues = (
        with_motion(subset.points, MOTION_CUES, anchors=subset.anchors)[..., 3:]
        .reshape(2, T, 16, 2, 3)
        .norm(dim=-1)
    )
    turned = (
        with_motion(moved.points, MOTION_CUES, anchors=moved.anchors)[..., 3:]
        .reshape(2, T, 16, 2, 3)
        .norm(dim=-1)
    )
    assert not torch.allclose(moved.points, subset.points)
    assert torch.isin(turned.round(decimals=4), cues.round(decimals=4)).all()  # each a point's own


def _moved(
    point: torch.Tensor, direction: torch.Tensor, position: torch.Tensor, state: float, revolute: bool
) -> torch.Tensor:
    """``point`` moved by a joint's state: turned about the axis line, or slid along it."""
    if not revolute:
        return point + state * direction
    turn = torch.as_tensor(
        Rotation.from_rotvec(state * direction.double().numpy()).as_matrix(), dtype=point.dtype
    )
    return turn @ (point - position) + position


def test_the_mirror_image_keeps_the_motion_true_to_its_labels() -> None:
    batch = make_batch(moving_rows(4))
    # Frame t's first point: frame 0's first point moved by joint 1 as the labels say.
    for b in range(4):
        revolute = bool(batch.types[b, 0] == 0)
        for t in range(T):
            batch.points[b, t, 0] = _moved(
                batch.points[b, 0, 0],
                batch.directions[b, 0],
                batch.positions[b, 0],
                float(batch.states[b, 0, t]),
                revolute,
            )
    mirrored = augment(
        batch,
        AugmentConfig(jitter=0.0, dropout=0.0, rotate_deg=20.0, mirror=1.0),
        torch.Generator().manual_seed(1),
    )
    assert torch.allclose(mirrored.points[..., 0, 2], batch.points[..., 0, 2], atol=1e-5)  # up stays up
    for b in range(4):
        revolute = bool(batch.types[b, 0] == 0)
        for t in range(T):
            expected = _moved(
                mirrored.points[b, 0, 0],
                mirrored.directions[b, 0],
                mirrored.positions[b, 0],
                float(mirrored.states[b, 0, t]),
                revolute,
            )
            assert torch.allclose(mirrored.points[b, t, 0], expected, atol=1e-4), (b, t)
    # Without negating the revolute states the mirrored motion would turn the wrong way.
    turning = [b for b in range(4) if batch.types[b, 0] == 0 and batch.states[b, 0].abs().max() > 0.1]
    assert turning and torch.allclose(mirrored.states[turning, 0], -batch.states[turning, 0])


@pytest.mark.parametrize("kind", ["pokenet", "screwnet"])
def test_overfitting_eight_samples_drives_the_loss_near_zero(kind: str) -> None:
    torch.manual_seed(0)
    batch = make_batch(moving_rows(8))
    model = build_model(kind, T)
    optimiser = torch.optim.AdamW(model.parameters(), lr=2e-3)
    first = None
    for _ in range(250):
        loss = total_loss(loss_terms(model(batch.points), batch), LossWeights())
        first = float(loss.detach()) if first is None else first
        optimiser.zero_grad()
        loss.backward()  # type: ignore[no-untyped-call]
        optimiser.step()
    last = float(loss.detach())
    assert last < 0.05 * first and last < 0.3, (first, last)


@pytest.mark.parametrize("kind, cues", [("pokenet", ("first", "before")), ("screwnet", ("first",))])
def test_a_checkpoint_round_trips(tmp_path: Path, kind: str, cues: tuple[str, ...]) -> None:
    model = build_model(kind, T, cues, direction_shrink=0.1, encoder=(32, 48)).eval()
    batch = make_batch(moving_rows(2))
    save_checkpoint(model, kind, T, tmp_path / "m" / "model.pt", {"model": kind, "params": {"points": 64}})
    loaded, card = load_checkpoint(tmp_path / "m" / "model.pt")
    assert card == {"model": kind, "params": {"points": 64}}
    assert trained_points(card) == 64  # what plan, evaluate and the CLI feed it
    assert trained_points({"model": kind}) == DEFAULT_POINTS  # a card without its params
    assert loaded.cues == cues  # rebuilt with the motion channels it was trained on
    assert loaded.encoder.widths == (32, 48)  # and its per-point MLP's widths
    if kind != "screwnet":  # and with its direction shrink
        assert float(loaded.direction_shrink) == pytest.approx(0.1)
    with torch.no_grad():
        a, b = model(batch.points), loaded(batch.points.to(next(loaded.parameters()).device))
    assert torch.allclose(a.directions, b.directions.cpu())
    (tmp_path / "broken.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match=r"broken\.pt: not a readable checkpoint"):
        load_checkpoint(tmp_path / "broken.pt")


def test_the_encoder_widths_shape_the_per_point_mlp(tmp_path: Path) -> None:
    narrow = build_model("screwnet", T, ("first",), encoder=(16, 24, 40))
    linears = [layer for layer in narrow.encoder.mlp if isinstance(layer, nn.Linear)]
    assert [(layer.in_features, layer.out_features) for layer in linears] == [(6, 16), (16, 24), (24, 40)]
    assert narrow.lstm.input_size == 40 and narrow.encoder.norm.normalized_shape == (40,)
    with pytest.raises(ValueError, match="encoder widths"):
        build_model("pokenet", T, encoder=(64, 0))
    wide = build_model("pokenet", T, ("first",), encoder=(64, 128, 256)).eval()
    loaded, _ = load_checkpoint(_saved(wide, tmp_path / "wide.pt"))
    assert loaded.encoder.widths == (64, 128, 256)


class _Payload:
    """An object a pickle would rebuild by running code."""

    def __reduce__(self) -> tuple[object, tuple[str]]:
        return (print, ("code ran",))


def test_a_checkpoint_is_read_as_weights_only_and_whole(tmp_path: Path) -> None:
    model = build_model("pokenet", T, ("first",)).eval()
    saved = torch.load(_saved(model, tmp_path / "new.pt"), weights_only=True)
    torch.save({**saved, "card": {"note": _Payload()}}, tmp_path / "code.pt")
    with pytest.raises(ValueError, match=r"code\.pt: not a readable checkpoint"):
        load_checkpoint(tmp_path / "code.pt")  # weights only: the payload is refused, not run
    torch.save({k: v for k, v in saved.items() if k != "encoder"}, tmp_path / "old.pt")
    with pytest.raises(ValueError, match=r"old\.pt: not a checkpoint of this version \(no encoder\)"):
        load_checkpoint(tmp_path / "old.pt")
    saved["state_dict"]["direction.weight"] = torch.zeros(5, 5)  # weights of another shape
    torch.save(saved, tmp_path / "other.pt")
    with pytest.raises(ValueError, match=r"other\.pt: the weights do not fit a pokenet model"):
        load_checkpoint(tmp_path / "other.pt")


def _dropouts(model: torch.nn.Module) -> set[float]:
    rates = {float(m.p) for m in model.modules() if isinstance(m, nn.Dropout)}
    return rates | {float(m.dropout) for m in model.modules() if isinstance(m, nn.GRU)}


def test_the_dropout_is_a_param_the_checkpoint_keeps(tmp_path: Path) -> None:
    points = make_batch(moving_rows(2)).points
    for kind in ("pokenet", "gru"):
        model = build_model(kind, T, ("first",)).train()
        assert _dropouts(model) == {0.0}  # the default: none, so training sees the network it keeps
        with torch.no_grad():
            assert torch.equal(model(points).directions, model(points).directions)
    model = build_model("pokenet", T, ("first",), dropout=0.25)
    assert _dropouts(model) == {0.25}
    with torch.no_grad():
        assert not torch.equal(model.train()(points).directions, model(points).directions)
    _saved(model.eval(), tmp_path / "new.pt")
    assert _dropouts(load_checkpoint(tmp_path / "new.pt")[0]) == {0.25}


def _saved(model: torch.nn.Module, path: Path) -> Path:
    save_checkpoint(model, "pokenet", T, path, {})
    return path


def _angle_deg(a: torch.Tensor, b: torch.Tensor) -> float:
    cosine = (a @ b) / (a.norm() * b.norm())
    return float(torch.rad2deg(torch.acos(cosine.abs().clamp(max=1.0))))


def test_the_direction_shrink_snaps_near_axes_and_keeps_hedges() -> None:
    vertical = torch.tensor([0.0, 0.0, 1.0])
    scattered = torch.tensor([0.02, -0.015, 1.0])  # 1.4° off the vertical
    snapped = shrink_small_components(scattered, 0.05)
    assert _angle_deg(scattered, vertical) > 1.0 and _angle_deg(snapped, vertical) < 0.1
    # Scale-free: a longer output snaps alike.
    assert _angle_deg(shrink_small_components(3 * scattered, 0.05), snapped) < 1e-3
    # A direction between two axes (a hedge) stays between them; tau = 0 changes nothing.
    between = torch.tensor([0.6, 0.8, 0.0])
    assert _angle_deg(shrink_small_components(between, 0.05), between) < 1.5
    assert torch.equal(shrink_small_components(scattered, 0.0), scattered)
    # Still reachable: a small component keeps a gradient, and the model keeps its tau.
    component = scattered.clone().requires_grad_()
    shrink_small_components(component, 0.05)[0].backward()  # type: ignore[no-untyped-call]
    assert component.grad is not None and float(component.grad[0]) > 0.0
    model = build_model("gru", T, ("first",), direction_shrink=0.1)
    assert float(model.state_dict()["direction_shrink"]) == pytest.approx(0.1)
    with pytest.raises(ValueError, match="direction_shrink must be >= 0"):
        build_model("pokenet", T, direction_shrink=-1.0)


def test_predictions_become_valid_oksms_in_metres() -> None:
    batch = make_batch(moving_rows(2))
    prediction = replace(
        random_prediction(2),
        dof_logits=torch.tensor([[5.0, 0, 0], [0, 5.0, 0]]),
        onsets=torch.tensor([[0.1, 0.2, 0.3], [0.9, 0.1, 0.5]]),
        positions=batch.positions.clone(),
    )
    oksms = to_oksms(prediction, batch, ["a", "b"], ["box", "box"], ["procedural"] * 2)
    assert [o.dof for o in oksms] == [1, 2]
    true = make_batch(moving_rows(2))
    expected = true.rotation[1].T @ (true.center[1] + true.scale[1] * true.positions[1, 0])
    assert np.allclose(
        oksms[1].joints[1].position, expected.double().numpy(), atol=1e-5
    )  # slot 1 moved second
    assert all(abs(np.linalg.norm(j.direction) - 1) < 1e-9 for o in oksms for j in o.joints)


def test_the_object_frame_maps_labels_and_predictions_back() -> None:
    """With a tilted camera (pose from a world whose z is up), the batch's inputs are in a
    frame whose z is up, and a prediction equal to the targets maps back to the true OKSMs
    in the camera frame."""
    rows = moving_rows(3)
    tilt = Rotation.from_euler("xyz", [-110, 5, 30], degrees=True).as_matrix()  # camera looking down
    rows["camera_pose"] = np.stack([make_transform(tilt, [0.0, 0.0, 1.0])] * 3)
    batch = make_batch(rows)
    for frame in batch.rotation.double().numpy():
        assert np.allclose(frame[2], tilt.T @ np.array([0.0, 0.0, 1.0]), atol=1e-6)  # z: world up
        assert np.allclose(frame @ frame.T, np.eye(3), atol=1e-6)
    prediction = Prediction(
        dof_logits=torch.nn.functional.one_hot(batch.dof, SLOTS).float() * 10,
        type_logits=torch.nn.functional.one_hot(batch.types, 2).float() * 10,
        directions=batch.directions,
        positions=batch.positions,
        states=batch.states,
        onsets=batch.onsets + torch.arange(SLOTS) * 1e-3,
    )
    back = to_oksms(prediction, batch, ["obj"] * 3, ["box"] * 3, ["prediction"] * 3)
    for oksm, truth in zip(back, rows["oksm"], strict=True):  # type: ignore[call-overload]
        for joint, true in zip(oksm.joints, truth["joints"], strict=True):
            assert np.allclose(joint.direction, true["direction"], atol=1e-5)
            assert np.allclose(joint.position, true["position"], atol=1e-4)


def test_stored_fronts_give_the_object_frame_and_the_labels_follow_it() -> None:
    rows = moving_rows(3)
    tilt = Rotation.from_euler("xyz", [-110, 5, 30], degrees=True).as_matrix()
    rows["camera_pose"] = np.stack([make_transform(tilt, [0.0, 0.0, 1.0])] * 3)
    rows["front_yaw"] = np.array([0.4, float("nan"), -2.0])  # NaN: a front the clouds do not tell
    batch, again = make_batch(rows), make_batch(rows)  # the second from the memoised frames
    for b, yaw in enumerate([0.4, 0.0, -2.0]):
        expected = object_frame(rows["camera_pose"][b], np.empty((0, 0, 3)), yaw)
        assert np.allclose(batch.rotation[b].double().numpy(), expected, atol=1e-6)
    for name, value in vars(batch).items():
        assert value is None or torch.equal(value, vars(again)[name]), name
    for b, oksm in enumerate(rows["oksm"]):  # type: ignore[arg-type]
        joints = oksm["joints"]
        for k, joint in enumerate(joints):
            states = torch.tensor(joint["states"], dtype=torch.float32)
            prismatic = joint["type"] == "prismatic"
            assert torch.allclose(batch.states[b, k], states / batch.scale[b] if prismatic else states)
            turned = batch.rotation[b].double() @ torch.tensor(joint["direction"], dtype=torch.float64)
            assert torch.allclose(batch.directions[b, k], turned.float(), atol=1e-6)
        assert batch.directions[b, len(joints) :].tolist() == [[0.0, 0.0, 1.0]] * (SLOTS - len(joints))
        assert not batch.positions[b, len(joints) :].any() and not batch.states[b, len(joints) :].any()


def test_a_point_subset_is_distinct_points_of_each_frame_drawn_from_the_seed() -> None:
    batch = make_batch(moving_rows(2))
    B, _, N, _ = batch.points.shape
    numbered = torch.arange(B * T * N, dtype=torch.float32).reshape(B, T, N, 1).expand(B, T, N, 3)
    batch = replace(batch, points=numbered.contiguous())  # each point's value is its own number
    first = take_points(batch, 20, torch.Generator().manual_seed(3))
    second = take_points(batch, 20, torch.Generator().manual_seed(3))
    other = take_points(batch, 20, torch.Generator().manual_seed(4))
    assert first.points.shape == (B, T, 20, 3) and torch.equal(first.points, second.points)
    assert not torch.equal(first.points, other.points)
    taken = first.points[..., 0].long() - torch.arange(B * T).reshape(B, T, 1) * N  # index within its frame
    assert taken.min() >= 0 and taken.max() < N  # every point from its own frame
    assert all(len(set(row.tolist())) == 20 for row in taken.reshape(-1, 20))  # none twice
    assert take_points(batch, 10_000, torch.Generator()) is batch  # asking for more keeps them all
