"""Recorder time per session with each SAPIEN camera shader, side by side.

    python benchmarks/record.py [--category microwave --seed 0 --format mcap]

Records the same session (demonstration and ChArUco sequence, the default rig: two 640x480
cameras rendered at twice that and averaged down) once per shader, each in its own process
pinned to one core, and prints seconds per session, the share spent in SAPIEN's pictures and
the ratio. Both write the same frames to within rendering (README, "Recordings and their
ground truth").
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def child(shader: str, category: str, seed: int, fmt: str) -> dict[str, float]:
    """Run inside the pinned process: record one session, timing the whole and the pictures."""
    from pipeline.simrig import scene as recorder_scene
    from pipeline.simrig.rig import RigConfig
    from pipeline.simrig.session_recorder import RecorderConfig, record_session

    pictures = {"seconds": 0.0, "frames": 0}
    render = recorder_scene.RecorderScene.render

    def timed(self: recorder_scene.RecorderScene, *args: object) -> object:
        start = time.perf_counter()
        images = render(self, *args)  # type: ignore[arg-type]
        pictures["seconds"] += time.perf_counter() - start
        pictures["frames"] += 1
        return images

    recorder_scene.RecorderScene.render = timed  # type: ignore[method-assign,assignment]
    config = RecorderConfig(rig=RigConfig(shader=shader))
    with tempfile.TemporaryDirectory(prefix="oksm-record-bench-") as work:  # removed after
        start = time.perf_counter()
        record_session(Path(work) / "session", category, seed, fmt, config, Path(work) / "truth.json")
        total = time.perf_counter() - start
    return {"total": total, "pictures": pictures["seconds"], "frames": pictures["frames"]}


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--category", default="microwave")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--format", default="mcap", choices=["ros1", "ros2_sqlite3", "ros2_mcap", "mcap"])
    parser.add_argument("--child", choices=["minimal", "default"], help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
        print(json.dumps(child(args.child, args.category, args.seed, args.format)))
        return
    print(f"one {args.category} session (seed {args.seed}, {args.format}), default rig, 1 core each")
    single = {**os.environ, "LP_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "TBB_NUM_THREADS": "1"}
    seconds = {}
    print(f"{'shader':<8} {'s/session':>10} {'pictures':>9} {'s/stereo frame':>15}")
    for shader in ("minimal", "default"):
        command = [sys.executable, __file__, "--child", shader, *sys.argv[1:]]
        result = subprocess.run(command, capture_output=True, text=True, env=single)
        if result.returncode != 0:
            print(f"{shader:<8} failed: {result.stderr.strip().splitlines()[-1:]}")
            continue
        timing = json.loads(result.stdout.strip().splitlines()[-1])
        seconds[shader] = timing["total"]
        share = 100 * timing["pictures"] / timing["total"]
        per_frame = timing["pictures"] / max(timing["frames"], 1)
        print(f"{shader:<8} {timing['total']:>10.1f} {share:>8.0f}% {per_frame:>15.3f}")
    if len(seconds) == 2:
        print(f"minimal is {seconds['default'] / seconds['minimal']:.2f}x faster per session")


if __name__ == "__main__":
    main()
