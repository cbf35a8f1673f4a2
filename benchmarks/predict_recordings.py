"""``oksm predict`` on recorder sessions, judged against their truth, per model.

    python benchmarks/predict_recordings.py --sessions data/raw/sim --truth data/truth/sim \
        --models models/sim/pokenet/model.pt models/real/pokenet/model.pt

For each session's demonstration: the object crop's IoU with the object's true points (every
point of camera 1's first sampled frame is the object's when within 1.5 cm of its meshes or
marker cards; floor, walls and clutter count against a crop that keeps them, the demonstrator's
hand counts neither way: it is in the clouds the models are trained on), then each model's
prediction: joint count right, axis-1 direction and position error against the recorder's
OKSM. Prints one row per session and model, then means with 95 % intervals (t) and n.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy import stats


def _interval(values: list[float]) -> str:
    data = np.asarray(values, float)
    if len(data) < 2:
        return f"{data.mean():.2f} (n={len(data)})"
    half = stats.t.ppf(0.975, len(data) - 1) * data.std(ddof=1) / np.sqrt(len(data))
    return f"{data.mean():.2f} ± {half:.2f} (n={len(data)})"


def main() -> None:
    from pipeline.clouds.floor import floor_plane
    from pipeline.clouds.pinhole import backproject
    from pipeline.evaluation.evaluate_params import EvaluateParams
    from pipeline.kernels import pin_cpu_kernels
    from pipeline.oksm import oksm_from_dict
    from pipeline.params import default_of
    from pipeline.recording_commands import recording_oksm
    from pipeline.recordings.prediction_input import camera1_depths, object_points, recording_input
    from pipeline.recordings.writers import SUFFIX
    from pipeline.refinement.refine import Refinement
    from pipeline.scoring.comparison import direction_error_deg, position_error_cm
    from pipeline.simrig.truth_surface import crop_scores, in_hand, true_surface
    from pipeline.training.loop import load_checkpoint
    from pipeline.training.model_card import trained_points

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sessions", type=Path, required=True, help="folder of recorder session folders")
    parser.add_argument("--truth", type=Path, required=True, help="folder of the recorder's truth files")
    parser.add_argument("--models", type=Path, nargs="+", required=True)
    args = parser.parse_args()
    pin_cpu_kernels()
    models = [(path, *load_checkpoint(path)) for path in args.models]
    ious: list[float] = []
    scores: dict[Path, dict[str, list[float]]] = {
        path: {"count": [], "direction": [], "position": []} for path in args.models
    }
    refinement = Refinement(*(default_of(EvaluateParams, k) for k in ("snap_deg", "turn_check", "hinge_fit")))
    for folder in sorted(p for p in args.sessions.iterdir() if (p / "rig.json").exists()):
        truth = json.loads((args.truth / f"{folder.name}.json").read_text())
        fmt = json.loads((folder / "rig.json").read_text())["format"]
        recording = folder / f"demo{SUFFIX[fmt]}"
        true_oksm = oksm_from_dict(truth["oksm"])
        samples = {
            n: recording_input(recording, 12, 4 * n) for n in {trained_points(c) for _, _, c in models}
        }
        sample = next(iter(samples.values()))
        depths, K = camera1_depths(recording)
        frame = int(sample.frame_indices[0])
        scene = backproject(depths[frame].astype(np.float32) / 1000.0, K)
        kept = object_points(scene, floor_plane(scene), sample.crop)
        scene, kept = scene[~in_hand(scene, truth, frame)], kept[~in_hand(kept, truth, frame)]
        iou, precision, recall = crop_scores(scene, kept, true_surface(truth, frame))
        ious.append(iou)
        for path, model, card in models:
            points = trained_points(card)
            sample = samples[points]
            oksm = recording_oksm(  # as ``oksm predict`` sees a recording
                model,
                sample,
                folder.name,
                truth["category"],
                points,
                default_of(EvaluateParams, "draws"),
                default_of(EvaluateParams, "mirror"),
                refinement,
            )
            row = scores[path]
            row["count"].append(float(oksm.dof == true_oksm.dof))
            model_name = f"{path.parent.parent.name}/{path.parent.name}"
            line = f"{folder.name:26s} crop IoU {iou:.2f} (precision {precision:.2f}, recall {recall:.2f})"
            line += f"  {model_name}: {oksm.dof}/{true_oksm.dof} joints"
            if oksm.joints and true_oksm.joints:
                direction = direction_error_deg(oksm.joints[0], true_oksm.joints[0])
                position = position_error_cm(oksm.joints[0], true_oksm.joints[0])
                row["direction"].append(direction)
                row["position"].append(position)
                line += f", axis 1 {direction:.1f} deg {position:.1f} cm"
            print(line, flush=True)
    print(f"\ncrop IoU {_interval(ious)}, share >= 0.8: {np.mean(np.asarray(ious) >= 0.8):.2f}")
    for path, row in scores.items():
        print(
            f"{path}: joint count right {np.mean(row['count']):.2f} (n={len(row['count'])}), "
            f"axis-1 direction {_interval(row['direction'])} deg, position {_interval(row['position'])} cm"
        )


if __name__ == "__main__":
    main()
