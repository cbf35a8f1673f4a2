"""The ``oksm`` commands that read a recording: ``inspect``, ``rig`` and ``predict``."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from torch import nn

    from pipeline.oksm import OKSM
    from pipeline.recordings.prediction_input import RecordingInput
    from pipeline.refinement.refine import Refinement


def _inspect(args: argparse.Namespace) -> int:
    from pipeline.recordings.discovery import describe, match_cameras, order_cameras, probe_topics
    from pipeline.recordings.formats import Recording, RecordingError

    try:
        with Recording(args.recording) as recording:
            inventory = recording.inventory()
            found = match_cameras(probe_topics(recording))
            cameras = order_cameras(found, tuple(args.cameras or ()), str(args.recording))
    except RecordingError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    spans = [end - start for start, end in inventory.spans.values() if end > start]
    seconds = max(spans, default=0) / 1e9
    print(f"{args.recording}: {inventory.kind}, {seconds:.1f} s, {len(inventory.topics)} topics")
    width = max((len(t) for t in inventory.topics), default=5)
    print(f"  {'topic':<{width}}  {'type':<34} {'count':>6} {'Hz':>7}")
    for topic, (kind, count) in inventory.topics.items():
        start, end = inventory.spans.get(topic, (0, 0))
        rate = f"{(count - 1) / ((end - start) / 1e9):7.2f}" if count > 1 and end > start else "      -"
        print(f"  {topic:<{width}}  {kind:<34} {count:>6} {rate}")
    for topic, why in inventory.undecodable.items():
        print(f"  {topic}: not decoded ({why})")
    print(f"{len(cameras)} RGB-D camera(s) (colour | depth | info), camera 1 first:")
    print(describe(cameras) or "  none")
    return 0


def _rig(args: argparse.Namespace) -> int:
    from pipeline.groundtruth.rig_draft import draft_rig
    from pipeline.recordings.formats import RecordingError

    try:
        draft = draft_rig(args.recording, tuple(args.cameras or ()), args.frames)
    except RecordingError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    dictionary = draft.rig["dictionary"]
    print(f"{args.recording}: dictionary {dictionary} (most markers found in {draft.frames} frames)")
    for root, ids in draft.seen.items():
        print(f"  {root}: ids {dict(sorted(ids.items()))} (id: frames seen)")
    text = json.dumps(draft.rig, indent=2) + "\n"
    if args.out:
        args.out.write_text(text)
        print(f"{args.out}: name each marker's part and the base (the part that does not move)")
    else:
        print(text, end="")
    return 0


def recording_oksm(
    model: nn.Module,
    sample: RecordingInput,
    name: str,
    category: str,
    points: int,
    draws: int,
    mirror: bool,
    refinement: Refinement | None,
) -> OKSM:
    """The OKSM ``model`` predicts for a recording's ``sample`` (``recording_input``), seeing
    ``points`` a frame in ``draws`` subsets (each also mirrored with ``mirror``), then
    ``refinement`` when one is given. The front is estimated once, for the model's input and
    the refinement's object frame alike."""
    from pipeline.geometry.front import sequence_front_yaw
    from pipeline.networks.predict import predict
    from pipeline.networks.targets import object_frame

    yaw = sequence_front_yaw(sample.points, sample.camera_pose)  # what ``predict`` would estimate
    oksm = predict(
        model,
        sample.points[None],
        [name],
        [category],
        ["prediction"],
        points,
        camera_poses=sample.camera_pose[None],
        front_yaws=np.array([yaw]),
        draws=draws,
        mirror=mirror,
    )[0]
    if refinement is not None:
        cloud = np.asarray(sample.points, np.float64)
        oksm = refinement.apply(oksm, cloud, object_frame(sample.camera_pose, cloud, yaw))
    return oksm


def _predict(args: argparse.Namespace) -> int:
    from pipeline.evaluation.results import plot_oksm
    from pipeline.oksm import save_json
    from pipeline.recordings.formats import RecordingError
    from pipeline.recordings.ingest import IngestConfig
    from pipeline.recordings.prediction_input import recording_input
    from pipeline.refinement.refine import Refinement
    from pipeline.training.loop import load_checkpoint
    from pipeline.training.model_card import trained_points

    try:
        model, card = load_checkpoint(args.model)
    except (ValueError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    points = args.points or trained_points(card)
    try:
        sample = recording_input(
            args.recording, 12, 4 * points, config=IngestConfig(camera_order=args.cameras)
        )
    except RecordingError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    name = Path(args.recording).name.split(".")[0] or "recording"
    refinement = Refinement(args.snap_deg, args.turn_check, args.hinge_fit)
    oksm = recording_oksm(model, sample, name, args.category, points, args.draws, args.mirror, refinement)
    out = Path(args.out)
    save_json(oksm, out / f"{name}.oksm.json")
    plot_oksm(
        sample.points,
        sample.intrinsics,
        oksm,
        "predicted",
        f"{name}: predicted axes (camera 1), numbered by manipulation order",
        out / f"{name}.png",
    )
    print(f"{args.recording}: {sample.total_frames} stereo frames, {oksm.dof} joint(s) predicted")
    for number, joint in enumerate(oksm.joints, start=1):
        print(
            f"  {number} {joint.type.value:9s} direction {np.round(joint.direction, 3).tolist()} "
            f"through {np.round(joint.position, 3).tolist()} m"
        )
    print(f"OKSM: {out / f'{name}.oksm.json'}\npicture: {out / f'{name}.png'}")
    return 0


def add_camera_option(parser: argparse.ArgumentParser) -> None:
    """Which found cameras are camera 1 and camera 2 (``oksm inspect`` lists them)."""
    parser.add_argument(
        "--cameras",
        nargs=2,
        metavar=("FIRST", "SECOND"),
        help="the two cameras by root or colour topic, camera 1 (the output frame) first; default: by root",
    )


def add_recording_commands(
    commands: Any, add_draw_options: Callable[[argparse.ArgumentParser], None]
) -> None:
    """Register ``inspect``, ``rig`` and ``predict`` on the ``oksm`` subcommands."""
    predict = commands.add_parser(
        "predict", help="predict the OKSM of a recording (ROS 1 / ROS 2 bag, MCAP) with a model"
    )
    inspect = commands.add_parser(
        "inspect", help="a recording's topics, types, counts and rates, and the RGB-D cameras found in it"
    )
    inspect.add_argument("recording", type=Path, help="a .bag, a ROS 2 bag folder, or an .mcap file")
    add_camera_option(inspect)
    inspect.set_defaults(run=_inspect)
    rig = commands.add_parser(
        "rig", help="a starting rig.json from a recording: dictionary and marker ids found"
    )
    rig.add_argument("recording", type=Path, help="a .bag, a ROS 2 bag folder, or an .mcap file")
    rig.add_argument("--out", type=Path, help="write the rig.json here (default: print it)")
    rig.add_argument("--frames", type=int, default=20, help="colour images looked at per camera")
    add_camera_option(rig)
    rig.set_defaults(run=_rig)
    predict.add_argument("recording", type=Path, help="a .bag, a ROS 2 bag folder, or an .mcap file")
    predict.add_argument("--model", type=Path, default=Path("models/real/pokenet/model.pt"))
    predict.add_argument("--out", type=Path, default=Path(), help="folder for the JSON and the PNG")
    predict.add_argument(
        "--points", type=int, help="points per frame the model sees (default: as many as it was trained on)"
    )
    predict.add_argument("--category", default="unknown", help="written into the OKSM (not used to predict)")
    add_camera_option(predict)
    add_draw_options(predict)
    predict.set_defaults(run=_predict)
