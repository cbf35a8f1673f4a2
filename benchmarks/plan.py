"""The arm's base-placement search, pruned (the default) against solving every roll out, side by side.

    python benchmarks/plan.py [--seeds 1]

For objects of every procedural category (seeds 0 to N-1), each planned from its true OKSM,
runs ``Execution.place`` both ways on the same scene: the pruned search, which stops solving
a roll or a stand once it has missed as many sampled waypoints as the best so far, and the
full one, which solves every roll of every stand tried. Prints each object's IK solves and
seconds both ways, whether both chose the same stand, rolls and arm branches, and the ratios.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from pipeline.params import read_block, realdata_root
from pipeline.planning.execute import Execution, ExecutionConfig
from pipeline.planning.paths import JointPath, PathConfig, plan
from pipeline.planning.plan_params import PlanParams
from pipeline.planning.robot import IKSolver, RobotConfig
from pipeline.sim import demonstration, procedural
from pipeline.sim.labels import camera_oksm

#: What a search chose: sampled waypoints missed, the stand, and per path (roll, arm branch).
Choice = tuple[int, NDArray[np.float64], list[tuple[float, NDArray[np.float64]]]]


def counted_place(execution: Execution, paths: list[JointPath], prune: bool) -> tuple[Choice, int, float]:
    """(what the search chose, its IK solves, its seconds)."""
    solves = 0
    solve = IKSolver.solve

    def counting(self: IKSolver, world_pose: NDArray[np.float64], seed: NDArray[np.float64]) -> object:
        nonlocal solves
        solves += 1
        return solve(self, world_pose, seed)

    IKSolver.solve = counting  # type: ignore[method-assign,assignment]
    try:
        start = time.perf_counter()
        missed, grips = execution.place(paths, prune=prune)
        seconds = time.perf_counter() - start
    finally:
        IKSolver.solve = solve  # type: ignore[method-assign]
    return (missed, execution.ik.world_from_base.copy(), grips), solves, seconds


def same_choice(a: Choice, b: Choice) -> bool:
    """Whether two searches stood the base alike and chose the same rolls and branches."""
    grips = zip(a[2], b[2], strict=True)
    return bool(
        a[0] == b[0]
        and np.array_equal(a[1], b[1])
        and all(ra == rb and np.array_equal(qa, qb) for (ra, qa), (rb, qb) in grips)
    )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", type=int, default=1, help="objects per category")
    parser.add_argument(
        "--params", default="params.yaml", help="its realdata and plan.robot.urdf name the arm"
    )
    parser.add_argument("--robot", default=None, help="the arm's URDF (default: the params')")
    args = parser.parse_args()
    arm = read_block(args.params, "plan", PlanParams).robot_config(realdata_root(args.params))
    robot = RobotConfig(urdf=args.robot) if args.robot else arm
    print(f"{'object':<20} {'IK solves pruned':>16} {'full':>8} {'s pruned':>9} {'full':>7}  same choice")
    totals = np.zeros(4)
    with tempfile.TemporaryDirectory(prefix="oksm-plan-bench-") as work:
        for category in sorted(procedural.CATEGORIES):
            for seed in range(args.seeds):
                obj = procedural.generate(category, seed, Path(work))
                demo = demonstration.plan(obj, 12, np.random.default_rng(seed), 0.4)
                truth = camera_oksm(obj, demo, np.eye(4))
                paths = plan(truth, [joint.contact_pose for joint in truth.joints], PathConfig())
                execution = Execution(obj, robot, ExecutionConfig())
                pruned, solves, seconds = counted_place(execution, paths, prune=True)
                full, full_solves, full_seconds = counted_place(execution, paths, prune=False)
                totals += [solves, full_solves, seconds, full_seconds]
                same = "yes" if same_choice(pruned, full) else "NO"
                row = f"{solves:>16} {full_solves:>8} {seconds:>9.2f} {full_seconds:>7.2f}"
                print(f"{obj.object_id:<20} {row}  {same}")
    print(
        f"{'all':<20} {int(totals[0]):>16} {int(totals[1]):>8} {totals[2]:>9.2f} {totals[3]:>7.2f}"
        f"  pruned: {totals[1] / max(totals[0], 1):.2f}x fewer solves,"
        f" {totals[3] / max(totals[2], 1e-9):.2f}x faster"
    )


if __name__ == "__main__":
    main()
