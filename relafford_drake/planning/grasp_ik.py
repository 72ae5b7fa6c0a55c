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
) -> np.ndarray:
    """Joint positions placing ``ee_frame`` at ``X_WE``, nearest ``q_seed``.

    Multi-start: the solver is tried from ``q_seed``, then ``extra_seeds``, then (fixed-seed)
    random configurations; of the solutions found, the one closest to ``q_seed`` wins.
    Raises UnreachablePoseError (naming ``what`` and the pose) when none is found.
    """
    ik = InverseKinematics(robot, with_joint_limits=True)
    q = ik.q()
    p = X_WE.translation()
    ik.AddPositionConstraint(
        ee_frame, np.zeros(3), robot.world_frame(),
        p - position_tolerance, p + position_tolerance,
    )
    ik.AddOrientationConstraint(
        ee_frame, RigidTransform().rotation(), robot.world_frame(), X_WE.rotation(),
        angle_tolerance,
    )
    prog = ik.prog()
    prog.AddQuadraticErrorCost(np.eye(len(q_seed)), q_seed, q)
    lower, upper = robot.GetPositionLowerLimits(), robot.GetPositionUpperLimits()
    rng = np.random.default_rng(0)
    seeds = [np.asarray(q_seed, float), *extra_seeds]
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
            f"no IK solution for the {what} at {np.round(p, 3).tolist()} "
            f"after {len(seeds)} starts"
        )
    return best[1]
