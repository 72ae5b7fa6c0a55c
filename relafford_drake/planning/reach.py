"""Reaching the grasp: joint-space plans for the transit, the approach and the release.

Pure functions on the robot's own model (no Drake systems): the Sequencer calls them and
publishes the joint commands they give.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.trajectories import Trajectory

from relafford_drake.config import SequencerConfig
from relafford_drake.errors import PlanningError, UnreachablePoseError
from relafford_drake.graph import ScrewAxis
from relafford_drake.kinematics.manifolds import manifold_pose, min_jerk
from relafford_drake.planning.collision_free import ReachPlanner, time_parameterize
from relafford_drake.planning.grasp_ik import search_grasp_configurations, solve_pose_ik


@dataclass(frozen=True)
class ReachPlan:
    """A min-jerk joint transit ``q_start → q_pre`` over ``T_transit`` s, then the approach
    ``q_pre → q_grasp``; ``X_PG`` is the (rolled) grasp frame in the primary part's frame."""

    q_start: np.ndarray
    q_pre: np.ndarray
    q_grasp: np.ndarray
    T_transit: float
    X_PG: RigidTransform
    # Fraction of the manifold's waypoints the grasp configuration was followed through by IK,
    # and which of the perceived grasp candidates it is for.
    followed: float = 1.0
    candidate: int = 0
    # The collision-free transit (``planning/collision_free.py``): a trajectory over
    # [0, T_transit] from q_start to q_pre and its planned waypoints; None: a straight
    # min-jerk move.
    transit: Trajectory | None = None
    transit_waypoints: int = 2


def plan_reach(
    robot: MultibodyPlant,
    ee_frame,
    X_WG: RigidTransform,
    X_WP: RigidTransform,
    X_WA: RigidTransform,
    axis: ScrewAxis,
    q_target: float,
    q_current: np.ndarray,
    config: SequencerConfig,
    samples: int = 8,
    planner: ReachPlanner | None = None,
) -> ReachPlan:
    """IK for a grasp configuration from which the arm can follow the perceived manifold
    (``axis`` in the anchor frame at ``X_WA``, over [0, ``q_target``]), and the transit to it:
    collision-free through ``planner`` when given, else a straight joint-space move.

    Raises UnreachablePoseError when the grasp has no IK solution, PlanningError when the
    planner finds no collision-free transit.
    """

    def path_for(X_WG_rolled):
        return [
            manifold_pose(X_WA, axis, X_WG_rolled, q_target * s)
            for s in np.linspace(1.0 / samples, 1.0, samples)
        ]

    q_current = np.asarray(q_current, float)
    followed, q_pre, q_grasp, X_WG_rolled = search_grasp_configurations(
        robot, ee_frame, X_WG, config.pregrasp_distance, path_for, q_current
    )
    # Min-jerk peak speed is 1.875× the mean: keep the peak at the transit speed.
    T = max(
        config.min_transit_time,
        1.875 * float(np.max(np.abs(q_pre - q_current))) / config.transit_speed,
    )
    plan = ReachPlan(
        q_start=q_current,
        q_pre=q_pre,
        q_grasp=q_grasp,
        T_transit=T,
        X_PG=X_WP.inverse() @ X_WG_rolled,
        followed=followed / samples,
    )
    return plan if planner is None else with_transit(plan, robot, planner, config)


def with_transit(
    plan: ReachPlan, robot: MultibodyPlant, planner: ReachPlanner, config: SequencerConfig
) -> ReachPlan:
    """``plan`` with its transit ``q_start → q_pre`` planned collision-free by ``planner``:
    unchanged when the straight joint-space move is free (its min-jerk timing), else the
    planned path time-parameterized within the transit speed and the planner's acceleration
    limit. Raises PlanningError when there is none."""
    path = planner.plan(plan.q_start, plan.q_pre)
    if len(path) == 2:  # the straight move is collision-free: the min-jerk transit as planned
        return plan
    speeds = np.minimum(np.abs(robot.GetVelocityUpperLimits()), config.transit_speed)
    transit = time_parameterize(robot, path, speeds, config.planner.acceleration_limit, planner)
    return replace(
        plan, transit=transit, transit_waypoints=len(path), T_transit=float(transit.end_time())
    )


