"""Analytic 1-DoF constraint manifolds M_a(q) (RelAfford6D §3.3; docs/architecture.md).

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


def min_jerk(s):
    """The minimum-jerk time scaling 10s³ − 15s⁴ + 6s⁵ on s ∈ [0, 1] (clamped); ``s`` a
    number (a float back) or an array (elementwise)."""
    s = np.clip(s, 0.0, 1.0)
    out = s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
    return float(out) if np.ndim(out) == 0 else out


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


# A lifted part is left this far (rad) past the angle where its centre is straight above its
# hinge, on the side where gravity holds it open (against its stop).
STAY_OPEN_MARGIN = np.radians(8.0)
# Only for hinges within this angle (rad) of horizontal: about a vertical axis gravity does
# not turn the part.
STAY_OPEN_MAX_AXIS_TILT = np.radians(30.0)


def stay_open_target(
    axis: ScrewAxis,
    c_A: np.ndarray,
    q_target: float,
    up_A: np.ndarray,
    margin: float = STAY_OPEN_MARGIN,
) -> float:
    """The opening target for a part lifted about ``axis`` (in A) whose centre is at ``c_A``,
    extended past where the centre passes straight over the hinge by ``margin``, when
    ``q_target`` (≥ 0: opening) would release it on the side where it falls back shut.

    A lid opened by 80° and let go falls shut; a person opens it past vertical, where it rests
    open on its stop. ``up_A`` is the vertical in A. A close (``q_target`` < 0), a hinge far
    from horizontal, or a centre that opening does not raise keep ``q_target``."""
    u = np.asarray(axis.u_A, float)
    u = u / np.linalg.norm(u)
    up = np.asarray(up_A, float) / np.linalg.norm(up_A)
    if axis.joint != JointType.REVOLUTE or q_target <= 0.0:
        return q_target
    if abs(u @ up) > np.sin(STAY_OPEN_MAX_AXIS_TILT):
        return q_target
    r = np.asarray(c_A, float) - np.asarray(axis.p_A, float)
    r = r - (r @ u) * u  # the centre's lever, perpendicular to the axis
    # A hinge line estimated on the body's top edge lies below a lid's own pivot (its knuckles
    # are in the lid's plane): a centre seen above the line counts as level with it, so that
    # the estimate errs towards opening further, not towards letting the part fall back.
    rise = r @ up
    if rise > 0.0:
        r = r - rise * up
    if np.linalg.norm(r) < 1e-6 or np.cross(u, r) @ up <= 0.0:
        return q_target  # opening does not raise it
    # Angle q at which R(u, q) r points straight up (projected on the plane ⟂ u).
    up_perp = up - (up @ u) * u
    up_perp /= np.linalg.norm(up_perp)
    q_up = np.arctan2(np.cross(r, up_perp) @ u, r @ up_perp)
    q_up = q_up % (2 * np.pi)
    if q_up >= np.pi or q_target >= q_up + margin:
        return q_target
    return float(q_up + margin)
