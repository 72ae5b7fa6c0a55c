"""search_grasp_configurations on the Panda's controller model: pre-grasp and grasp configurations
whose forward kinematics land on the (rolled) grasp, a followable door arc, and the named error
for a grasp out of reach."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from relafford_drake.errors import UnreachablePoseError
from relafford_drake.graph import JointType, ScrewAxis
from relafford_drake.kinematics.manifolds import manifold_pose
from relafford_drake.planning.grasp_ik import (
    TABLE_CLEARANCE,
    arm_bodies,
    search_grasp_configurations,
    solve_pose_ik,
)
from relafford_drake.scenes.robots import PANDA, make_robot_plant

PREGRASP = 0.10
POSITION_TOL = 0.002  # solve_pose_ik's default box half-width per axis (m)
ANGLE_TOL = 0.02  # and its orientation tolerance (rad)

# A vertical handle 62 cm in front of the robot, approached horizontally (z of G along +x,
# into the front face; x of G along the bar, up).
X_WG = RigidTransform(
    RotationMatrix(np.column_stack([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])),
    [0.62, -0.10, 0.50],
)
# Its door's hinge: vertical, 35 cm to the −y side, signed so +q swings the handle towards the
# robot (−x); the arc is 1 rad, as for the microwave. Of the planner's fixed-seed candidates the
# first with a grasp and pre-grasp solution follows only half of it; a later one all of it.
HINGE = ScrewAxis(JointType.REVOLUTE, np.array([0.0, 0.0, 1.0]), np.array([0.64, -0.45, 0.5]))
Q_ARC = 1.0


@pytest.fixture(scope="module")
def robot():
    plant, handles = make_robot_plant(PANDA)
    return plant, handles.ee_frame(plant)


def door_arc(X_WG_rolled: RigidTransform) -> list[RigidTransform]:
    """The sequencer's path: 8 manifold poses from 1/8 to all of the arc (anchor frame = W)."""
    fractions = np.linspace(0.125, 1.0, 8)
    return [manifold_pose(RigidTransform(), HINGE, X_WG_rolled, Q_ARC * s) for s in fractions]


def fk(plant, ee, q) -> RigidTransform:
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return ee.CalcPoseInWorld(context)


def assert_at(X_actual: RigidTransform, X_desired: RigidTransform):
    dp = X_actual.translation() - X_desired.translation()
    assert np.max(np.abs(dp)) <= POSITION_TOL + 1e-5, dp
    assert np.linalg.norm(dp) < 3.5e-3  # within the tolerance box: ≤ 2√3 mm
    angle = (X_desired.rotation().inverse() @ X_actual.rotation()).ToAngleAxis().angle()
    assert abs(angle) <= ANGLE_TOL + 1e-4 < np.radians(2.0), angle


def test_reachable_grasp_gives_pre_grasp_and_grasp_that_follow_the_arc(robot):
    plant, ee = robot
    asked = []

    def path_for(X):
        asked.append(X)
        return door_arc(X)

    _, q_pre, q_grasp, X_WGr = search_grasp_configurations(
        plant, ee, X_WG, PREGRASP, path_for, np.array(PANDA.q_home)
    )
    # The rolled grasp keeps the grasp point and the approach axis; only the roll is free.
    assert np.allclose(X_WGr.translation(), X_WG.translation(), atol=1e-12)
    z_G = X_WG.rotation().matrix()[:, 2]
    assert np.allclose(X_WGr.rotation().matrix()[:, 2], z_G, atol=1e-9)
    # Forward kinematics of the configurations: the grasp, and 10 cm back along −z of it.
    assert_at(fk(plant, ee, q_grasp), X_WGr)
    X_pre = fk(plant, ee, q_pre)
    assert_at(X_pre, X_WGr @ RigidTransform([0.0, 0.0, -PREGRASP]))
    assert np.linalg.norm(X_pre.translation() - (X_WG.translation() - PREGRASP * z_G)) < 3.5e-3
    # Within the margin-tightened joint limits.
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    for q in (q_pre, q_grasp):
        assert np.all(q >= lower) and np.all(q <= upper)
    # The returned roll is one whose arc was checked, and the arc can be chained from q_grasp
    # in small joint steps, every waypoint reached.
    assert any(X.IsExactlyEqualTo(X_WGr) for X in asked)
    q = q_grasp
    for k, X in enumerate(door_arc(X_WGr)):
        try:
            q_next = solve_pose_ik(plant, ee, X, q)
        except UnreachablePoseError:
            pytest.fail(f"arc waypoint {k} has no IK solution from the previous one")
        assert np.max(np.abs(q_next - q)) <= 0.5, k
        assert_at(fk(plant, ee, q_next), X)
        q = q_next
    # The end of the arc swung the handle towards the robot.
    assert fk(plant, ee, q).translation()[0] < X_WG.translation()[0] - 0.05


