"""The collision-free reach (planning/collision_free.py): RRT-Connect on Drake's checker."""

import functools

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from relafford_drake.config import ReachPlannerConfig, SequencerConfig
from relafford_drake.errors import PlanningError
from relafford_drake.graph import OrientedBox, PartObservation, RelationalGraph
from relafford_drake.planning.collision_free import (
    TABLE,
    BoxObstacle,
    ReachPlanner,
    perceived_obstacles,
    time_parameterize,
)
from relafford_drake.planning.grasp_ik import solve_pose_ik
from relafford_drake.planning.reach import ReachPlan, reach_command, with_transit
from relafford_drake.scenes.robots import add_robot, home_positions, make_robot_plant, robot_spec

SPEC = robot_spec("panda")
ADD_ROBOT = functools.partial(add_robot, spec=SPEC, actuate=False)
ROBOT, HANDLES = make_robot_plant(SPEC)
EE = HANDLES.ee_frame(ROBOT)
DOWN = RotationMatrix.MakeYRotation(np.pi)
# A wall between two hand positions either side of it.
WALL = BoxObstacle("wall", RigidTransform([0.55, 0.0, 0.2]), (0.4, 0.05, 0.4))


def _q(y: float) -> np.ndarray:
    return solve_pose_ik(ROBOT, EE, RigidTransform(DOWN, [0.55, y, 0.15]), home_positions(SPEC))


@pytest.fixture(scope="module")
def wall_planner():
    return ReachPlanner(ADD_ROBOT, [TABLE, WALL], ReachPlannerConfig())


def _dense(path, step=0.01):
    for q0, q1 in zip(path[:-1], path[1:], strict=True):
        n = max(2, int(np.ceil(np.linalg.norm(q1 - q0) / step)))
        for s in np.linspace(0.0, 1.0, n):
            yield q0 + s * (q1 - q0)


def test_a_path_around_an_obstacle_is_collision_free_at_every_interpolated_state(wall_planner):
    q_start, q_goal = _q(0.3), _q(-0.3)
    assert wall_planner.is_free(q_start) and wall_planner.is_free(q_goal)
    assert not wall_planner.edge_is_free(q_start, q_goal)  # the straight move hits the wall
    path = wall_planner.plan(q_start, q_goal)
    assert len(path) > 2
    assert np.allclose(path[0], q_start) and np.allclose(path[-1], q_goal)
    assert all(wall_planner.is_free(q) for q in _dense(path))
    # Timed within the limits, and still clear of the wall between the waypoints.
    speeds = np.full(ROBOT.num_positions(), 1.0)
    trajectory = time_parameterize(ROBOT, path, speeds, 2.0, wall_planner)
    times = np.linspace(0.0, trajectory.end_time(), 300)
    assert np.allclose(trajectory.value(0.0).ravel(), q_start, atol=1e-6)
    assert np.allclose(trajectory.value(trajectory.end_time()).ravel(), q_goal, atol=1e-6)
    assert all(wall_planner.is_free(trajectory.value(t).ravel()) for t in times)
    velocity = np.array([trajectory.EvalDerivative(t, 1).ravel() for t in times])
    assert np.max(np.abs(velocity)) <= 1.0 + 1e-2


def test_the_same_seed_gives_the_same_path(wall_planner):
    again = ReachPlanner(ADD_ROBOT, [TABLE, WALL], ReachPlannerConfig())
    a = wall_planner.plan(_q(0.3), _q(-0.3))
    b = again.plan(_q(0.3), _q(-0.3))
    assert len(a) == len(b) and all(np.allclose(x, y) for x, y in zip(a, b, strict=True))


def test_a_start_in_collision_is_refused_with_a_clear_error():
    # A box around the hand at the start configuration.
    q_start = _q(0.3)
    context = ROBOT.CreateDefaultContext()
    ROBOT.SetPositions(context, q_start)
    p = EE.CalcPoseInWorld(context).translation()
    block = BoxObstacle("block", RigidTransform(p + [0.0, 0.0, 0.05]), (0.15, 0.15, 0.15))
    planner = ReachPlanner(ADD_ROBOT, [TABLE, block], ReachPlannerConfig())
    with pytest.raises(PlanningError, match="start configuration is in collision"):
        planner.plan(q_start, _q(-0.3))


