"""The marker ground truth on recorder sessions the default run does not make, against their truth.

    python benchmarks/groundtruth_sessions.py --out DIR [--per-category 6] [--seed 1000]

Writes ``DIR/params.yaml`` (the repository's params, the ``record`` block's ``per_category`` and
``seed`` set, every path of the record, ingest, groundtruth and score_groundtruth blocks under
``DIR``), runs those four stage scripts on it as ``dvc repro`` would, and prints each joint's
type, direction and position error and ``DIR/groundtruth.json``'s summary. Seed 1000 draws
objects no default session, training or fine-tuning uses. Then
``benchmarks/predict_recordings.py --sessions DIR/raw --truth DIR/truth`` scores ``oksm predict``
on the same sessions.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import yaml

STAGES = ("record", "ingest", "groundtruth", "score_groundtruth")


def write_params(out: Path, per_category: int, seed: int) -> Path:
    """The params file of the run: the repository's, its sessions and outputs under ``out``."""
    params = yaml.safe_load(Path("params.yaml").read_text())
    params["record"].update(
        per_category=per_category, seed=seed, output=str(out / "raw"), truth=str(out / "truth")
    )
    params["ingest"].update(
        folders=[str(out / "raw")], output=str(out / "frames"), metrics=str(out / "ingest.json")
    )
    params["groundtruth"].update(
        frames=str(out / "frames"), output=str(out / "gt"), pictures=str(out / "pictures")
    )
    params["score_groundtruth"].update(
        groundtruth=str(out / "gt"), truth=str(out / "truth"), metrics=str(out / "groundtruth.json")
    )
    path = out / "params.yaml"
    path.write_text(yaml.safe_dump(params, sort_keys=False))
    return path


def print_joints(out: Path) -> None:
    """Each session's joints: type right, direction (deg) and position (mm) error."""
    from pipeline.groundtruth.score import score_oksm
    from pipeline.oksm import oksm_from_dict

    for path in sorted((out / "gt").glob("*.json")):
        found = json.loads(path.read_text())
        if "error" in found:
            print(f"{path.stem:30s} no ground truth: {found['error']}")
            continue
        truth = json.loads((out / "truth" / path.name).read_text())
        scored = score_oksm(oksm_from_dict(found["oksm"]), truth)
        joints = [
            f"{j['link']} {'type ok' if j.get('type_right') else 'TYPE WRONG'} "
            f"{j.get('direction_deg', float('nan')):.2f} deg {j.get('position_mm', float('nan')):.1f} mm"
            for j in scored["joints"]
        ]
        print(f"{path.stem:30s} {' | '.join(joints)}  uncertain: {found['uncertain'] or '-'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="a folder for the sessions and their scores")
    parser.add_argument("--per-category", type=int, default=6)
    parser.add_argument("--seed", type=int, default=1000)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    params = write_params(args.out.resolve(), args.per_category, args.seed)
    for stage in STAGES:
        print(f"== {stage}", flush=True)
        subprocess.run([sys.executable, f"stages/{stage}.py", "--params", str(params)], check=True)
    print_joints(args.out)
    summary = json.loads((args.out / "groundtruth.json").read_text())
    print(json.dumps({k: v for k, v in summary.items() if k != "per_session"}, indent=1))


if __name__ == "__main__":
    main()
