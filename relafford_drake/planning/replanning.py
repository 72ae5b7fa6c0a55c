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
        X_WA=X_WA, axis=axis, X_WE0=X_WE, q_goal=q_target, q_offset=0.0, t_start=t, version=0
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
    """Total joint coordinate achieved: the plan's offset plus the hand's motion about the axis
    relative to the anchor since the plan began."""
    X_AE0 = plan.X_WA.inverse() @ plan.X_WE0
    X_AE = X_WA_live.inverse() @ X_WE_live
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
    )
