"""Manifold (re)planning: instantiate M_a from live poses over [q_done, q_target].

RelAfford6D re-instantiates the manifold when the anchor drifts more than a threshold. Because
the axis is held in the anchor frame A, a replan only needs the anchor's live pose, the hand's
current pose and the coordinate achieved so far (measured from the hand's motion relative to
the anchor, not from the plant).
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform

from relafford_drake.graph import ManifoldPlan, ScrewAxis
from relafford_drake.kinematics.manifolds import joint_coordinate


def initial_plan(
    X_WA: RigidTransform, axis: ScrewAxis, X_WE: RigidTransform, q_target: float, t: float
) -> ManifoldPlan:
    return ManifoldPlan(
        X_WA=X_WA,
        axis=axis,
        X_WE0=X_WE,
        q_goal=q_target,
        q_offset=0.0,
        t_start=t,
        version=0,
        X_AE_grasp=X_WA.inverse() @ X_WE,
    )


def anchor_moved(
    plan: ManifoldPlan, X_WA_live: RigidTransform, max_translation: float, max_rotation: float
) -> bool:
    """|p_A(t) − p_A(plan)| > δ or the anchor turned more than δ_R (rad) since the plan."""
    dp = np.linalg.norm(X_WA_live.translation() - plan.X_WA.translation())
    dR = (plan.X_WA.rotation().inverse() @ X_WA_live.rotation()).ToAngleAxis().angle()
    return bool(dp > max_translation or abs(dR) > max_rotation)


def achieved_coordinate(
    plan: ManifoldPlan, X_WA_live: RigidTransform, X_WE_live: RigidTransform
) -> float:
    """Total joint coordinate achieved: the hand's motion about the axis relative to the live
    anchor since the grasp (or, for a plan without the grasp reference, since the plan began,
    plus its offset)."""
    X_AE = X_WA_live.inverse() @ X_WE_live
    if plan.X_AE_grasp is not None:
        return joint_coordinate(plan.axis, plan.X_AE_grasp, X_AE)
    X_AE0 = plan.X_WA.inverse() @ plan.X_WE0
    return plan.q_offset + joint_coordinate(plan.axis, X_AE0, X_AE)


def replan(
    plan: ManifoldPlan,
    X_WA_live: RigidTransform,
    X_WE_live: RigidTransform,
    q_target: float,
    t: float,
) -> ManifoldPlan:
    """A new plan from the live anchor pose, over what remains of q_target."""
    q_done = achieved_coordinate(plan, X_WA_live, X_WE_live)
    return ManifoldPlan(
        X_WA=X_WA_live,
        axis=plan.axis,
        X_WE0=X_WE_live,
        q_goal=q_target - q_done,
        q_offset=q_done,
        t_start=t,
        version=plan.version + 1,
        X_AE_grasp=plan.X_AE_grasp,
    )


def joint_path(
    robot, ee_frame, plan: ManifoldPlan, q_start: np.ndarray, n: int = 12
) -> tuple[np.ndarray, ...]:
    """IK chained along the plan's waypoints from ``q_start`` (each seeded by the previous).

    Where a waypoint has no solution the previous configuration is repeated: differential IK
    still tracks the manifold pose, only without guidance past that point.
    """
    from relafford_drake.errors import UnreachablePoseError
    from relafford_drake.kinematics.manifolds import waypoints
    from relafford_drake.planning.grasp_ik import solve_pose_ik

    q = np.asarray(q_start, float)
    path = [q]
    for X in waypoints(plan, n)[1:]:
        try:
            q = solve_pose_ik(robot, ee_frame, X, q, limit_margin=0.1)
        except UnreachablePoseError:
            pass
        path.append(q)
    return tuple(path)


def path_posture(plan: ManifoldPlan, fraction: float) -> np.ndarray | None:
    """The planned joint configuration at ``fraction`` ∈ [0, 1] of the plan (linear between
    waypoints), or None when the plan has no joint path."""
    if not plan.q_path:
        return None
    from relafford_drake.planning.reach import path_command

    return path_command(tuple(np.asarray(plan.q_path)), fraction)


def hand_lag(plan: ManifoldPlan, q_commanded: float, X_WE_measured: RigidTransform) -> float:
    """How far (m) the hand is from where the plan commands it at total coordinate
    ``q_commanded`` (offset included): a stalled arm lags more and more behind its command."""
    from relafford_drake.kinematics.manifolds import manifold_pose

    X_WE_commanded = manifold_pose(plan.X_WA, plan.axis, plan.X_WE0, q_commanded - plan.q_offset)
    return float(np.linalg.norm(X_WE_commanded.translation() - X_WE_measured.translation()))
