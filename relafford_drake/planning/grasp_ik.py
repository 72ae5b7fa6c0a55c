"""Inverse kinematics for grasp and pre-grasp poses of the end-effector frame."""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import MultibodyPlant
from pydrake.solvers import Solve

from relafford_drake.errors import UnreachablePoseError

# How far (m) above the table top (z = 0: the robot stands on it, workcell knowledge as in
# ``planning.collision_free.TABLE``) the origins of the arm's moving links keep in the grasp
# and manifold IK: a link's surface lies up to ~6 cm from its origin. A drop-down oven door
# held from below near its end put the Panda's wrist on the table (the hand stalled at 0.85 of
# 1.22 rad) while the IK found the grasp "followed" all the way.
TABLE_CLEARANCE = 0.07


def arm_bodies(robot: MultibodyPlant, ee_frame) -> list:
    """The arm's moving links: each one-dof joint's child, less the end effector's own rigid
    group (its tip is placed by the pose constraint) and the fingers (their joints slide on
    the hand)."""
    hand = {b.index() for b in robot.GetBodiesWeldedTo(ee_frame.body())}
    out = []
    for index in robot.GetJointIndices():
        joint = robot.get_joint(index)
        body = joint.child_body()
        if joint.num_positions() == 1 and joint.type_name() == "revolute":
            if body.index() not in hand:
                out.append(body)
    return out


