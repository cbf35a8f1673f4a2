"""The ``oksm`` command: what users run by hand on fits, OKSM files, schemas and shards."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.evaluation.evaluate_params import EvaluateParams
from pipeline.fitting.fit_params import FitTracksParams
from pipeline.kernels import pin_cpu_kernels
from pipeline.params import default_of


def _fit(args: argparse.Namespace) -> int:
    from pipeline.fitting import FitConfig, fit_track
    from pipeline.fitting.tracks import read_track

    config = FitConfig(sigma_position=args.sigma_position, min_revolute_sweep_deg=args.min_sweep)
    for path in args.tracks:
        track = read_track(path)
        fit = fit_track(track, config)
        best = fit.best
        scores = ", ".join(f"{name} {score:.1f}" for name, score in fit.scores.items())
        print(f"{path}: {fit.model} (BIC: {scores}; rms {best.rms * 1000:.1f} mm)")
        if best.direction is not None and best.position is not None:
            unit = "deg" if best.model == "revolute" else "m"
            span = np.degrees(np.ptp(best.states)) if unit == "deg" else np.ptp(best.states)
            print(
                f"  axis direction {np.round(best.direction, 4).tolist()} through "
                f"{np.round(best.position, 4).tolist()}; range {span:.3f} {unit}"
            )
    return 0


def _validate(args: argparse.Namespace) -> int:
    from pipeline.oksm import OKSMValidationError, load_json

    failures = 0
    for path in args.files:
        try:
            oksm = load_json(path)
            print(f"{path}: ok ({oksm.category}, {oksm.dof} joints, {oksm.frames} frames)")
        except OKSMValidationError as error:
            print(error, file=sys.stderr)
            failures += 1
    return 1 if failures else 0


def _schema(args: argparse.Namespace) -> int:
    from pipeline.shards import load_schema

    schema = load_schema(args.table)
    print(f"{schema.name} v{schema.version}: {schema.description}")
    for spec in schema.fields:
        kind = spec["type"] if isinstance(spec["type"], str) else json.dumps(spec["type"])[:60]
        print(f"  {spec['name']:20s} {kind:30s} {spec.get('unit') or '':8s} {spec.get('description', '')}")
    return 0


def _shards(args: argparse.Namespace) -> int:
    from pipeline.shards import ShardError, open_dataset

    try:
        dataset = open_dataset(args.root)
    except (ShardError, FileNotFoundError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    info = dataset.info
    assert info is not None
    print(f"{args.root}: table {info.table} v{info.schema_version}, dimensions {info.dimensions}")
    for name, split in info.splits.items():
        print(
            f"  {name:6s} {split.samples:7d} samples in {len(split.shards)} shard(s), "
            f"{split.bytes / 1e6:.1f} MB; per category {split.per_category}"
        )
    print(f"  every shard checked against schemas/{info.table}.v{info.schema_version}.json")
    if args.verify:
        from pipeline.shards.reader import verify_shard

        damaged = 0
        for path in dataset.files:
            try:
                verify_shard(path)
            except ShardError as error:
                print(f"error: {error}", file=sys.stderr)
                damaged += 1
        print(f"  every page of {len(dataset.files)} shard(s) read, checksums verified: {damaged} damaged")
        return 1 if damaged else 0
    return 0


def _render(args: argparse.Namespace) -> int:
    import tempfile

    from pipeline.oksm import oksm_from_dict, save_json
    from pipeline.sim import partnet
    from pipeline.sim.procedural import CATEGORIES
    from pipeline.sim.render import make_renderer, resolve_backend
    from pipeline.sim.sample import SampleSettings, SampleTask, render_sample
    from pipeline.sim.sample_pictures import plot_sample
    from pipeline.sim.sim_error import SimError

    if args.object in CATEGORIES:
        task = SampleTask(f"{args.object}-{args.seed}", args.object, "procedural", args.seed, "train")
    elif (Path(args.object) / "mobility.urdf").is_file():
        folder = Path(args.object)
        task = SampleTask(
            f"partnet-{folder.name}", partnet.category_of(folder), "partnet", args.seed, "train", str(folder)
        )
    else:
        known = ", ".join(CATEGORIES)
        print(
            f"error: {args.object!r} is neither a category ({known}) nor a folder with mobility.urdf",
            file=sys.stderr,
        )
        return 2
    renderer = make_renderer(resolve_backend(args.backend))
    try:
        with tempfile.TemporaryDirectory() as workdir:
            sample = render_sample(task, SampleSettings(), renderer, Path(workdir))
    except SimError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    finally:
        renderer.unload()
    oksm = oksm_from_dict(sample.row["oksm"])
    print(f"{task.sample_id}: {oksm.category}, {oksm.dof} joint(s) with {renderer.name}")
    for number, joint in enumerate(oksm.joints, start=1):
        span = np.degrees(joint.limits[1]) if joint.type.value == "revolute" else 100 * joint.limits[1]
        unit = "deg" if joint.type.value == "revolute" else "cm"
        print(
            f"  {number} {joint.type.value:9s} {joint.link:16s} "
            f"direction {np.round(joint.direction, 3).tolist()} opened {span:.1f} {unit}"
        )
    plot_sample(sample.row, args.picture)
    print(f"picture: {args.picture}")
    if args.oksm:
        save_json(oksm, args.oksm)
        print(f"labels: {args.oksm}")
    return 0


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


def _predict(args: argparse.Namespace) -> int:
    from pipeline.evaluation.results import plot_oksm
    from pipeline.networks.predict import predict
    from pipeline.oksm import save_json
    from pipeline.recordings.formats import RecordingError
    from pipeline.recordings.ingest import IngestConfig
    from pipeline.recordings.prediction_input import recording_input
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
    oksm = predict(
        model,
        sample.points[None],
        [name],
        [args.category],
        ["prediction"],
        points,
        camera_poses=sample.camera_pose[None],
        draws=args.draws,
        mirror=args.mirror,
    )[0]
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


def _evaluate(args: argparse.Namespace) -> int:
    from pipeline.evaluation.results import paired_table, results_table
    from pipeline.evaluation.test_sets import (
        REFERENCES,
        Evaluated,
        TestSet,
        by_sample,
        evaluate,
        load_predictor,
    )
    from pipeline.scoring import paired_summary, summarize, write_metrics
    from pipeline.shards import ShardError
    from pipeline.shards.info import DatasetInfo

    try:
        info = DatasetInfo.read(args.data)
    except (ShardError, FileNotFoundError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    if info.table != "sequence" or args.split not in info.splits:
        found = f"table {info.table!r}, splits {', '.join(info.splits) or 'none'}"
        needed = f"a sequence table with a {args.split} split"
        print(f"error: {args.data}: needs {needed} ({found})", file=sys.stderr)
        return 1
    source = args.source
    test_set = TestSet(
        args.split, str(args.data), args.split, (lambda r: r["source"] == source) if source else None
    )
    named = [spec.rpartition("=")[::2] for spec in args.models]
    names = [
        name or (path if path in REFERENCES else Path(path).parent.name or Path(path).stem)
        for name, path in named
    ]
    if len(set(names)) < len(names):
        print(f"error: models named alike ({', '.join(names)}); name them: NAME=PATH", file=sys.stderr)
        return 2
    metrics: dict[str, dict[str, Any]] = {}
    evaluated: dict[str, list[Evaluated]] = {}
    for name, (_, path) in zip(names, named, strict=True):
        try:
            predictor, points = load_predictor(path, args.points)
        except (ValueError, FileNotFoundError) as error:
            print(f"error: {error}", file=sys.stderr)
            return 2
        results = evaluate(predictor, test_set, points, draws=args.draws, seed=args.seed, mirror=args.mirror)
        metrics[name] = {args.split: summarize(r.comparison for r in results)}
        evaluated[name] = results
        print(f"{name}: {len(results)} samples of {args.data}/{args.split}", file=sys.stderr)
    print(results_table(metrics, [args.split]))
    first, *others = names
    if others:  # the first model against each other one, sample by sample
        paired = {
            args.split: {
                other: paired_summary(by_sample(evaluated[first]), by_sample(evaluated[other]))
                for other in others
            }
        }
        print(paired_table(paired, first))
    if args.json:
        write_metrics({name: by_set[args.split] for name, by_set in metrics.items()}, args.json)
        print(f"metrics: {args.json}", file=sys.stderr)
    return 0


def _add_draw_options(parser: argparse.ArgumentParser) -> None:
    """How a model sees each sample: point subsets, and each also mirrored (``predict``)."""
    draws = default_of(EvaluateParams, "draws")
    parser.add_argument("--draws", type=int, default=draws, help="point subsets a frame, combined")
    parser.add_argument(
        "--mirror",
        action=argparse.BooleanOptionalAction,
        default=default_of(EvaluateParams, "mirror"),
        help="also see each subset mirrored left to right, the predictions combined",
    )


def _add_camera_option(parser: argparse.ArgumentParser) -> None:
    """Which found cameras are camera 1 and camera 2 (``oksm inspect`` lists them)."""
    parser.add_argument(
        "--cameras",
        nargs=2,
        metavar=("FIRST", "SECOND"),
        help="the two cameras by root or colour topic, camera 1 (the output frame) first; default: by root",
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``oksm`` console command."""
    pin_cpu_kernels()  # before torch's first operation: its commands predict as the stages do
    parser = argparse.ArgumentParser(prog="oksm", description="OKSM pipeline tools.")
    commands = parser.add_subparsers(dest="command", required=True)
    fit = commands.add_parser("fit", help="classify and fit joint tracks (x y z [qx qy qz qw] per line)")
    fit.add_argument("tracks", nargs="+", type=Path)
    sigma, sweep = (
        default_of(FitTracksParams, "sigma_position"),
        default_of(FitTracksParams, "min_revolute_sweep_deg"),
    )
    fit.add_argument("--sigma-position", type=float, default=sigma, help="noise floor, m")
    fit.add_argument("--min-sweep", type=float, default=sweep, help="point tracks: least hinge sweep, deg")
    fit.set_defaults(run=_fit)
    validate = commands.add_parser("validate", help="check OKSM JSON files")
    validate.add_argument("files", nargs="+", type=Path)
    validate.set_defaults(run=_validate)
    schema = commands.add_parser("schema", help="print a table's fields, units and meaning")
    schema.add_argument("table", choices=["sequence", "frame", "oksm"])
    schema.set_defaults(run=_schema)
    shards = commands.add_parser("shards", help="summarise and check a dataset folder")
    shards.add_argument("root", type=Path)
    shards.add_argument("--verify", action="store_true", help="read every page, verifying its checksum")
    shards.set_defaults(run=_shards)
    render = commands.add_parser("render", help="render one simulated demonstration and draw it")
    render.add_argument("object", help="a procedural category, or a PartNet-Mobility folder")
    render.add_argument("--seed", type=int, default=0)
    render.add_argument("--backend", choices=["auto", "sapien", "open3d"], default="auto")
    render.add_argument("--picture", type=Path, default=Path("render.png"))
    render.add_argument("--oksm", type=Path, help="also write the OKSM labels as JSON here")
    render.set_defaults(run=_render)
    predict = commands.add_parser(
        "predict", help="predict the OKSM of a recording (ROS 1 / ROS 2 bag, MCAP) with a model"
    )
    inspect = commands.add_parser(
        "inspect", help="a recording's topics, types, counts and rates, and the RGB-D cameras found in it"
    )
    inspect.add_argument("recording", type=Path, help="a .bag, a ROS 2 bag folder, or an .mcap file")
    _add_camera_option(inspect)
    inspect.set_defaults(run=_inspect)
    rig = commands.add_parser(
        "rig", help="a starting rig.json from a recording: dictionary and marker ids found"
    )
    rig.add_argument("recording", type=Path, help="a .bag, a ROS 2 bag folder, or an .mcap file")
    rig.add_argument("--out", type=Path, help="write the rig.json here (default: print it)")
    rig.add_argument("--frames", type=int, default=20, help="colour images looked at per camera")
    _add_camera_option(rig)
    rig.set_defaults(run=_rig)
    predict.add_argument("recording", type=Path, help="a .bag, a ROS 2 bag folder, or an .mcap file")
    predict.add_argument("--model", type=Path, default=Path("models/real/pokenet/model.pt"))
    predict.add_argument("--out", type=Path, default=Path(), help="folder for the JSON and the PNG")
    predict.add_argument(
        "--points", type=int, help="points per frame the model sees (default: as many as it was trained on)"
    )
    predict.add_argument("--category", default="unknown", help="written into the OKSM (not used to predict)")
    _add_camera_option(predict)
    _add_draw_options(predict)
    predict.set_defaults(run=_predict)
    score = commands.add_parser(
        "evaluate",
        help="score models on any sequence dataset's split, with the evaluate stage's metrics; the "
        "first model is also set against each other one, sample by sample",
    )
    score.add_argument(
        "models", nargs="+", help="checkpoints (model.pt), or analytic or frame_axes; NAME=PATH names a row"
    )
    score.add_argument("--data", type=Path, required=True, help="a sequence dataset folder (shards + meta)")
    score.add_argument("--split", default="test")
    score.add_argument("--points", type=int, help="points per frame (default: as each model was trained)")
    score.add_argument("--json", type=Path, help="also write the metrics per model here")
    _add_draw_options(score)
    score.add_argument("--seed", type=int, default=0, help="seed of the point subsets drawn")
    score.add_argument("--source", help="only samples of this source (procedural, partnet, recording)")
    score.set_defaults(run=_evaluate)
    args = parser.parse_args(argv)
    return int(args.run(args))


if __name__ == "__main__":
    sys.exit(main())
