"""Analytic 1-DoF constraint manifolds M_a(q) (RelAfford6D §3.3; DESIGN.md §2).

With the rigid grasp offset X_PE = X_WP⁻¹ · X_WE(0) fixed at grasp time,

    M_pris(q) = X_WA · Trans(v q)  · X_WA⁻¹ · X_WP · X_PE
    M_rev(q)  = X_WA · exp(ξ̂ q)    · X_WA⁻¹ · X_WP · X_PE,   ξ = (u, p × u)
    M_hel(q)  = X_WA · exp(ξ̂ q)    · X_WA⁻¹ · X_WP · X_PE,   ξ = (u, p × u + h u)

where u, p, v are expressed in the anchor frame A. X_WP · X_PE is the end-effector pose at
q = 0, so every function here takes that pose (``X_WE0``) directly.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform

from relafford_drake.graph import JointType, ManifoldPlan, ScrewAxis
from relafford_drake.kinematics.se3 import rotation_about, screw_twist, se3_exp


def joint_motion_A(axis: ScrewAxis, q: float) -> RigidTransform:
    """The motion exp(ξ̂ q) (or Trans(v q)) of the joint, expressed in the anchor frame A."""
    u = np.asarray(axis.u_A, float)
    u = u / np.linalg.norm(u)
    if axis.joint == JointType.PRISMATIC:
        return RigidTransform(u * q)
    pitch = axis.pitch if axis.joint == JointType.HELICAL else 0.0
    return se3_exp(screw_twist(u, axis.p_A, pitch) * q)


def manifold_pose(
    X_WA: RigidTransform, axis: ScrewAxis, X_WE0: RigidTransform, q: float
) -> RigidTransform:
    """M_a(q): the end-effector pose after moving the joint by ``q`` from the grasp pose."""
    return X_WA @ joint_motion_A(axis, q) @ X_WA.inverse() @ X_WE0


def grasp_offset(X_WP: RigidTransform, X_WE: RigidTransform) -> RigidTransform:
    """X_PE = X_WP⁻¹ · X_WE, the rigid grasp offset at grasp time."""
    return X_WP.inverse() @ X_WE


def waypoints(plan: ManifoldPlan, n: int) -> list[RigidTransform]:
    """τ* = {M_a(q_k)} for n + 1 equally spaced q_k in [0, q_goal] of ``plan``."""
    return [
        manifold_pose(plan.X_WA, plan.axis, plan.X_WE0, q)
        for q in np.linspace(0.0, plan.q_goal, n + 1)
    ]


def joint_coordinate(axis: ScrewAxis, X_AP0: RigidTransform, X_AP: RigidTransform) -> float:
    """The joint coordinate q that moved the primary from ``X_AP0`` to ``X_AP`` (both in A).

    Revolute and helical: the angle of the relative rotation about u. Prismatic: the
    displacement along v. Exact when the motion lies on the manifold; a projection otherwise.
    """
    u = np.asarray(axis.u_A, float)
    u = u / np.linalg.norm(u)
    if axis.joint == JointType.PRISMATIC:
        return float((X_AP.translation() - X_AP0.translation()) @ u)
    R_rel = X_AP.rotation().matrix() @ X_AP0.rotation().matrix().T
    return rotation_about(R_rel, u)


def min_jerk(s: float) -> float:
    """The minimum-jerk time scaling 10s³ − 15s⁴ + 6s⁵ on s ∈ [0, 1] (clamped)."""
    s = min(max(s, 0.0), 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s)


def plan_duration(q_goal: float, max_rate: float, min_duration: float) -> float:
    """Duration of a min-jerk traversal of |q_goal| whose peak rate is ``max_rate``.

    The min-jerk profile peaks at 1.875 × the average rate.
    """
    return max(min_duration, 1.875 * abs(q_goal) / max_rate)


def plan_coordinate(plan: ManifoldPlan, t: float, duration: float) -> float:
    """q(t) along ``plan`` (0 at ``plan.t_start``, ``plan.q_goal`` after ``duration``)."""
    if duration <= 0.0:
        return plan.q_goal
    return plan.q_goal * min_jerk((t - plan.t_start) / duration)
