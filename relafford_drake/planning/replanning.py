"""Manifold (re)planning: instantiate M_a from live poses over [q_done, q_target].

RelAfford6D re-instantiates the manifold when the anchor drifts more than a threshold. Because
the axis is held in the anchor frame A, a replan only needs the anchor's live pose, the hand's
current pose and the coordinate achieved so far (measured from the hand's motion relative to
the anchor, not from the plant).

Beyond the paper, the same relative motion refines the screw itself: the hand's poses in the
anchor frame while it holds the part trace the real joint, and :func:`refine_screw` fits an
axis to them (``kinematics/screw_fit.py``) for the replanner to compare with its plan's.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RotationMatrix

from relafford_drake.graph import JointType, ManifoldPlan, ScrewAxis
from relafford_drake.kinematics.manifolds import joint_coordinate, joint_motion_A, manifold_pose
from relafford_drake.kinematics.screw_fit import (
    direction_angle,
    fit_prismatic,
    fit_revolute,
    line_distance,
    path_residual,
)
from relafford_drake.planning.reach import path_command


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
    return pose_moved(plan.X_WA, X_WA_live, max_translation, max_rotation)


def without_turn_about_axis(plan: ManifoldPlan, X_WA_live: RigidTransform) -> RigidTransform:
    """The live anchor pose less its turn, since the plan, about the plan's own axis
    direction (swing–twist: the twist about the axis is dropped, the swing kept), about
    the live anchor's origin.

    For a part that turns on its own axis (a faucet's handle on its round column, a knob),
    the body's turn about that axis is all but invisible to registration (it jittered ±20°
    from frame to frame as the hand hid the spout), and the joint's coordinate, measured
    from the hand's turn relative to the anchor, took each jitter for progress (0.46 rad
    'achieved' with the handle unmoved), and each jitter past δ_R replanned the same arc
    (six times: the episode failed "unstable")."""
    u = plan.X_WA.rotation() @ np.asarray(plan.axis.u_A, float)
    turn = X_WA_live.rotation() @ plan.X_WA.rotation().inverse()
    q = turn.ToQuaternion()
    w, v = q.w(), np.array([q.x(), q.y(), q.z()])
    along = u * float(v @ u)
    norm = np.hypot(w, np.linalg.norm(along))
    if norm < 1e-9:  # a half-turn about a line square to the axis: no twist to drop
        return X_WA_live
    twist = RotationMatrix(Quaternion(w / norm, *(along / norm)))
    swing = turn @ twist.inverse()
    return RigidTransform(swing @ plan.X_WA.rotation(), X_WA_live.translation())


def pose_moved(
    X_before: RigidTransform, X_after: RigidTransform, max_translation: float, max_rotation: float
) -> bool:
    """Whether a pose moved more than ``max_translation`` (m) or turned more than
    ``max_rotation`` (rad) from ``X_before`` to ``X_after``."""
    dp = np.linalg.norm(X_after.translation() - X_before.translation())
    dR = (X_before.rotation().inverse() @ X_after.rotation()).ToAngleAxis().angle()
    return bool(dp > max_translation or abs(dR) > max_rotation)


def hand_turn(X_AE_grasp: RigidTransform, X_AE: RigidTransform) -> np.ndarray:
    """The hand's rotation since the grasp as a rotation vector (rad) in A's axes, from its
    poses ``X_AE_grasp`` and ``X_AE`` in A."""
    angle_axis = (X_AE.rotation() @ X_AE_grasp.rotation().inverse()).ToAngleAxis()
    return angle_axis.axis() * angle_axis.angle()


def arc_residual(
    axis: ScrewAxis, X_AE_grasp: RigidTransform, X_AE: RigidTransform, w_A: np.ndarray
) -> float:
    """How far (m) the hand at ``X_AE`` (in A) is from where turning about ``axis`` by the
    hand's turn ``w_A`` along it would have carried it from ``X_AE_grasp``: small when the
    part really turns about that line in the tracked frame, large when the frame itself slid
    (the hand then seems to turn, but not about any edge of the body)."""
    u = np.asarray(axis.u_A, float)
    q = float(np.asarray(w_A, float) @ (u / np.linalg.norm(u)))
    p = joint_motion_A(axis, q) @ X_AE_grasp.translation()
    return float(np.linalg.norm(X_AE.translation() - p))


def turning_axis(
    w_A: np.ndarray,
    axes: Sequence[ScrewAxis],
    min_rotation: float,
    max_angle: float,
) -> int | None:
    """Which of the revolute hypotheses ``axes`` (in A, each oriented to open) the held part
    turns about: the index of the one the hand's turn ``w_A`` (a rotation vector in A, rad:
    :func:`hand_turn`) lies within ``max_angle`` (rad) of, in its opening sense; None while
    the hand has turned less than ``min_rotation`` (rad), or about none of them.

    The hand's turn is the part's (the cup holds it) whatever the commanded arc: pulled up on
    a guessed edge, a lid rises about its real hinge and the drag moves the body instead,
    while the hand's rotation, unlike its position, does not depend on where the hinge line
    lies. Only the directions are compared; what matters is which edge, not where on it."""
    w = np.asarray(w_A, float)
    if np.linalg.norm(w) < min_rotation:
        return None
    w = w / np.linalg.norm(w)
    best, best_cos = None, np.cos(max_angle)
    for i, axis in enumerate(axes):
        u = np.asarray(axis.u_A, float)
        cos = float(w @ u) / np.linalg.norm(u)
        if cos >= best_cos:
            best, best_cos = i, cos
    return best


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
    axis: ScrewAxis | None = None,
) -> ManifoldPlan:
    """A new plan from the live anchor pose, over what remains of q_target; on ``axis`` (a
    refined screw, in A) instead of the plan's when given, the achieved coordinate then
    measured on it from the grasp."""
    if axis is not None:
        plan = replace(plan, axis=axis)
    q_done = achieved_coordinate(plan, X_WA_live, X_WE_live)
    return _next_plan(plan, X_WA_live, X_WE_live, q_target, q_done, t, plan.X_AE_grasp)


def return_plan(probe: ManifoldPlan, X_WE: RigidTransform, t: float) -> ManifoldPlan:
    """The straight move that undoes a probe's pull (``probe``: a prismatic plan along the
    pull, in the anchor frame where the probe began): from the hand at ``X_WE`` back along the
    pull by as far as the hand went along it, in that same frame (so back to where the hand
    was in the world, not on a body the pull moved)."""
    u = np.asarray(probe.axis.u_A, float)
    u = u / np.linalg.norm(u)
    pulled = float(
        u @ (probe.X_WA.inverse() @ X_WE).translation() - u @ probe.X_AE_grasp.translation()
    )
    back = ScrewAxis(JointType.PRISMATIC, -u, np.zeros(3))
    return ManifoldPlan(
        X_WA=probe.X_WA,
        axis=back,
        X_WE0=X_WE,
        q_goal=max(pulled, 0.0),
        q_offset=0.0,
        t_start=t,
        version=probe.version + 1,
        X_AE_grasp=probe.X_WA.inverse() @ X_WE,
    )


def resumed_plan(
    plan: ManifoldPlan,
    X_WA: RigidTransform,
    X_WE: RigidTransform,
    q_target: float,
    q_done: float,
    t: float,
) -> ManifoldPlan:
    """A plan for a new grasp of a part already moved by ``q_done`` (a regrasp): from the
    hand's pose ``X_WE`` over what remains of ``q_target``, on ``plan``'s axis. Its grasp
    reference is where this hand would have been with the joint at 0 (the hand's pose in A
    moved back by ``q_done``), so that :func:`achieved_coordinate` keeps counting the total."""
    X_AE_grasp = joint_motion_A(plan.axis, -q_done) @ (X_WA.inverse() @ X_WE)
    return _next_plan(plan, X_WA, X_WE, q_target, q_done, t, X_AE_grasp)


def _next_plan(plan, X_WA, X_WE, q_target, q_done, t, X_AE_grasp) -> ManifoldPlan:
    """The plan after ``plan`` on its axis: from the hand at ``X_WE`` (anchor at ``X_WA``) over
    ``q_target − q_done``, counting from ``q_done``, with the given grasp reference."""
    return ManifoldPlan(
        X_WA=X_WA,
        axis=plan.axis,
        X_WE0=X_WE,
        q_goal=q_target - q_done,
        q_offset=q_done,
        t_start=t,
        version=plan.version + 1,
        X_AE_grasp=X_AE_grasp,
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
            q = solve_pose_ik(robot, ee_frame, X, q, limit_margin=0.1, clear_table=True)
        except UnreachablePoseError:
            pass
        path.append(q)
    return tuple(path)


def path_posture(plan: ManifoldPlan, fraction: float) -> np.ndarray | None:
    """The planned joint configuration at ``fraction`` ∈ [0, 1] of the plan (linear between
    waypoints), or None when the plan has no joint path."""
    if not plan.q_path:
        return None
    return path_command(tuple(np.asarray(plan.q_path)), fraction)


# A turn of the hand counts as the lag of a point this far (m) from the tool's tip.
TURN_LAG_LEVER = 0.1


def hand_lag(plan: ManifoldPlan, q_commanded: float, X_WE_measured: RigidTransform) -> float:
    """How far (m) the hand is from where the plan commands it at total coordinate
    ``q_commanded`` (offset included): a stalled arm lags more and more behind its command.
    Its turn counts too, as the lag of a point ``TURN_LAG_LEVER`` from the tip: a knob or a
    faucet's handle turned on its own axis, the tool on the axis, leaves the tip where it
    was however far the hand lags its turn."""
    X_WE_commanded = manifold_pose(plan.X_WA, plan.axis, plan.X_WE0, q_commanded - plan.q_offset)
    shift = np.linalg.norm(X_WE_commanded.translation() - X_WE_measured.translation())
    turn = (X_WE_commanded.rotation().inverse() @ X_WE_measured.rotation()).ToAngleAxis().angle()
    return float(max(shift, TURN_LAG_LEVER * abs(turn)))


@dataclass(frozen=True)
class ScrewRefinement:
    """A screw fitted to the hand's motion and how it compares with the plan's axis."""

    # The fitted axis in A, oriented like the plan's (positive = the commanded sense).
    axis: ScrewAxis
    # The motion it was fitted on (rad or m) and the RMS distance (m) of the observed
    # positions from the fitted arc or line.
    motion: float
    residual: float
    # Angle (rad) between its direction and the plan's, and (revolute) how far its line is
    # from the plan's where the plan's passes the grasp (m; 0 for prismatic).
    angle: float
    distance: float
    # The RMS distance (m) of the same positions from the plan's own arc or line.
    plan_residual: float = 0.0


def refine_screw(
    axis: ScrewAxis,
    X_AE: Sequence[RigidTransform],
    commanded_sign: float = 1.0,
    twist: float | None = None,
) -> ScrewRefinement | None:
    """Fit ``axis.joint``'s screw to the hand poses ``X_AE`` (in A, the first one at the
    grasp) and compare it with ``axis``. The fit's direction is oriented so that the observed
    motion has ``commanded_sign`` (the sign of the commanded coordinate change: −1 for a
    close instruction); ``twist`` (rad) is how far the hand's orientation may lag the part's
    (``fit_revolute``'s ``rotation_sigma``; None trusts it exactly). The revolute point is the
    one nearest the plan's. None for a helical joint (its pitch is not refined) or fewer than
    3 poses."""
    if axis.joint == JointType.HELICAL or len(X_AE) < 3:
        return None
    sign = -1.0 if commanded_sign < 0 else 1.0
    u_plan = np.asarray(axis.u_A, float) / np.linalg.norm(axis.u_A)
    plan_residual = path_residual(axis.joint, u_plan, axis.p_A, X_AE)
    if axis.joint == JointType.PRISMATIC:
        fit = fit_prismatic(X_AE, u_prior=sign * u_plan)
        refined = ScrewAxis(JointType.PRISMATIC, sign * fit.u, np.asarray(axis.p_A, float))
        return ScrewRefinement(
            refined,
            fit.span,
            fit.position_residual,
            direction_angle(u_plan, refined.u_A),
            0.0,
            plan_residual,
        )
    fit = fit_revolute(X_AE, p_prior=axis.p_A, u_prior=sign * u_plan, rotation_sigma=twist)
    refined = ScrewAxis(JointType.REVOLUTE, sign * fit.u, fit.p)
    distance = line_distance(u_plan, axis.p_A, refined.u_A, refined.p_A, X_AE[0].translation())
    return ScrewRefinement(
        refined,
        fit.span,
        fit.position_residual,
        direction_angle(u_plan, refined.u_A),
        distance,
        plan_residual,
    )


@dataclass(frozen=True)
class ProbeResult:
    """What a probing pull found (beyond the paper): the joint the part moved on, the axis
    chosen for the rest of the motion (in A, oriented so that the probe's motion is positive)
    and where it came from."""

    joint: JointType
    axis: ScrewAxis
    # "perceived" (the graph's axis), "hypothesis N" (perception's N-th alternative), "none"
    # (the part did not move enough to tell, or turned about no axis perception proposed:
    # the perceived axis stands, and the online refinement fits the longer arc) or
    # "other joint" (the hand slid where a turn was expected, or turned where a slide was).
    source: str
    # How far the hand moved (m) and turned (deg) over the probe, and the direction it
    # turned about (in A; None for a slide).
    motion: float
    turn_deg: float
    turn_axis_A: np.ndarray | None = None


def probe_axis(
    samples_A: Sequence[RigidTransform],
    perceived: ScrewAxis,
    hypotheses: Sequence[ScrewAxis] = (),
    min_motion: float = 0.01,
    revolute_above_deg: float = 2.0,
    max_angle_deg: float = 25.0,
) -> ProbeResult:
    """The joint a probing pull moved (the hand's poses in the anchor frame A since the
    grasp, ``samples_A``, the pull straight back along the cup's axis): a turn of the hand
    of more than ``revolute_above_deg`` is a hinge, less a slide. Of a hinge, the direction
    the hand turned about decides which of the perceived axis and its ``hypotheses`` it is
    (signed: each is oriented so that a positive turn opens; within ``max_angle_deg``): a
    hinge on the opposite edge turns the hand the other way, one on a perpendicular edge
    about a perpendicular axis. The direction, not the amount: through a compliant cup the
    hand turns less than the part (2.6 degrees where a microwave door turned 7), and the
    curvature of a few centimetres of arc is millimetres, so the hinge's line is taken
    from the hypothesis chosen, not fitted. Under ``min_motion`` (m) it cannot tell."""
    p = np.array([X.translation() for X in samples_A])
    motion = float(np.max(np.linalg.norm(p - p[0], axis=1))) if len(p) else 0.0
    if len(samples_A) < 3 or motion < min_motion:
        return ProbeResult(perceived.joint, perceived, "none", motion, 0.0)
    turn = hand_turn(samples_A[0], samples_A[-1])
    turn_deg = float(np.degrees(np.linalg.norm(turn)))
    if turn_deg < revolute_above_deg:
        source = "none" if perceived.joint == JointType.PRISMATIC else "other joint"
        return ProbeResult(JointType.PRISMATIC, perceived, source, motion, turn_deg)
    w = turn / np.linalg.norm(turn)
    if perceived.joint != JointType.REVOLUTE:
        return ProbeResult(JointType.REVOLUTE, perceived, "other joint", motion, turn_deg, w)
    best = None
    for name, axis in [("perceived", perceived)] + [
        (f"hypothesis {k}", h) for k, h in enumerate(hypotheses)
    ]:
        angle = direction_angle(axis.u_A, w)
        if angle <= np.radians(max_angle_deg) and (best is None or angle < best[0]):
            best = (angle, name, axis)
    if best is None:
        return ProbeResult(JointType.REVOLUTE, perceived, "none", motion, turn_deg, w)
    return ProbeResult(JointType.REVOLUTE, best[2], best[1], motion, turn_deg, w)