def test_no_path_in_the_time_limit_is_a_named_error():
    # Around the wall, but with no time to search.
    planner = ReachPlanner(ADD_ROBOT, [TABLE, WALL], ReachPlannerConfig(time_limit=1e-5))
    with pytest.raises(PlanningError, match="no collision-free reach"):
        planner.plan(_q(0.3), _q(-0.3))


def test_perceived_boxes_follow_the_live_part_poses():
    box = OrientedBox(RigidTransform([0.6, 0.0, 0.3]), np.array([0.3, 0.4, 0.5]))
    part = PartObservation("body", RigidTransform([0.6, 0.0, 0.3]), box, np.zeros((0, 3)))
    handle = PartObservation(
        "handle",
        RigidTransform([0.45, 0.1, 0.3]),
        OrientedBox(RigidTransform([0.45, 0.1, 0.3]), np.array([0.02, 0.03, 0.1])),
        np.zeros((0, 3)),
    )
    graph = RelationalGraph(
        topology=None, primary=handle, anchor=part, axis=None, X_WG=RigidTransform()
    )
    moved = RigidTransform([0.05, 0.0, 0.0])
    obstacles = perceived_obstacles(graph, X_WP=moved @ handle.X_WB, X_WA=part.X_WB)
    names = [o.name for o in obstacles]
    assert names == ["table", "anchor", "primary"]
    assert np.allclose(obstacles[1].X_WB.translation(), [0.6, 0.0, 0.3])
    assert np.allclose(obstacles[2].X_WB.translation(), [0.5, 0.1, 0.3])
    assert obstacles[1].size == pytest.approx((0.3, 0.4, 0.5))


def test_the_reach_command_follows_the_planned_transit(wall_planner):
    q_start, q_pre = _q(0.3), _q(-0.3)
    plan = ReachPlan(
        q_start=q_start,
        q_pre=q_pre,
        q_grasp=q_pre,
        T_transit=1.5,
        X_PG=RigidTransform(),
    )
    planned = with_transit(plan, ROBOT, wall_planner, SequencerConfig())
    assert planned.transit is not None and planned.transit_waypoints > 2
    T = planned.T_transit
    assert np.allclose(reach_command(planned, 0.0, 1.0), q_start, atol=1e-6)
    assert np.allclose(reach_command(planned, T, 1.0), q_pre, atol=1e-6)
    middle = [reach_command(planned, t, 1.0) for t in np.linspace(0.0, T, 50)]
    assert all(wall_planner.is_free(q) for q in middle)
    # The straight min-jerk transit (no planner) goes through the wall.
    assert not all(
        wall_planner.is_free(reach_command(plan, t, 1.0)) for t in np.linspace(0, 1.5, 50)
    )


def test_a_box_the_pre_grasp_is_inside_is_left_out_not_the_table():
    """A coarse perceived box around the pre-grasp (a toilet's box covering its lid) is where
    the hand must go: the planner leaves it out and plans among the rest."""
    q_start, q_goal = _q(0.3), _q(-0.3)
    context = ROBOT.CreateDefaultContext()
    ROBOT.SetPositions(context, q_goal)
    p = EE.CalcPoseInWorld(context).translation()
    around = BoxObstacle("anchor", RigidTransform(p), (0.3, 0.3, 0.3))
    planner = ReachPlanner(ADD_ROBOT, [TABLE, WALL, around], ReachPlannerConfig())
    assert not planner.is_free(q_goal)
    path = planner.plan(q_start, q_goal)
    assert planner.ignored == ("obstacle_2_anchor",)
    assert all(planner.is_free(q) for q in _dense(path))  # still clear of the wall
    assert not planner.edge_is_free(q_start, q_goal)
