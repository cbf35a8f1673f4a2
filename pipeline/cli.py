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
from pipeline.recording_commands import add_recording_commands
from pipeline.vulkan import use_checkout_vulkan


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
        if damaged:
            return 1
    if args.publish:
        from pipeline.shards.publish import publish

        copied = publish(args.root, args.publish)
        print(f"  published to {args.publish}: {', '.join(copied)}")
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
    from pipeline.refinement.refine import Refinement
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
        results = evaluate(
            predictor,
            test_set,
            points,
            draws=args.draws,
            seed=args.seed,
            mirror=args.mirror,
            refinement=Refinement(args.snap_deg, args.turn_check, args.hinge_fit),
        )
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


def _snap_deg(text: str) -> float:
    """``--snap-deg``: an angle in [0, 90] degrees."""
    value = float(text)
    if not 0.0 <= value <= 90.0:
        raise argparse.ArgumentTypeError(f"must be in [0, 90] degrees, not {text}")
    return value


def _add_draw_options(parser: argparse.ArgumentParser) -> None:
    """How a model sees each sample: point subsets, each also mirrored (``predict``), then the
    refinement (``pipeline.refinement``)."""
    draws = default_of(EvaluateParams, "draws")
    parser.add_argument("--draws", type=int, default=draws, help="point subsets a frame, combined")
    parser.add_argument(
        "--snap-deg",
        type=_snap_deg,
        default=default_of(EvaluateParams, "snap_deg"),
        help="put predicted directions this near an object-frame axis (degrees) on it; 0: none",
    )
    for key, text in (
        ("mirror", "also see each subset mirrored left to right, the predictions combined"),
        ("turn_check", "put each predicted hinge on the object axis its part turns about in the clouds"),
        ("hinge_fit", "move each predicted hinge line through the centre the clouds turn about"),
    ):
        flag = "--" + key.replace("_", "-")
        parser.add_argument(
            flag, action=argparse.BooleanOptionalAction, default=default_of(EvaluateParams, key), help=text
        )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``oksm`` console command."""
    pin_cpu_kernels()  # before torch's first operation: its commands predict as the stages do
    use_checkout_vulkan()  # the recorder and renderers find the set-up's software driver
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
    shards.add_argument(
        "--publish",
        metavar="URL",
        help="then copy the dataset as it is to URL (s3://bucket/prefix, gs://...)",
    )
    shards.set_defaults(run=_shards)
    render = commands.add_parser("render", help="render one simulated demonstration and draw it")
    render.add_argument("object", help="a procedural category, or a PartNet-Mobility folder")
    render.add_argument("--seed", type=int, default=0)
    render.add_argument("--backend", choices=["auto", "sapien", "open3d"], default="auto")
    render.add_argument("--picture", type=Path, default=Path("render.png"))
    render.add_argument("--oksm", type=Path, help="also write the OKSM labels as JSON here")
    render.set_defaults(run=_render)
    add_recording_commands(commands, _add_draw_options)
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