def test_grasp_out_of_reach_is_a_named_error(robot):
    plant, ee = robot
    far = RigidTransform(X_WG.rotation(), [2.6, -0.10, 0.50])  # 2 m beyond the handle

    def path_for(X):
        raise AssertionError("no path is asked for a grasp without an IK solution")

    with pytest.raises(UnreachablePoseError, match="grasp"):
        search_grasp_configurations(plant, ee, far, PREGRASP, path_for, np.array(PANDA.q_home))


def _pushed_up_into(z: float) -> RigidTransform:
    """The cup pushed up at 70° into a face 60 cm out and ``z`` high: a drop-down door held
    near the end of its opening, from below."""
    a = np.radians(70.0)
    z_G = np.array([-np.cos(a), 0.0, np.sin(a)])
    x_G = np.array([0.0, 1.0, 0.0])
    return RigidTransform(
        RotationMatrix(np.column_stack([x_G, np.cross(z_G, x_G), z_G])), [0.6, 0.0, z]
    )


def test_the_grasp_and_manifold_ik_keep_the_arm_off_the_table(robot):
    """Held low from below, the unconstrained IK puts the wrist on the table (a real oven
    door stalled there at 0.85 of 1.22 rad, the path "followed" by IK): the grasp search's
    IK keeps the arm's links above it, and a path point only reachable through the table is
    not followed."""
    plant, ee = robot
    home = np.asarray(PANDA.q_home)
    context = plant.CreateDefaultContext()

    def lowest(q):
        plant.SetPositions(context, q)
        return min(
            plant.EvalBodyPoseInWorld(context, b).translation()[2] for b in arm_bodies(plant, ee)
        )

    low = _pushed_up_into(0.30)
    assert lowest(solve_pose_ik(plant, ee, low, home, free_roll=True)) < TABLE_CLEARANCE
    with pytest.raises(UnreachablePoseError):
        solve_pose_ik(plant, ee, low, home, free_roll=True, clear_table=True)
    higher = _pushed_up_into(0.50)  # its pre-grasp 9 cm lower
    q = solve_pose_ik(plant, ee, higher, home, free_roll=True, clear_table=True)
    assert lowest(q) >= TABLE_CLEARANCE - 1e-3

    def path_for(X_rolled):  # on down to the low pose, at the grasp's roll
        return [RigidTransform(X_rolled.rotation(), low.translation())]

    followed, *_ = search_grasp_configurations(
        plant, ee, higher, PREGRASP, path_for, home, cone=0.0
    )
    assert followed == 0


def test_a_low_grasp_square_out_of_reach_is_taken_tilted_within_the_cone(robot):
    """A safe's handle 36 cm high and 52 cm out, approached horizontally: no square solution
    from any start, so the cup's axis turns (within the cone, inside the suction's 30°)."""
    plant, ee = robot
    X = RigidTransform(X_WG.rotation(), [0.516, 0.014, 0.363])
    home = np.asarray(PANDA.q_home)
    with pytest.raises(UnreachablePoseError):
        search_grasp_configurations(plant, ee, X, PREGRASP, lambda X: [], home, cone=0.0)
    _, q_pre, q_grasp, X_tilted = search_grasp_configurations(
        plant, ee, X, PREGRASP, lambda X: [], home
    )
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q_grasp)
    X_WE = ee.CalcPoseInWorld(context)
    assert np.allclose(X_WE.translation(), X.translation(), atol=3 * POSITION_TOL)
    z_E, z_G = X_WE.rotation().matrix()[:, 2], X.rotation().matrix()[:, 2]
    tilt = np.degrees(np.arccos(np.clip(z_E @ z_G, -1.0, 1.0)))
    assert 1.0 < tilt <= 15.0 + 0.5
    # The pre-grasp backs off along the tilted axis.
    plant.SetPositions(context, q_pre)
    back = X_WE.translation() - ee.CalcPoseInWorld(context).translation()
    assert np.allclose(back, PREGRASP * z_E, atol=0.01)


