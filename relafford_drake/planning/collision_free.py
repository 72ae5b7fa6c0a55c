"""Collision-free reaching: OMPL's RRT-Connect in the arm's joint space, each state and edge
checked by Drake's ``SceneGraphCollisionChecker``, then shortcut (OMPL's path simplifier) and
time-parameterized within the arm's limits (Drake's ``Toppra``).

The world the planner checks against is what the robot knows without ground truth: its own
model, the table it is mounted on (the workcell, as a real robot's cell model has it: a slab
whose top is the base's plane, z = 0), and the perceived parts as boxes, the oriented boxes of
the relational graph moved to where the tracker last saw them. The true object geometry is
never used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Box
from pydrake.math import RigidTransform
from pydrake.multibody.optimization import CalcGridPointsOptions, Toppra
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import SpatialInertia
from pydrake.planning import (
    CollisionCheckerParams,
    RobotDiagramBuilder,
    SceneGraphCollisionChecker,
)
from pydrake.trajectories import PathParameterizedTrajectory, PiecewisePolynomial, Trajectory

from relafford_drake.config import ReachPlannerConfig
from relafford_drake.errors import PlanningError
from relafford_drake.graph import RelationalGraph


@dataclass(frozen=True)
class BoxObstacle:
    """A box the arm must keep clear of: its pose in W and full extents (m)."""

    name: str
    X_WB: RigidTransform
    size: tuple[float, float, float]


# The table the robot stands on, its top at the base's plane (z = 0): workcell knowledge.
TABLE = BoxObstacle("table", RigidTransform([0.6, 0.0, -0.05]), (2.4, 2.4, 0.1))


def perceived_obstacles(
    graph: RelationalGraph,
    X_WP: RigidTransform | None = None,
    X_WA: RigidTransform | None = None,
) -> list[BoxObstacle]:
    """The primary's and the anchor's perceived boxes, moved from where the graph saw the
    parts to their live poses ``X_WP``, ``X_WA`` (the tracker's) when given, and the table."""
    out = [TABLE]
    for name, part, X_live in (
        ("anchor", graph.anchor, X_WA),
        ("primary", graph.primary, X_WP),
    ):
        moved = RigidTransform() if X_live is None else X_live @ part.X_WB.inverse()
        size = tuple(float(max(e, 0.005)) for e in part.box.extents)
        out.append(BoxObstacle(name, moved @ part.box.X_WB, size))
    return out


class ReachPlanner:
    """RRT-Connect from OMPL between joint configurations of the arm among ``obstacles``
    (boxes); each state and edge is checked by SceneGraphCollisionChecker. ``add_robot(plant,
    parser)`` adds the robot's own model and returns its handles (``spec``, ``instance``,
    ``cup_instance``), as ``scenes.robots.add_robot`` does for a robot description.

    Raises PlanningError for a start in collision, a goal in collision with the table or
    the robot itself, and when no path is found within ``config.time_limit``. A perceived
    box the goal is inside is left out (``ignored``), for this planner's later plans too.
    """

    def __init__(
        self, add_robot, obstacles: list[BoxObstacle], config: ReachPlannerConfig, latency=None
    ):
        self._config = config
        self._latency = latency  # a LatencyLog: each plan's wall time as "reach_planning"
        builder = RobotDiagramBuilder(time_step=0.0)
        plant = builder.plant()
        handles = add_robot(plant, builder.parser())
        self._obstacle_bodies = []
        scene = plant.AddModelInstance("perceived_obstacles")
        for k, ob in enumerate(obstacles):
            body = plant.AddRigidBody(
                f"obstacle_{k}_{ob.name}", scene, SpatialInertia.SolidBoxWithMass(1.0, *ob.size)
            )
            plant.RegisterCollisionGeometry(
                body, RigidTransform(), Box(*ob.size), f"obstacle_{k}", _friction()
            )
            plant.WeldFrames(plant.world_frame(), body.body_frame(), ob.X_WB)
            self._obstacle_bodies.append(body)
        plant.Finalize()
        params = CollisionCheckerParams()
        params.model = builder.Build()
        params.robot_model_instances = list(handles.instances)
        params.edge_step_size = config.edge_step
        params.env_collision_padding = config.padding
        params.self_collision_padding = 0.0
        params.implicit_context_parallelism = _one_thread()
        self._checker = SceneGraphCollisionChecker(params)
        # The base stands on the table: that contact is the mount, not a collision.
        base = plant.GetBodyByName(handles.spec.base_link, handles.instance)
        self._robot_bodies = [
            plant.get_body(b) for m in handles.instances for b in plant.GetBodyIndices(m)
        ]
        self._checker.SetCollisionFilteredBetween(base, self._obstacle_bodies[0], True)
        self._lower = plant.GetPositionLowerLimits()
        self._upper = plant.GetPositionUpperLimits()
        self._n = plant.num_positions()
        self.obstacles = tuple(obstacles)
        # Obstacles left out because the pre-grasp was inside them (see plan()).
        self.ignored: tuple[str, ...] = ()

    def _obstacles_at(self, q: np.ndarray) -> list:
        """The perceived obstacle bodies (not the table) the arm is within the padding of."""
        clearance = self._checker.CalcRobotClearance(np.asarray(q, float), 0.1)
        near = {
            int(i)
            for i, d in zip(clearance.other_indices(), clearance.distances(), strict=True)
            if d <= self._config.padding
        }
        return [b for b in self._obstacle_bodies[1:] if int(b.index()) in near]

    def is_free(self, q: np.ndarray) -> bool:
        return bool(self._checker.CheckConfigCollisionFree(np.asarray(q, float)))

    def edge_is_free(self, q0: np.ndarray, q1: np.ndarray) -> bool:
        return bool(self._checker.CheckEdgeCollisionFree(np.asarray(q0, float), q1))

    def plan(self, q_start: np.ndarray, q_goal: np.ndarray) -> tuple[np.ndarray, ...]:
        """A collision-free joint path ``q_start → q_goal``, shortcut: its waypoints, start
        and goal included (just the two when the straight edge is free)."""
        q_start, q_goal = np.asarray(q_start, float), np.asarray(q_goal, float)
        if not self.is_free(q_start):
            raise PlanningError("the reach's start configuration is in collision")
        if not self.is_free(q_goal):
            # The perceived boxes are coarse: a body's box can swallow the space in front of
            # the part to be grasped (a toilet's box, tank included, covers its lid). A box
            # the pre-grasp itself is inside is where the hand must go; it is left out.
            inside = self._obstacles_at(q_goal)
            for body in inside:
                for robot_body in self._robot_bodies:
                    self._checker.SetCollisionFilteredBetween(robot_body, body, True)
            self.ignored = tuple(b.name() for b in inside)
            if not inside or not self.is_free(q_goal):
                raise PlanningError("the pre-grasp configuration is in collision")
        if self.edge_is_free(q_start, q_goal):
            return (q_start, q_goal)
        if self._latency is None:
            return self._rrt_connect(q_start, q_goal)
        with self._latency.time("reach_planning"):
            return self._rrt_connect(q_start, q_goal)

    def _rrt_connect(self, q_start, q_goal) -> tuple[np.ndarray, ...]:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou

        n = self._n
        ou.setLogLevel(ou.LogLevel.LOG_NONE)
        ou.RNG.setSeed(int(self._config.seed) + 1)  # OMPL reads 0 as "no seed"
        space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        for i in range(n):
            lo, hi = float(self._lower[i]), float(self._upper[i])
            if hi - lo < 1e-9:  # a joint the plan leaves alone (the fingers)
                lo, hi = lo - 1e-6, hi + 1e-6
            bounds.setLow(i, lo)
            bounds.setHigh(i, hi)
        space.setBounds(bounds)
        setup = og.SimpleSetup(space)
        checker = self._checker

        def valid(state) -> bool:
            return bool(checker.CheckConfigCollisionFree(np.array([state[i] for i in range(n)])))

        setup.setStateValidityChecker(valid)
        # OMPL checks edges at this fraction of the space's extent: the checker's step.
        extent = float(np.linalg.norm(self._upper - self._lower))
        setup.getSpaceInformation().setStateValidityCheckingResolution(
            min(0.5, self._config.edge_step / max(extent, 1e-9))
        )
        start, goal = space.allocState(), space.allocState()
        for i in range(n):
            start[i] = float(np.clip(q_start[i], bounds.low[i], bounds.high[i]))
            goal[i] = float(np.clip(q_goal[i], bounds.low[i], bounds.high[i]))
        setup.setStartAndGoalStates(start, goal)
        planner = og.RRTConnect(setup.getSpaceInformation())
        if self._config.range > 0:
            planner.setRange(float(self._config.range))
        setup.setPlanner(planner)
        solved = setup.solve(float(self._config.time_limit))
        if not solved or not setup.haveExactSolutionPath():
            raise PlanningError(
                f"RRT-Connect found no collision-free reach in {self._config.time_limit:g} s"
            )
        setup.simplifySolution()
        states = setup.getSolutionPath().getStates()
        path = [np.array([s[i] for i in range(n)]) for s in states]
        path[0], path[-1] = q_start, q_goal
        for a, b in zip(path[:-1], path[1:], strict=True):  # Drake's own check of each edge
            if not self.edge_is_free(a, b):
                raise PlanningError("the shortcut reach path is not collision-free")
        return tuple(path)


def time_parameterize(
    robot: MultibodyPlant,
    path: tuple[np.ndarray, ...],
    velocity_limits: np.ndarray,
    acceleration_limit: float,
    planner: ReachPlanner | None = None,
) -> Trajectory:
    """A trajectory through ``path``'s waypoints, rest to rest, within the joint velocity
    and acceleration limits (Toppra on a shape-preserving cubic through the waypoints).

    The cubic may cut a corner of the piecewise-linear path; with ``planner`` each sample is
    checked and, where one collides, the path is densified along its edges and fitted again.
    """
    path = [np.asarray(q, float) for q in path]
    v = np.asarray(velocity_limits, float)
    a = np.full(len(v), float(acceleration_limit))
    for _ in range(4):
        trajectory = _toppra(robot, path, v, a)
        if planner is None or all(
            planner.is_free(trajectory.value(t).ravel())
            for t in np.linspace(0.0, trajectory.end_time(), 60)
        ):
            return trajectory
        dense = [path[0]]
        for q0, q1 in zip(path[:-1], path[1:], strict=True):
            dense += [0.5 * (q0 + q1), q1]
        path = dense
    raise PlanningError("the time-parameterized reach leaves the collision-free path")


def _toppra(robot, path, v, a) -> Trajectory:
    steps = [np.linalg.norm(q1 - q0) for q0, q1 in zip(path[:-1], path[1:], strict=True)]
    keep = [0] + [k + 1 for k, d in enumerate(steps) if d > 1e-6]
    path = [path[k] for k in keep]
    if len(path) == 1:
        return PiecewisePolynomial(path[0].reshape(-1, 1))
    s = np.r_[
        0.0,
        np.cumsum([np.linalg.norm(q1 - q0) for q0, q1 in zip(path[:-1], path[1:], strict=True)]),
    ]
    samples = np.column_stack(path)
    if len(path) == 2:
        geometric = PiecewisePolynomial.FirstOrderHold(s, samples)
    else:
        geometric = PiecewisePolynomial.CubicShapePreserving(s, samples, True)
    grid = Toppra.CalcGridPoints(geometric, CalcGridPointsOptions())
    toppra = Toppra(geometric, robot, grid)
    # The fingers (limit 0 in the plan's speeds) may not move: a tiny limit, not zero.
    toppra.AddJointVelocityLimit(-np.maximum(v, 1e-3), np.maximum(v, 1e-3))
    toppra.AddJointAccelerationLimit(-a, a)
    scaling = toppra.SolvePathParameterization()
    if scaling is None:
        raise PlanningError("Toppra found no time parameterization of the reach")
    return PathParameterizedTrajectory(geometric, scaling)


def _friction():
    from pydrake.multibody.plant import CoulombFriction

    return CoulombFriction(0.5, 0.5)


def _one_thread():
    from pydrake.common import Parallelism

    return Parallelism(1)
