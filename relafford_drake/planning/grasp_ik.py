"""Inverse kinematics for grasp and pre-grasp poses of the end-effector frame."""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import MultibodyPlant
from pydrake.solvers import Solve

from relafford_drake.errors import UnreachablePoseError


def solve_pose_ik(
    robot: MultibodyPlant,
    ee_frame,
    X_WE: RigidTransform,
    q_seed: np.ndarray,
    position_tolerance: float = 0.002,
    angle_tolerance: float = 0.02,
    what: str = "pose",
    extra_seeds: tuple[np.ndarray, ...] = (),
    random_restarts: int = 8,
    limit_margin: float = 0.2,
) -> np.ndarray:
    """Joint positions placing ``ee_frame`` at ``X_WE``, nearest ``q_seed``.

    Multi-start: the solver is tried from ``q_seed``, then ``extra_seeds``, then (fixed-seed)
    random configurations; of the solutions found, the one closest to ``q_seed`` wins. Joint
    limits are tightened by ``limit_margin`` (rad or m, capped at a quarter of the range) so
    that the arm can still move along the manifold from the solution.
    Raises UnreachablePoseError (naming ``what`` and the pose) when none is found.
    """
    ik = InverseKinematics(robot, with_joint_limits=False)
    q = ik.q()
    lower, upper = robot.GetPositionLowerLimits(), robot.GetPositionUpperLimits()
    margin = np.minimum(limit_margin, 0.25 * (upper - lower))
    lower, upper = lower + margin, upper - margin
    ik.prog().AddBoundingBoxConstraint(lower, upper, q)
    p = X_WE.translation()
    ik.AddPositionConstraint(
        ee_frame,
        np.zeros(3),
        robot.world_frame(),
        p - position_tolerance,
        p + position_tolerance,
    )
    ik.AddOrientationConstraint(
        ee_frame,
        RigidTransform().rotation(),
        robot.world_frame(),
        X_WE.rotation(),
        angle_tolerance,
    )
    prog = ik.prog()
    prog.AddQuadraticErrorCost(np.eye(len(q_seed)), q_seed, q)
    rng = np.random.default_rng(0)
    seeds = [np.clip(q_seed, lower, upper), *extra_seeds]
    seeds += [rng.uniform(lower, upper) for _ in range(random_restarts)]
    best = None
    for k, seed in enumerate(seeds):
        result = Solve(prog, seed)
        if result.is_success():
            sol = result.GetSolution(q)
            cost = float(np.sum((sol - q_seed) ** 2))
            if best is None or cost < best[0]:
                best = (cost, sol)
            if k < 1 + len(extra_seeds):
                break  # a solution from a meaningful seed is good enough
    if best is None:
        raise UnreachablePoseError(
            f"no IK solution for the {what} at {np.round(p, 3).tolist()} after {len(seeds)} starts"
        )
    return best[1]


def plan_grasp_configuration(
    robot: MultibodyPlant,
    ee_frame,
    X_WG: RigidTransform,
    X_WPre: RigidTransform,
    path: list[RigidTransform],
    q_current: np.ndarray,
    candidates: int = 12,
    max_step: float = 0.5,
) -> tuple[np.ndarray, np.ndarray]:
    """Pre-grasp and grasp configurations from which the whole manifold ``path`` is reachable.

    A grasp pose has many IK solutions and only some of them can follow the constraint
    manifold without running into joint limits. Candidates (from the current configuration
    and fixed-seed random restarts) are chained through ``path`` (each waypoint's IK seeded by
    the previous one); the first candidate whose chain never jumps more than ``max_step`` rad
    in a joint wins. When no candidate follows the whole path, the candidate that follows it
    furthest is returned (differential IK then does what it can, and the episode measures
    it). Raises UnreachablePoseError only when the grasp itself has no solution.
    """
    rng = np.random.default_rng(1)
    lower, upper = robot.GetPositionLowerLimits(), robot.GetPositionUpperLimits()
    seeds = [np.asarray(q_current, float)] + [rng.uniform(lower, upper) for _ in range(candidates)]
    best = None  # (waypoints followed, q_pre, q_grasp)
    for seed in seeds:
        try:
            q_grasp = solve_pose_ik(robot, ee_frame, X_WG, seed, random_restarts=0, what="grasp")
            q_pre = solve_pose_ik(
                robot, ee_frame, X_WPre, q_grasp, random_restarts=0, what="pre-grasp"
            )
        except UnreachablePoseError:
            continue
        followed, q = 0, q_grasp
        for X in path:
            try:
                q_next = solve_pose_ik(robot, ee_frame, X, q, random_restarts=0)
            except UnreachablePoseError:
                break
            if np.max(np.abs(q_next - q)) > max_step:
                break
            followed, q = followed + 1, q_next
        if best is None or followed > best[0]:
            best = (followed, q_pre, q_grasp)
        if followed == len(path):
            break
    if best is None:
        raise UnreachablePoseError(
            f"no IK solution for the grasp at {np.round(X_WG.translation(), 3).tolist()} "
            f"and its pre-grasp ({len(seeds)} starts)"
        )
    return best[1], best[2]