def test_a_grasp_over_a_hole_in_the_lid_gives_way_to_one_the_cup_can_seal_on():
    # A closed box's lid (20 × 16 cm, seen from above, 3 mm point spacing) with a round hole
    # 3 cm across at its centre: the surface-centre grasp sits over the hole, where the cup's
    # lip meets nothing; a grasp on the solid lid goes first, and the centre one stays last.
    from relafford_drake.graph import Action, AxisRule, Direction, Topology
    from relafford_drake.kinematics.axis_rules import estimate_axes
    from relafford_drake.perception.parts import observe_anchor, observe_part, seal_cover
    from relafford_drake.perception.relational import graph_with_axis

    xs, ys = np.meshgrid(np.arange(0.6, 0.8, 0.003), np.arange(-0.08, 0.08, 0.003))
    lid = np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, 0.2)])
    lid = lid[np.hypot(lid[:, 0] - 0.7, lid[:, 1]) > 0.015]
    walls = np.array([[x, y, z] for x in (0.6, 0.8) for y in np.arange(-0.08, 0.08, 0.005)
                      for z in np.arange(0.0, 0.19, 0.005)])  # fmt: skip
    topology = Topology(
        "box", "lid", "box body", Action.LIFT, JointType.REVOLUTE, AxisRule.SHARED_EDGE,
        Direction.OPEN, 1.4,
    )  # fmt: skip
    primary = observe_part("lid", lid)
    anchor = observe_anchor("box body", walls, primary, floor_z=0.0)
    axis, hypotheses = estimate_axes(topology.axis_rule, primary, anchor, topology.joint)
    graph = graph_with_axis(topology, primary, anchor, axis, hypotheses)
    centre = [X for X in graph.grasps if np.hypot(*(X.translation()[:2] - [0.7, 0.0])) < 0.01]
    assert centre and seal_cover(lid, centre[0]) == 0.0
    assert graph.grasps[-1] is centre[0]
    assert seal_cover(lid, graph.X_WG) == 1.0


def test_a_sash_set_back_behind_its_frames_centre_is_grasped_on_the_side_the_camera_saw():
    # A window's frame 12 cm deep (its front at x = 0.55, facing the robot) and the sash's
    # glass set back at x = 0.64, behind the frame's centre: the frame's face nearest the
    # sash is its back one, but the camera saw the sash from the front, and the cup goes
    # there: its axis points away from the camera, into the sash.
    from relafford_drake.graph import Action, AxisRule, Direction, Topology
    from relafford_drake.kinematics.axis_rules import estimate_axes
    from relafford_drake.perception.parts import observe_anchor, observe_part
    from relafford_drake.perception.relational import graph_with_axis

    rng = np.random.default_rng(0)
    n = 3000
    sash = np.column_stack(
        [rng.uniform(0.638, 0.642, n), rng.uniform(-0.25, 0.0, n), rng.uniform(0.45, 0.85, n)]
    )
    posts = [
        np.column_stack([rng.uniform(0.55, 0.67, n), np.full(n, y), rng.uniform(0.4, 0.9, n)])
        for y in (-0.3, 0.3)
    ]
    front = np.column_stack(
        [rng.uniform(0.548, 0.552, n), rng.uniform(-0.3, 0.3, n), rng.uniform(0.4, 0.9, n)]
    )
    frame = np.vstack([*posts, front[(front[:, 1] > 0.02) | (front[:, 2] < 0.43)]])
    topology = Topology(
        "window", "rotating window", "window frame", Action.ROTATE, JointType.REVOLUTE,
        AxisRule.FAR_EDGE_OF_FRONT, Direction.OPEN, 1.0,
    )  # fmt: skip
    primary = observe_part("rotating window", sash)
    anchor = observe_anchor("window frame", frame, primary, floor_z=0.4)
    axis, hypotheses = estimate_axes(topology.axis_rule, primary, anchor, topology.joint)
    camera = np.array([0.05, -0.6, 0.9])
    graph = graph_with_axis(topology, primary, anchor, axis, hypotheses, camera_W=camera)
    z = graph.X_WG.rotation().matrix()[:, 2]
    assert z @ (camera - graph.X_WG.translation()) < 0.0
    assert z[0] > 0.9  # into the sash, away from the robot
    # Without the camera the cup would come from behind the frame.
    blind = graph_with_axis(topology, primary, anchor, axis, hypotheses)
    assert blind.X_WG.rotation().matrix()[0, 2] < -0.9