def plan_reach_to_candidates(
    robot: MultibodyPlant,
    ee_frame,
    grasps: tuple[RigidTransform, ...],
    X_WP: RigidTransform,
    X_WA: RigidTransform,
    axis: ScrewAxis,
    q_target: float,
    q_current: np.ndarray,
    config: SequencerConfig,
    first: int = 0,
    planner: ReachPlanner | None = None,
) -> ReachPlan:
    """:func:`plan_reach` for the grasp candidates ``grasps[first:]`` in their order: the
    first whose configuration follows the whole manifold, else the one followed furthest (the
    earlier of equals); with ``planner``, of those the first whose transit it plans. Raises
    UnreachablePoseError when none has an IK solution, PlanningError when no transit."""
    plans, error = [], None
    for k in range(first, len(grasps)):
        try:
            plan = plan_reach(
                robot, ee_frame, grasps[k], X_WP, X_WA, axis, q_target, q_current, config
            )
        except UnreachablePoseError as e:
            error = error or e
            continue
        plans.append(replace(plan, candidate=k))
        if plan.followed >= 1.0:
            break
    if not plans:
        if error is None:
            raise UnreachablePoseError("no grasp candidate left to try")
        raise error
    # Followed furthest first (the earlier of equals); with a planner, the first whose
    # transit is collision-free.
    plans.sort(key=lambda p: -p.followed)
    if planner is None:
        return plans[0]
    failure = None
    for plan in plans:
        try:
            return with_transit(plan, robot, planner, config)
        except PlanningError as e:
            failure = failure or e
    raise failure


def reach_command(plan: ReachPlan, tau: float, approach_time: float) -> np.ndarray:
    """The joint command ``tau`` s into the reach: transit, then approach, then hold."""
    if tau <= plan.T_transit and plan.transit is not None:
        return plan.transit.value(tau).ravel()
    if tau <= plan.T_transit:
        return plan.q_start + min_jerk(tau / plan.T_transit) * (plan.q_pre - plan.q_start)
    s = min_jerk((tau - plan.T_transit) / approach_time)
    return plan.q_pre + s * (plan.q_grasp - plan.q_pre)


def plan_release(
    robot: MultibodyPlant,
    ee_frame,
    q_current: np.ndarray,
    distance: float,
    waypoints: int = 5,
    max_step: float = 0.5,
) -> tuple[np.ndarray, ...]:
    """Joint waypoints that back the tool ``distance`` straight out along its approach axis
    (−z of the end-effector frame), IK chained from ``q_current``. The path stops where a
    waypoint has no IK solution near the previous one (a back-off must never swing the arm
    to another IK branch); at worst it is just ``(q_current,)``."""
    q = np.asarray(q_current, float)
    context = robot.CreateDefaultContext()
    robot.SetPositions(context, q)
    X_WE = ee_frame.CalcPoseInWorld(context)
    path = [q]
    for s in np.linspace(1.0 / waypoints, 1.0, waypoints):
        X = X_WE @ RigidTransform([0.0, 0.0, -distance * s])
        try:
            q_next = solve_pose_ik(robot, ee_frame, X, path[-1], what="release", limit_margin=0.0)
        except UnreachablePoseError:
            break
        if np.max(np.abs(q_next - path[-1])) > max_step:
            break
        path.append(q_next)
    return tuple(path)


def path_command(path: tuple[np.ndarray, ...], s: float) -> np.ndarray:
    """The configuration at fraction ``s`` ∈ [0, 1] along a joint path (piecewise linear)."""
    if len(path) == 1:
        return path[0]
    x = min(max(s, 0.0), 1.0) * (len(path) - 1)
    k = min(int(x), len(path) - 2)
    return path[k] + (x - k) * (path[k + 1] - path[k])