def solve_pose_ik(
    robot: MultibodyPlant,
    ee_frame,
    X_WE: RigidTransform,
    q_seed: np.ndarray,
    position_tolerance: float = 0.002,
    angle_tolerance: float = 0.02,
    what: str = "pose",
    limit_margin: float = 0.2,
    free_roll: bool = False,
    clear_table: bool = False,
) -> np.ndarray:
    """Joint positions placing ``ee_frame`` at ``X_WE``, nearest ``q_seed`` (solved from it;
    multi-start lives in :func:`search_grasp_configurations`, which needs whole candidates). Joint
    limits are tightened by ``limit_margin`` (rad or m, capped at a quarter of the range) so
    that the arm can still move along the manifold from the solution. With ``free_roll`` only
    the tool axis (z) must align with the target's; the roll about it is left to the solver
    (a suction cup is axisymmetric). With ``clear_table`` the arm's links
    (:func:`arm_bodies`) keep ``TABLE_CLEARANCE`` above the table top.
    Raises UnreachablePoseError (naming ``what`` and the pose) when there is no solution.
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
    if free_roll:
        z_W = X_WE.rotation().matrix()[:, 2].copy()
        ik.AddAngleBetweenVectorsConstraint(
            robot.world_frame(), z_W, ee_frame, np.array([0.0, 0.0, 1.0]), 0.0, angle_tolerance
        )
    else:
        ik.AddOrientationConstraint(
            ee_frame, RotationMatrix(), robot.world_frame(), X_WE.rotation(), angle_tolerance
        )
    prog = ik.prog()
    prog.AddQuadraticErrorCost(np.eye(len(q_seed)), q_seed, q)
    result = Solve(prog, np.clip(q_seed, lower, upper))
    if result.is_success() and clear_table:
        bodies = arm_bodies(robot, ee_frame)
        if lowest_link(robot, bodies, result.GetSolution(q)) < TABLE_CLEARANCE - 1e-6:
            # The nearest solution puts a link on the table: again with the links held
            # above it, from there (a solve from the seed with them often fails to converge
            # where a clear solution exists).
            for body in bodies:
                ik.AddPositionConstraint(
                    body.body_frame(),
                    np.zeros(3),
                    robot.world_frame(),
                    np.array([-np.inf, -np.inf, TABLE_CLEARANCE]),
                    np.full(3, np.inf),
                )
            result = Solve(prog, result.GetSolution(q))
    if not result.is_success():
        raise UnreachablePoseError(f"no IK solution for the {what} at {np.round(p, 3).tolist()}")
    return result.GetSolution(q)


def lowest_link(robot: MultibodyPlant, bodies, q: np.ndarray) -> float:
    """The height (m) of the lowest origin of ``bodies`` with the robot at ``q``."""
    context = robot.CreateDefaultContext()
    robot.SetPositions(context, q)
    return min(b.body_frame().CalcPoseInWorld(context).translation()[2] for b in bodies)


# How far (rad) the cup's approach axis may tilt from the perceived face normal when the square
# approach has no IK solution: a suction cup seals up to ``SuctionConfig.max_tilt_deg`` (30°)
# off square, and a low or close grasp is often reachable only turned a little.
APPROACH_CONE = np.radians(15.0)


def rolled_to(X_WG: RigidTransform, X_WE: RigidTransform) -> RigidTransform:
    """``X_WG`` turned about its own z axis to the roll of the end-effector pose ``X_WE``."""
    x = (X_WG.rotation().inverse() @ X_WE.rotation()).matrix()[:, 0]
    return X_WG @ RigidTransform(RotationMatrix.MakeZRotation(float(np.arctan2(x[1], x[0]))))


def ik_starts(robot: MultibodyPlant, q_first: np.ndarray, candidates: int = 12) -> list:
    """Multi-start IK seeds: ``q_first``, then ``candidates`` configurations drawn uniformly
    within the joint limits from a fixed seed (the same starts every time)."""
    rng = np.random.default_rng(1)
    lower, upper = robot.GetPositionLowerLimits(), robot.GetPositionUpperLimits()
    return [np.asarray(q_first, float)] + [rng.uniform(lower, upper) for _ in range(candidates)]


def search_grasp_configurations(
    robot: MultibodyPlant,
    ee_frame,
    X_WG: RigidTransform,
    pregrasp_distance: float,
    path_for,
    q_current: np.ndarray,
    candidates: int = 12,
    max_step: float = 0.5,
    cone: float = APPROACH_CONE,
) -> tuple[int, np.ndarray, np.ndarray, RigidTransform]:
    """The grasp candidate that follows the manifold furthest: (waypoints followed, q_pre,
    q_grasp, rolled grasp pose).

    A grasp pose has many IK solutions (and, for a suction cup, any roll about the approach
    axis); only some can follow the constraint manifold without running into joint limits.
    When no candidate follows the whole path, the one that follows it furthest is returned
    (differential IK then does what it can and the episode measures it).

    Each candidate (from the current configuration, then fixed-seed random restarts) fixes a
    roll; ``path_for(X_WG_rolled)`` gives the manifold waypoints for that grasp, and the
    candidate is chained through them (each waypoint's IK seeded by the previous one). The
    first candidate whose chain never jumps more than ``max_step`` rad in a joint wins. The
    starts are tried with the square approach (the cup's axis along the grasp's z) first;
    when none follows the whole path, again with the axis free within ``cone`` rad of it (the
    grasp pose then takes the tilt). Of equal candidates a square one wins. Every solution
    keeps the arm's links clear of the table (``clear_table``).
    Raises UnreachablePoseError when the grasp or its pre-grasp has no solution.
    """
    seeds = ik_starts(robot, q_current, candidates)
    context = robot.CreateDefaultContext()
    best = None  # (waypoints followed, q_pre, q_grasp, rolled grasp pose)
    # Square approaches first; turned ones only when no square one follows the whole path.
    for tilt in (0.0, cone) if cone > 0.0 else (0.0,):
        for seed in seeds:
            try:
                if tilt == 0.0:
                    q_grasp = solve_pose_ik(
                        robot, ee_frame, X_WG, seed, what="grasp", free_roll=True, clear_table=True
                    )
                    robot.SetPositions(context, q_grasp)
                    X_WGr = rolled_to(X_WG, ee_frame.CalcPoseInWorld(context))
                else:
                    q_grasp = solve_pose_ik(
                        robot,
                        ee_frame,
                        X_WG,
                        seed,
                        angle_tolerance=tilt,
                        what="grasp",
                        free_roll=True,
                        clear_table=True,
                    )
                    robot.SetPositions(context, q_grasp)
                    R_WE = ee_frame.CalcPoseInWorld(context).rotation()
                    X_WGr = RigidTransform(R_WE, X_WG.translation())
                q_grasp = solve_pose_ik(robot, ee_frame, X_WGr, q_grasp, clear_table=True)
                X_WPre = X_WGr @ RigidTransform([0.0, 0.0, -pregrasp_distance])
                q_pre = solve_pose_ik(
                    robot, ee_frame, X_WPre, q_grasp, what="pre-grasp", clear_table=True
                )
            except UnreachablePoseError:
                continue
            path = path_for(X_WGr)
            followed, q = 0, q_grasp
            for X in path:
                try:
                    q_next = solve_pose_ik(robot, ee_frame, X, q, clear_table=True)
                except UnreachablePoseError:
                    break
                if np.max(np.abs(q_next - q)) > max_step:
                    break
                followed, q = followed + 1, q_next
            if best is None or followed > best[0]:
                best = (followed, q_pre, q_grasp, X_WGr)
            if followed == len(path):
                return best
    if best is None:
        raise UnreachablePoseError(
            f"no IK solution for the grasp at {np.round(X_WG.translation(), 3).tolist()} "
            f"and its pre-grasp ({len(seeds)} starts)"
        )
    return best
