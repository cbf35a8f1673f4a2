"""Where the arm's base stands: the search over stands in front of the handles, gripper rolls
and arm branches for the one from which IK reaches the most sampled waypoints of the paths.

The search is pruned: a roll, or a stand, stops being solved once it has missed as many
waypoints as the best one so far. It cannot win then (the best is kept under a strict ``<``),
so the choice is that of the full search, in a fraction of its IK solves
(``benchmarks/plan.py``); ``prune=False`` runs the full search, the reference.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from pipeline.geometry import make_transform
from pipeline.planning.paths import JointPath
from pipeline.planning.robot import IKSolver, RobotConfig, base_pose

Array = NDArray[np.float64]
#: A path's score: (sampled waypoints missed, gripper roll in degrees, arm configuration at the grasp).
PathScore = tuple[int, float, Array]


@functools.cache
def _roll(roll_deg: float) -> Array:
    """The turn by ``roll_deg`` about the gripper's approach axis (built once a roll: the
    search turns tens of thousands of poses an object)."""
    turn = make_transform(Rotation.from_euler("z", roll_deg, degrees=True), np.zeros(3))
    turn.flags.writeable = False
    return turn


def rolled(pose: Array, roll_deg: float) -> Array:
    """``pose`` turned by ``roll_deg`` about its own z (the gripper's approach axis)."""
    return np.asarray(pose, np.float64) @ _roll(roll_deg)


def path_score(
    ik: IKSolver,
    path: JointPath,
    seeds: list[Array],
    rolls_deg: tuple[float, ...],
    limit: int | None = None,
    prune: bool = True,
) -> PathScore:
    """The best roll and arm branch for ``path`` from ``ik``'s current base: IK failures on
    every tenth waypoint (100 more for an unreachable grasp), the roll, and the grasp's
    configuration (its seed where unreachable). A score of ``limit`` or more says only that it
    is at least that."""
    sampled = [*path.poses[:: max(1, len(path.poses) // 10)], path.poses[-1]]
    best: PathScore | None = None
    for seed in seeds:
        for roll in rolls_deg:
            poses = np.array([rolled(p, roll) for p in sampled])
            bound = (best[0] if best is not None else limit) if prune else None
            grasp = ik.solve(poses[0], seed)
            score = 0 if grasp is not None else 101  # unreachable grasp: 100, and a miss
            if bound is None or score < bound:
                give_up = None if bound is None else bound - score
                score += ik.solve_path(poses[1:], seed if grasp is None else grasp, give_up)[1]
            if best is None or score < best[0]:
                best = (score, roll, seed if grasp is None else grasp)
            if score == 0:
                return best
    assert best is not None
    return best


def search_stand(
    ik: IKSolver,
    paths: list[JointPath],
    front: Array,
    robot: RobotConfig,
    rolls_deg: tuple[float, ...],
    prune: bool = True,
) -> tuple[int, Array, list[tuple[float, Array]]]:
    """(sampled waypoints missed, world_from_base, per path its roll and arm configuration at
    the grasp) of the first stand of ``robot``'s standoffs, heights and sideways offsets that
    misses the fewest from the home branch; where even that one misses, every seed's branch is
    tried there. Leaves ``ik`` standing wherever it was tried last."""
    sweep = np.concatenate([path.positions for path in paths])  # whole sweeps, not just grasps
    seeds = ik.seeds()
    best: tuple[int, Array, list[tuple[float, Array]]] | None = None
    candidates = [
        (standoff, height, lateral)
        for standoff in robot.standoffs
        for height in robot.heights
        for lateral in robot.lateral
    ]
    for standoff, height, lateral in candidates:
        ik.world_from_base = base_pose(sweep, front, standoff, height, lateral)
        scores: list[PathScore] = []
        for path in paths:  # a stand stops being scored once it misses as many as the best
            limit = None if best is None or not prune else best[0] - sum(s for s, _, _ in scores)
            if limit is not None and limit <= 0:
                break
            scores.append(path_score(ik, path, seeds[:1], rolls_deg, limit, prune))
        failures = sum(score for score, _, _ in scores)
        if len(scores) == len(paths) and (best is None or failures < best[0]):
            best = (failures, ik.world_from_base, [(roll, q) for _, roll, q in scores])
        if failures == 0:
            break
    assert best is not None
    if best[0]:  # no placement is clean from the home branch: try other branches there
        ik.world_from_base = best[1]
        scores = [path_score(ik, path, seeds, rolls_deg, prune=prune) for path in paths]
        best = (sum(score for score, _, _ in scores), best[1], [(roll, q) for _, roll, q in scores])
    return best
