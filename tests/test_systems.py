"""Each LeafSystem alone: create it, fix its inputs, evaluate its outputs."""

from dataclasses import replace

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from relafford_drake.config import ReplannerConfig, TrajectoryConfig
from relafford_drake.graph import (
    Action,
    AxisRule,
    Direction,
    JointType,
    ManifoldPlan,
    ManifoldProgress,
    PerceptionState,
    Phase,
    ReplannerState,
    ScrewAxis,
    SequencerStatus,
    Topology,
    TrackedPoses,
    TrackerState,
)
from relafford_drake.scenes.hardware import (
    GravityCompensation,
    SuctionCup,
    can_seal_on_faces,
    suction_wrench,
)
from relafford_drake.scenes.robots import PANDA, make_robot_plant
from relafford_drake.scenes.scenario import SuctionConfig
from relafford_drake.systems.end_effector import EndEffectorPose
from relafford_drake.systems.manifold_trajectory_source import ManifoldTrajectorySource
from relafford_drake.systems.replanner import Replanner
from relafford_drake.systems.sequencer import JOINT_TRAJECTORY, Sequencer
from relafford_drake.systems.topology_source import TopologySource

TOPOLOGY = Topology(
    "microwave",
    "door handle",
    "microwave body",
    Action.ROTATE,
    JointType.REVOLUTE,
    AxisRule.FAR_EDGE_OF_FRONT,
    Direction.OPEN,
    1.0,
)


@pytest.fixture(scope="module")
def robot():
    return make_robot_plant(PANDA)


def test_topology_source_publishes_given_topology():
    system = TopologySource("", topology=TOPOLOGY)
    context = system.CreateDefaultContext()
    assert system.GetOutputPort("topology").Eval(context) == TOPOLOGY


def test_topology_source_reasons_about_the_instruction():
    system = TopologySource("open the microwave door")
    t = system.GetOutputPort("topology").Eval(system.CreateDefaultContext())
    assert (t.category, t.primary, t.anchor, t.joint) == (
        "microwave",
        "door handle",
        "microwave body",
        JointType.REVOLUTE,
    )


def test_end_effector_pose_is_forward_kinematics(robot):
    plant, handles = robot
    system = EndEffectorPose(plant, handles.ee_frame(plant))
    context = system.CreateDefaultContext()
    q = np.array(PANDA.q_home)
    system.GetInputPort("robot_state").FixValue(context, np.r_[q, np.zeros(9)])
    X = system.GetOutputPort("X_WE_measured").Eval(context)
    # Home: the cup points straight down in front of the robot.
    assert X.rotation().matrix()[:, 2] @ [0, 0, -1] > 0.999
    assert 0.2 < X.translation()[0] < 0.5


def test_gravity_compensation_cancels_gravity(robot):
    plant, _ = robot
    system = GravityCompensation(plant)
    context = system.CreateDefaultContext()
    system.get_input_port().FixValue(context, np.r_[PANDA.q_home, np.zeros(9)])
    tau = system.get_output_port().Eval(context)
    pc = plant.CreateDefaultContext()
    plant.SetPositions(pc, PANDA.q_home)
    assert np.allclose(tau, -plant.CalcGravityGeneralizedForces(pc))
    assert np.abs(tau[1]) > 1.0  # the shoulder carries the arm


def test_suction_seals_on_a_face_at_any_roll():
    (faces,) = [_cube(2).faces]
    cube = RigidTransform([0.5, 0.0, 0.211])  # its bottom face 1 mm above the tip
    tip = RigidTransform([0.5, 0.0, 0.2])
    assert can_seal_on_faces(tip, cube, faces, 0.005, 0.3)
    rolled = tip @ RigidTransform(RotationMatrix.MakeZRotation(2.0))
    assert can_seal_on_faces(rolled, cube, faces, 0.005, 0.3)  # a cup is axisymmetric
    assert not can_seal_on_faces(tip @ RigidTransform([0.05, 0, 0]), cube, faces, 0.005, 0.3)
    tilted = tip @ RigidTransform(RotationMatrix.MakeXRotation(0.5))
    assert not can_seal_on_faces(tilted, cube, faces, 0.005, 0.3)


def test_suction_wrench_pulls_back_and_is_zero_at_seal():
    params = SuctionConfig()
    X_WT = RigidTransform([0.5, 0.0, 0.2])
    X_WP = RigidTransform([0.52, 0.0, 0.2])
    X_TP = X_WT.inverse() @ X_WP
    zero = np.zeros(6)
    f, tau, _ = suction_wrench(X_WT, zero, X_WP, zero, X_TP, params)
    assert np.allclose(f, 0) and np.allclose(tau, 0)
    moved = RigidTransform([0.53, 0.0, 0.2])  # the part slid 1 cm away from the cup
    f, tau, p = suction_wrench(X_WT, zero, moved, zero, X_TP, params)
    assert np.allclose(f, [-params.k * 0.01, 0, 0]) and np.allclose(tau, 0)
    assert np.allclose(p, [0.51, 0.0, 0.2])


def _cube(body: int, half: float = 0.01):
    """A sealable cube of half-size ``half`` centred on body ``body``'s origin."""
    from scipy.spatial import ConvexHull

    from relafford_drake.scenes.hardware import SealableBody

    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    hull = ConvexHull(corners)
    faces = ((hull.equations[:, :3], hull.equations[:, 3]),)
    return SealableBody(body, faces, np.zeros(3), float(np.sqrt(3) * half), SuctionConfig())


def test_suction_cup_system_seals_holds_and_releases():
    from pydrake.multibody.math import SpatialVelocity
    from pydrake.multibody.tree import BodyIndex

    cup = SuctionCup(BodyIndex(1), RigidTransform(), [_cube(2)], period=0.01)
    context = cup.CreateDefaultContext()
    poses = [RigidTransform(), RigidTransform([0.5, 0, 0.2]), RigidTransform([0.5, 0, 0.3])]
    cup.GetInputPort("body_poses").FixValue(context, poses)
    cup.GetInputPort("body_spatial_velocities").FixValue(context, [SpatialVelocity.Zero()] * 3)
    cup.GetInputPort("command").FixValue(context, [1.0])

    def step():
        cup.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
        return cup.GetOutputPort("vacuum").Eval(context)[0]

    assert step() == 0.0  # 10 cm away: no seal
    poses[2] = RigidTransform([0.5, 0, 0.211])
    cup.GetInputPort("body_poses").FixValue(context, poses)
    assert step() == 1.0
    assert all(
        np.allclose(f.F_Bq_W.get_coeffs(), 0)
        for f in cup.GetOutputPort("spatial_forces").Eval(context)
    )
    poses[2] = RigidTransform([0.5, 0, 0.221])  # pulled 1 cm: a restoring pair of forces
    cup.GetInputPort("body_poses").FixValue(context, poses)
    on_part, on_cup = cup.GetOutputPort("spatial_forces").Eval(context)
    assert on_part.F_Bq_W.translational()[2] < 0 < on_cup.F_Bq_W.translational()[2]
    poses[2] = RigidTransform([0.5, 0, 0.301])  # pulled 9 cm: the seal tears
    cup.GetInputPort("body_poses").FixValue(context, poses)
    assert step() == 0.0
    poses[2] = RigidTransform([0.5, 0, 0.211])
    cup.GetInputPort("body_poses").FixValue(context, poses)
    assert step() == 0.0  # stays off until the command is released
    cup.GetInputPort("command").FixValue(context, [0.0])
    assert step() == 0.0
    cup.GetInputPort("command").FixValue(context, [1.0])
    assert step() == 1.0


def test_suction_cup_passes_other_forces_on_to_the_plant():
    from pydrake.multibody.math import SpatialForce, SpatialVelocity
    from pydrake.multibody.plant import ExternallyAppliedSpatialForce
    from pydrake.multibody.tree import BodyIndex

    cup = SuctionCup(BodyIndex(1), RigidTransform(), [_cube(2)], period=0.01)
    context = cup.CreateDefaultContext()
    poses = [RigidTransform(), RigidTransform([0.5, 0, 0.2]), RigidTransform([0.5, 0, 0.211])]
    cup.GetInputPort("body_poses").FixValue(context, poses)
    cup.GetInputPort("body_spatial_velocities").FixValue(context, [SpatialVelocity.Zero()] * 3)
    cup.GetInputPort("command").FixValue(context, [1.0])
    forces = cup.GetOutputPort("spatial_forces")
    assert forces.Eval(context) == []  # unconnected: none
    push = ExternallyAppliedSpatialForce()
    push.body_index = BodyIndex(2)
    push.F_Bq_W = SpatialForce(np.zeros(3), np.array([3.0, 0, 0]))
    cup.GetInputPort("other_forces").FixValue(context, [push])
    (only,) = forces.Eval(context)  # not sealed: the push alone
    assert np.allclose(only.F_Bq_W.translational(), [3.0, 0, 0])
    cup.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
    on_part, on_cup, pushed = forces.Eval(context)  # sealed: the cup's pair, then the push
    assert int(on_part.body_index) == 2 and int(on_cup.body_index) == 1
    assert np.allclose(pushed.F_Bq_W.translational(), [3.0, 0, 0])


def _plan(t_start=0.0, q_goal=1.0):
    axis = ScrewAxis(JointType.REVOLUTE, np.array([0, 0, 1.0]), np.array([0, 0.3, 0]))
    return ManifoldPlan(
        RigidTransform([1, 0, 0]), axis, RigidTransform([0.7, 0.0, 0.2]), q_goal, 0.0, t_start, 0
    )


def test_manifold_trajectory_source_follows_min_jerk():
    system = ManifoldTrajectorySource(
        np.array(PANDA.q_home), TrajectoryConfig(revolute_rate=0.5, prismatic_rate=0.1)
    )
    context = system.CreateDefaultContext()
    plan = _plan()
    system.GetInputPort("manifold_plan").FixValue(context, plan)
    T = system.duration(plan)
    assert abs(T - 1.875 * 1.0 / 0.5) < 1e-12
    context.SetTime(0.0)
    assert np.allclose(
        system.GetOutputPort("X_WE_desired").Eval(context).translation(), [0.7, 0, 0.2]
    )
    context.SetTime(T + 1.0)
    progress = system.GetOutputPort("progress").Eval(context)
    assert progress.q_commanded == pytest.approx(1.0) and progress.done
    X_end = system.GetOutputPort("X_WE_desired").Eval(context)
    # Radius about the axis at (1, 0.3) is preserved.
    r0 = np.hypot(0.7 - 1.0, 0.0 - 0.3)
    assert np.hypot(X_end.translation()[0] - 1.0, X_end.translation()[1] - 0.3) == pytest.approx(r0)


def _graph_state(hypotheses=()):
    from relafford_drake.graph import OrientedBox, PartObservation, RelationalGraph

    box = OrientedBox(RigidTransform([1, 0, 0]), np.array([0.4, 0.5, 0.3]))
    part = PartObservation("p", RigidTransform([0.7, 0, 0.2]), box, np.zeros((0, 3)))
    anchor = PartObservation("a", RigidTransform([1, 0, 0]), box, np.zeros((0, 3)))
    graph = RelationalGraph(
        TOPOLOGY,
        part,
        anchor,
        _plan().axis,
        RigidTransform([0.7, 0, 0.2]),
        axis_hypotheses=tuple(hypotheses),
    )
    return PerceptionState(graph=graph)


def test_replanner_plans_at_execute_and_replans_when_anchor_moves(robot):
    plant, handles = robot
    system = Replanner(
        0.1, plant, handles.ee_frame(plant), ReplannerConfig(probe=False, max_translation=0.05)
    )
    context = system.CreateDefaultContext()
    system.GetInputPort("robot_state").FixValue(context, np.r_[PANDA.q_home, np.zeros(9)])
    system.GetInputPort("perception").FixValue(context, _graph_state())
    poses = TrackedPoses(0.0, RigidTransform([0.7, 0, 0.2]), RigidTransform([1, 0, 0]), True, True)
    system.GetInputPort("tracked_poses").FixValue(context, TrackerState(poses=poses))
    system.GetInputPort("X_WE_measured").FixValue(context, RigidTransform([0.7, 0, 0.2]))
    system.GetInputPort("sequencer_status").FixValue(context, SequencerStatus(Phase.REACH))
    system.GetInputPort("manifold_progress").FixValue(context, ManifoldProgress())

    def step():
        state = context.get_mutable_state()
        system.CalcForcedUnrestrictedUpdate(context, state)
        status = system.GetOutputPort("replanner_status").Eval(context)
        plan = system.GetOutputPort("manifold_plan").Eval(context)
        assert (plan is None) == (status.plan is None)
        assert plan is None or plan.version == status.plan.version
        return status

    assert step().plan is None  # nothing before execution
    system.GetInputPort("sequencer_status").FixValue(context, SequencerStatus(Phase.EXECUTE))
    first = step()
    assert first.plan.version == 0 and first.replans == 0
    assert step().plan.version == 0  # anchor still: no replan
    moved = TrackedPoses(
        0.5, RigidTransform([0.7, 0.08, 0.2]), RigidTransform([1, 0.08, 0]), True, True
    )
    system.GetInputPort("tracked_poses").FixValue(context, TrackerState(poses=moved))
    system.GetInputPort("X_WE_measured").FixValue(context, RigidTransform([0.7, 0.08, 0.2]))
    context.SetTime(0.5)
    second = step()
    assert second.replans == 1 and second.plan.version == 1
    assert second.plan.X_WA.translation()[1] == pytest.approx(0.08)
    assert second.plan.q_goal == pytest.approx(TOPOLOGY.q_target)  # nothing achieved yet
    # The traversal ends with the hand where its command left it, the joint short of the
    # target (measured against the anchor): plan the remainder again, twice at most. (A hand
    # far behind its command there is a stall instead.)
    system.GetInputPort("manifold_progress").FixValue(context, ManifoldProgress(0.0, 1.0))
    third = step()
    assert third.completions == 1 and third.plan.version == 2 and third.replans == 1
    assert step().completions == 2
    assert step().completions == 2  # no more


class _HandAtTime(LeafSystem):
    """X_WE moving with time: an output that Drake recomputes into the same cached value."""

    def __init__(self):
        super().__init__()
        self.DeclareAbstractOutputPort(
            "X_WE", lambda: AbstractValue.Make(RigidTransform()), self._calc
        )

    def _calc(self, context, output):
        output.set_value(RigidTransform([0.7, 0.16 * context.get_time(), 0.2]))


def test_replanner_keeps_the_hand_pose_it_planned_from(robot):
    """The plan stores X_WE0, the hand where it began; the input it came from is a view of
    another system's output cache, which the next evaluation rewrites in place. (Abstract
    states are shared when Drake copies them: graph.SharedWhenCopied.)"""
    plant, handles = robot
    builder = DiagramBuilder()
    system = builder.AddSystem(
        Replanner(0.1, plant, handles.ee_frame(plant), ReplannerConfig(probe=False))
    )
    hand = builder.AddSystem(_HandAtTime())
    builder.Connect(hand.get_output_port(), system.GetInputPort("X_WE_measured"))
    for name in ("robot_state", "perception", "tracked_poses", "sequencer_status"):
        builder.ExportInput(system.GetInputPort(name), name)
    builder.ExportInput(system.GetInputPort("manifold_progress"), "manifold_progress")
    diagram = builder.Build()
    root = diagram.CreateDefaultContext()
    diagram.GetInputPort("robot_state").FixValue(root, np.r_[PANDA.q_home, np.zeros(9)])
    diagram.GetInputPort("perception").FixValue(root, _graph_state())
    poses = TrackedPoses(0.0, RigidTransform([0.7, 0, 0.2]), RigidTransform([1, 0, 0]), True, True)
    diagram.GetInputPort("tracked_poses").FixValue(root, TrackerState(poses=poses))
    diagram.GetInputPort("sequencer_status").FixValue(root, SequencerStatus(Phase.EXECUTE))
    diagram.GetInputPort("manifold_progress").FixValue(root, ManifoldProgress())
    context = system.GetMyMutableContextFromRoot(root)
    system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
    plan = system.GetOutputPort("replanner_status").Eval(context).plan
    assert plan.X_WE0.translation() == pytest.approx([0.7, 0, 0.2])
    root.SetTime(0.5)
    hand.get_output_port().Eval(hand.GetMyContextFromRoot(root))  # the cache is rewritten
    assert plan.X_WE0.translation() == pytest.approx([0.7, 0, 0.2])


def test_sequencer_fails_with_perception_reason(robot):
    plant, handles = robot
    system = Sequencer(plant, handles.ee_frame(plant), period=0.01)
    context = system.CreateDefaultContext()
    system.GetInputPort("perception").FixValue(
        context, PerceptionState(failure="perception_failed: part 'door handle' not found")
    )
    system.GetInputPort("tracked_poses").FixValue(context, TrackerState())
    system.GetInputPort("robot_state").FixValue(context, np.r_[PANDA.q_home, np.zeros(9)])
    system.GetInputPort("vacuum").FixValue(context, [0.0])
    system.GetInputPort("replanner_status").FixValue(context, ReplannerState())
    system.GetInputPort("manifold_progress").FixValue(context, ManifoldProgress())
    system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
    status = system.GetOutputPort("status").Eval(context)
    assert status.phase == Phase.FAILED
    assert status.failure.startswith("perception_failed")
    assert [p["phase"] for p in status.log] == ["perceive", "failed"]
    assert system.GetOutputPort("suction_command").Eval(context)[0] == 0.0
    # The arm holds where it is, in joint space.
    assert system.GetOutputPort("control_mode").Eval(context) == JOINT_TRAJECTORY
    assert np.allclose(system.GetOutputPort("q_desired").Eval(context), PANDA.q_home)


def test_guided_differential_ik_moves_towards_target_and_follows_robot_state(robot):
    from pydrake.multibody.inverse_kinematics import DifferentialInverseKinematicsParameters

    from relafford_drake.systems.differential_ik import GuidedDifferentialIK

    plant, handles = robot
    ee = handles.ee_frame(plant)
    n = plant.num_positions()
    params = DifferentialInverseKinematicsParameters(n, n)
    params.set_joint_centering_gain(np.eye(n))
    system = GuidedDifferentialIK(plant, ee, 0.01, params)
    context = system.CreateDefaultContext()
    q0 = np.array(PANDA.q_home)
    pc = plant.CreateDefaultContext()
    plant.SetPositions(pc, q0)
    X0 = ee.CalcPoseInWorld(pc)
    target = RigidTransform(X0.rotation(), X0.translation() + [0.0, 0.0, 0.05])
    system.GetInputPort("X_WE_desired").FixValue(context, target)
    system.GetInputPort("q_nominal").FixValue(context, q0)
    system.GetInputPort("robot_state").FixValue(context, np.r_[q0, np.zeros(n)])
    system.GetInputPort("use_robot_state").FixValue(context, True)
    system.CalcForcedDiscreteVariableUpdate(context, context.get_mutable_discrete_state())
    q1 = system.GetOutputPort("joint_positions").Eval(context)
    plant.SetPositions(pc, q1)
    dz = ee.CalcPoseInWorld(pc).translation()[2] - X0.translation()[2]
    assert 0.0 < dz <= 0.05 + 1e-9  # one step up towards the target, never past it
    # Integrating from its own state, it keeps going.
    system.GetInputPort("use_robot_state").FixValue(context, False)
    for _ in range(50):
        system.CalcForcedDiscreteVariableUpdate(context, context.get_mutable_discrete_state())
    plant.SetPositions(pc, system.GetOutputPort("joint_positions").Eval(context))
    assert np.linalg.norm(ee.CalcPoseInWorld(pc).translation() - target.translation()) < 1e-3


def test_joint_path_follows_the_manifold(robot):
    from relafford_drake.planning.replanning import initial_plan, joint_path, path_posture

    plant, handles = robot
    ee = handles.ee_frame(plant)
    pc = plant.CreateDefaultContext()
    q0 = np.array(PANDA.q_home)
    plant.SetPositions(pc, q0)
    X_WE0 = ee.CalcPoseInWorld(pc)
    # A drawer-like pull of 10 cm straight back towards the robot.
    axis = ScrewAxis(JointType.PRISMATIC, np.array([-1.0, 0, 0]), np.zeros(3))
    plan = initial_plan(RigidTransform(), axis, X_WE0, 0.10, 0.0)
    path = joint_path(plant, ee, plan, q0, n=4)
    assert len(path) == 5 and np.allclose(path[0], q0)
    for k, q in enumerate(path):
        plant.SetPositions(pc, q)
        p = ee.CalcPoseInWorld(pc).translation()
        assert np.allclose(p, X_WE0.translation() + [-0.025 * k, 0, 0], atol=3e-3)
    from dataclasses import replace

    planned = replace(plan, q_path=path)
    assert np.allclose(path_posture(planned, 0.5), path[2])
    assert np.allclose(path_posture(planned, 0.125), 0.5 * (path[0] + path[1]))
    assert path_posture(plan, 0.5) is None


def _executing_replanner(robot, config, hypotheses=()):
    """A Replanner in execution, the anchor at X_WA and the hand grasped at X_WE0 (tracked),
    perception's axis hypotheses ``hypotheses``; returns (system, context, X_WA, X_WE0)."""
    plant, handles = robot
    system = Replanner(0.1, plant, handles.ee_frame(plant), config)
    context = system.CreateDefaultContext()
    system.GetInputPort("robot_state").FixValue(context, np.r_[PANDA.q_home, np.zeros(9)])
    system.GetInputPort("perception").FixValue(context, _graph_state(hypotheses))
    X_WA, X_WE0 = RigidTransform([1, 0, 0]), RigidTransform([0.7, 0, 0.2])
    poses = TrackedPoses(0.0, X_WE0, X_WA, True, True)
    system.GetInputPort("tracked_poses").FixValue(context, TrackerState(poses=poses))
    system.GetInputPort("sequencer_status").FixValue(context, SequencerStatus(Phase.EXECUTE))
    return system, context, X_WA, X_WE0


def _replanner_on_arc(robot, config, true_axis, q_steps, hypotheses=()):
    """A Replanner in execution whose hand turns about ``true_axis`` (in A) by each q of
    ``q_steps``, one update each; returns the status after every update."""
    from relafford_drake.kinematics.manifolds import manifold_pose

    system, context, X_WA, X_WE0 = _executing_replanner(robot, config, hypotheses)
    statuses = []
    for k, q in enumerate(q_steps):
        context.SetTime(0.1 * k)
        system.GetInputPort("X_WE_measured").FixValue(
            context, manifold_pose(X_WA, true_axis, X_WE0, q)
        )
        # The command runs with the hand (no stall) and is not done.
        system.GetInputPort("manifold_progress").FixValue(context, ManifoldProgress(q, 0.5))
        system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
        statuses.append(system.GetOutputPort("replanner_status").Eval(context))
    return statuses


def test_replanner_refines_the_axis_from_the_hands_motion(robot):
    from relafford_drake.kinematics.manifolds import joint_coordinate
    from relafford_drake.kinematics.screw_fit import direction_angle, line_distance

    # The plan's hinge (u = z through (0, 0.3) in A) is 10 cm and 5 degrees off the true one.
    tilt = np.radians(5.0)
    u_true = np.array([np.sin(tilt), 0.0, np.cos(tilt)])
    true_axis = ScrewAxis(JointType.REVOLUTE, u_true, np.array([-0.06, 0.38, 0]))
    plan_axis = _plan().axis
    grasp_A = np.array([-0.3, 0.0, 0.2])
    assert line_distance(plan_axis.u_A, plan_axis.p_A, true_axis.u_A, true_axis.p_A, grasp_A) > 0.09
    q_steps = np.radians(np.arange(0.0, 21.0, 1.0))  # 1 degree per update
    statuses = _replanner_on_arc(robot, ReplannerConfig(probe=False), true_axis, q_steps)
    refined_at = next(k for k, s in enumerate(statuses) if s.refinements)
    # Past 8 degrees, the third consecutive fit that departs from the plan (8, 9, 10).
    assert np.degrees(q_steps[refined_at]) == pytest.approx(10.0)
    assert [s.refine_votes for s in statuses[7:11]] == [0, 1, 2, 0]
    last = statuses[-1]
    assert last.refinements == 1 and last.replans == 0 and last.completions == 0
    plan = last.plan
    assert plan.version == 1 and plan.axis is last.refined_axis
    assert np.degrees(direction_angle(plan.axis.u_A, u_true)) < 1e-6
    assert line_distance(plan.axis.u_A, plan.axis.p_A, u_true, true_axis.p_A, grasp_A) < 1e-6
    # The point nearest the plan's, and the anchor pose it was fitted in.
    p_plan = plan_axis.p_A
    foot = true_axis.p_A + ((p_plan - true_axis.p_A) @ u_true) * u_true
    assert np.allclose(plan.axis.p_A, foot, atol=1e-6)
    assert last.X_WA_refined.IsExactlyEqualTo(RigidTransform([1, 0, 0]))
    # The remainder: from where the hand was, the coordinate measured on the refined axis.
    assert plan.q_offset == pytest.approx(np.radians(10.0), abs=1e-6)
    assert plan.q_offset + plan.q_goal == pytest.approx(TOPOLOGY.q_target)
    # The achieved coordinate is measured on the refined axis (the plan's would say less).
    assert last.q_achieved == pytest.approx(q_steps[-1], abs=1e-4)
    X_AE0, X_AE = last.hand_samples[0], last.hand_samples[-1]
    assert q_steps[-1] - joint_coordinate(plan_axis, X_AE0, X_AE) > 1e-3
    assert len(last.hand_samples) == len(q_steps)


def test_replanner_keeps_a_right_axis_and_refines_nothing_when_disabled(robot):
    right = _replanner_on_arc(
        robot, ReplannerConfig(probe=False), _plan().axis, np.radians(np.arange(20.0))
    )
    assert right[-1].refinements == 0 and right[-1].plan.version == 0
    off = ScrewAxis(JointType.REVOLUTE, np.array([0, 0, 1.0]), np.array([-0.06, 0.38, 0]))
    steps = np.radians(np.arange(20.0))
    for config in (
        ReplannerConfig(probe=False, enabled=False),
        ReplannerConfig(probe=False, max_refinements=0),
    ):
        last = _replanner_on_arc(robot, config, off, steps)[-1]
        assert last.refinements == 0 and last.refined_axis is None and last.plan.version == 0


# A lid's other hinge hypotheses (in A): an edge along y, 25 cm below the hand's grasp, and
# the one opposite the plan's (vertical, through (0, -0.3)), each oriented to open.
LID_EDGE = ScrewAxis(JointType.REVOLUTE, np.array([0, -1.0, 0]), np.array([0.1, 0, 0.2]))
OPPOSITE = ScrewAxis(JointType.REVOLUTE, np.array([0, 0, -1.0]), np.array([0, -0.3, 0]))


def test_replanner_switches_to_the_hypothesis_the_held_part_turns_about(robot):
    q_steps = np.radians(np.arange(0.0, 16.0, 1.0))  # 1 degree per update
    # (Here the anchor is not dragged; the switch waits for a drag by default, below.)
    statuses = _replanner_on_arc(
        robot,
        ReplannerConfig(probe=False, hypothesis_anchor_moved=0.0),
        LID_EDGE,
        q_steps,
        hypotheses=(OPPOSITE, LID_EDGE),
    )
    switched_at = next(k for k, s in enumerate(statuses) if s.axis_switches)
    # Past 3 degrees, the third consecutive update that sees the turn about it (3, 4, 5).
    assert np.degrees(q_steps[switched_at]) == pytest.approx(5.0)
    assert [s.hypothesis_votes for s in statuses[2:6]] == [0, 1, 2, 0]
    last = statuses[-1]
    assert last.axis_switches == 1 and last.hypothesis == 2 and last.replans == 0
    for axis in (last.plan.axis, last.refined_axis):
        assert np.allclose(axis.u_A, LID_EDGE.u_A) and np.allclose(axis.p_A, LID_EDGE.p_A)
    # From where the hand was, the coordinate measured on the new axis; no refinement after.
    assert last.plan.q_offset == pytest.approx(np.radians(5.0), abs=1e-6)
    assert last.q_achieved == pytest.approx(q_steps[-1], abs=1e-4)
    assert last.refinements == 0
    # With the body where it was at the grasp, a turn about another axis is not trusted...
    kept = _replanner_on_arc(
        robot, ReplannerConfig(probe=False), LID_EDGE, q_steps, hypotheses=(OPPOSITE, LID_EDGE)
    )
    assert kept[-1].axis_switches == 0
    # ... until the pull has dragged it 1.5 cm (2 mm per update here: the eighth update).
    from relafford_drake.kinematics.manifolds import manifold_pose

    system, context, X_WA, X_WE0 = _executing_replanner(
        robot, ReplannerConfig(probe=False), (OPPOSITE, LID_EDGE)
    )
    seen = []
    for k, q in enumerate(q_steps):
        X_WA_k = RigidTransform([1.0, 0.002 * k, 0.0])
        X_WE_k = manifold_pose(X_WA_k, LID_EDGE, X_WA_k @ X_WA.inverse() @ X_WE0, q)
        poses = TrackedPoses(0.1 * k, X_WE_k, X_WA_k, True, True)
        system.GetInputPort("tracked_poses").FixValue(context, TrackerState(poses=poses))
        system.GetInputPort("X_WE_measured").FixValue(context, X_WE_k)
        system.GetInputPort("manifold_progress").FixValue(context, ManifoldProgress(q, 0.5))
        context.SetTime(0.1 * k)
        system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
        seen.append(system.GetOutputPort("replanner_status").Eval(context))
    switched_at = next(k for k, s in enumerate(seen) if s.axis_switches)
    assert switched_at == 10  # dragged 1.6 cm at update 8, then three votes (8, 9, 10)


def test_replanner_keeps_its_axis_when_the_part_turns_about_it_or_no_hypothesis(robot):
    steps = np.radians(np.arange(0.0, 16.0, 1.0))
    hyps = (OPPOSITE, LID_EDGE)
    kept = _replanner_on_arc(
        robot, ReplannerConfig(probe=False), _plan().axis, steps, hypotheses=hyps
    )
    assert kept[-1].axis_switches == 0 and kept[-1].plan.version == 0
    # A turn against every hypothesis's opening sense, or with switching off: no switch.
    backwards = replace(LID_EDGE, u_A=-LID_EDGE.u_A)
    for config, arc in (
        (ReplannerConfig(probe=False), backwards),
        (ReplannerConfig(probe=False, max_axis_switches=0), LID_EDGE),
        (ReplannerConfig(probe=False, enabled=False), LID_EDGE),
    ):
        last = _replanner_on_arc(robot, config, arc, steps, hypotheses=hyps)[-1]
        assert last.axis_switches == 0 and last.hypothesis == 0


def test_a_jump_or_slide_of_the_anchors_track_is_no_turn_of_the_part(robot):
    from relafford_drake.kinematics.manifolds import joint_motion_A

    # The hand holds still while the anchor's track turns 15 degrees and stays there: in the
    # tracked frame the hand seems to have turned about the lid edge.
    def run(steps, about_edge):
        system, context, X_WA, X_WE0 = _executing_replanner(
            robot, ReplannerConfig(probe=False, max_rotation_deg=90.0), (OPPOSITE, LID_EDGE)
        )
        system.GetInputPort("X_WE_measured").FixValue(context, X_WE0)
        system.GetInputPort("manifold_progress").FixValue(context, ManifoldProgress(0.0, 0.5))
        seen = []
        for k in range(16):
            q = np.radians(15.0) * min(max(k - 2, 0), steps) / steps  # over ``steps`` updates
            if about_edge:  # the body turning about the lid's hinge under the held lid
                X_WA_k = X_WA @ joint_motion_A(LID_EDGE, -q)
            else:  # the track sliding 3 cm and turning about the body's own origin
                R = RotationMatrix(AngleAxis(q, -LID_EDGE.u_A))
                X_WA_k = RigidTransform(R, X_WA.translation() + [0, 0.03 * q / np.radians(15), 0])
            poses = TrackedPoses(0.1 * k, X_WE0, X_WA_k, True, True)
            system.GetInputPort("tracked_poses").FixValue(context, TrackerState(poses=poses))
            context.SetTime(0.1 * k)
            system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
            seen.append(system.GetOutputPort("replanner_status").Eval(context))
        return seen

    # In one update: a jump of the track, left out.
    assert all(s.axis_switches == 0 and s.hypothesis_votes == 0 for s in run(1, True))
    # Over ten updates about the lid's hinge line: the part's turn relative to its body.
    assert run(10, True)[-1].axis_switches == 1
    # A track sliding over ten updates: the hand follows no edge's arc.
    assert run(10, False)[-1].axis_switches == 0


def test_replanner_gives_up_when_the_anchor_keeps_moving(robot):
    plant, handles = robot
    config = ReplannerConfig(probe=False, max_translation=0.05, max_anchor_replans=2)
    system = Replanner(0.1, plant, handles.ee_frame(plant), config)
    context = system.CreateDefaultContext()
    system.GetInputPort("robot_state").FixValue(context, np.r_[PANDA.q_home, np.zeros(9)])
    system.GetInputPort("perception").FixValue(context, _graph_state())
    system.GetInputPort("sequencer_status").FixValue(context, SequencerStatus(Phase.EXECUTE))
    system.GetInputPort("manifold_progress").FixValue(context, ManifoldProgress())
    status = None
    for k in range(5):  # the anchor jumps 8 cm every update
        y = 0.08 * k
        poses = TrackedPoses(
            0.1 * k, RigidTransform([0.7, y, 0.2]), RigidTransform([1, y, 0]), True, True
        )
        system.GetInputPort("tracked_poses").FixValue(context, TrackerState(poses=poses))
        system.GetInputPort("X_WE_measured").FixValue(context, RigidTransform([0.7, y, 0.2]))
        context.SetTime(0.1 * k)
        system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
        status = system.GetOutputPort("replanner_status").Eval(context)
    assert status.replans == 2 and status.failure.startswith("unstable")


def _stuck_replanner(robot, q_hand, updates=16, fraction=0.5):
    """A Replanner whose hand stays at ``q_hand`` along the plan while the command runs 0.3
    rad ahead (a lag of ~10 cm), ``fraction`` of the way through its traversal, for
    ``updates`` updates 0.1 s apart; returns the last status."""
    from relafford_drake.kinematics.manifolds import manifold_pose

    system, context, X_WA, X_WE0 = _executing_replanner(robot, ReplannerConfig(probe=False))
    axis = _plan().axis
    status = None
    for k in range(updates):
        context.SetTime(0.1 * k)
        system.GetInputPort("X_WE_measured").FixValue(
            context, manifold_pose(X_WA, axis, X_WE0, q_hand if k else 0.0)
        )
        system.GetInputPort("manifold_progress").FixValue(
            context, ManifoldProgress(q_hand + 0.3 if k else 0.0, fraction if k else 0.0)
        )
        system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
        status = system.GetOutputPort("replanner_status").Eval(context)
    return status, axis


def test_a_part_stuck_from_the_start_is_tried_the_other_way(robot):
    status, axis = _stuck_replanner(robot, 0.0)
    assert status.stall_replans == 1 and status.failure is None
    assert np.allclose(status.plan.axis.u_A, -np.asarray(axis.u_A))
    # Stuck after it moved (a limit, a jam): the same sense, from where it is.
    status, axis = _stuck_replanner(robot, 0.2)
    assert status.stall_replans == 1
    assert np.allclose(status.plan.axis.u_A, np.asarray(axis.u_A))


def test_sequencer_presses_on_until_the_vacuum_seals_then_holds(robot):
    """In the grasp, no seal: the command presses along the cup's axis (after the settle, at
    the advance speed, up to the advance); the first seal freezes the command, and execution
    starts from it after the hold time."""
    from dataclasses import replace

    from relafford_drake.config import SequencerConfig
    from relafford_drake.graph import Phase, SequencerStatus
    from relafford_drake.planning.reach import ReachPlan
    from relafford_drake.systems.sequencer import ReachData, SequencerMemory

    plant, handles = robot
    ee = handles.ee_frame(plant)
    config = SequencerConfig()
    system = Sequencer(plant, ee, period=0.01, config=config)
    context = system.CreateDefaultContext()
    q0 = np.array(PANDA.q_home)
    pc = plant.CreateDefaultContext()
    plant.SetPositions(pc, q0)
    X0 = ee.CalcPoseInWorld(pc)
    plan = ReachPlan(q_start=q0, q_pre=q0, q_grasp=q0, T_transit=0.0, X_PG=RigidTransform())
    # In the grasp since t = 0 (its data as the reach's end gives it).
    data = system._grasp(None, SequencerMemory(data=ReachData(plan=plan)))
    memory = SequencerMemory(
        status=SequencerStatus(phase=Phase.GRASP, t_phase=0.0), data=data, q_command=q0
    )
    context.get_mutable_abstract_state(0).set_value(memory)
    system.GetInputPort("perception").FixValue(context, PerceptionState())
    system.GetInputPort("tracked_poses").FixValue(context, TrackerState())
    system.GetInputPort("robot_state").FixValue(context, np.r_[q0, np.zeros(9)])
    system.GetInputPort("replanner_status").FixValue(context, ReplannerState())
    system.GetInputPort("manifold_progress").FixValue(context, ManifoldProgress())

    def step(t, vacuum):
        system.GetInputPort("vacuum").FixValue(context, [1.0 if vacuum else 0.0])
        context.SetTime(t)
        system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
        plant.SetPositions(pc, system.GetOutputPort("q_desired").Eval(context))
        pressed = X0.inverse() @ ee.CalcPoseInWorld(pc)
        return system.GetOutputPort("status").Eval(context).phase, pressed.translation()

    t0 = 0.0
    phase, p = step(t0, False)
    assert phase == Phase.GRASP and np.allclose(p, 0.0, atol=1e-6)
    assert np.allclose(step(t0 + config.seal_settle, False)[1], 0.0, atol=1e-6)
    _, p = step(t0 + config.seal_settle + 0.5, False)  # 0.5 s at 2 cm/s: 1 cm in along z
    assert np.allclose(p, [0.0, 0.0, 0.5 * config.seal_advance_speed], atol=2e-3)
    _, p = step(t0 + config.seal_settle + 1.5, False)  # no further than the advance
    assert np.allclose(p, [0.0, 0.0, config.seal_advance], atol=2e-3)
    memory = system.memory(context)
    context.get_mutable_abstract_state(0).set_value(  # back to 1 cm, where it then seals
        replace(memory, status=replace(memory.status, t_phase=t0))
    )
    step(t0 + config.seal_settle + 0.5, False)
    phase, sealed = step(t0 + config.seal_settle + 0.51, True)
    assert phase == Phase.GRASP and 0.008 < sealed[2] < 0.012
    assert np.allclose(step(t0 + 1.5, True)[1], sealed, atol=1e-9)  # held, not pressed on
    phase, _ = step(t0 + config.seal_settle + 0.51 + config.grasp_hold_time, True)
    assert phase == Phase.EXECUTE
    assert np.allclose(system.memory(context).data.q_grasp, system.memory(context).q_command)


def test_sequencer_reaches_for_the_next_grasp_candidate_when_the_cup_does_not_seal(robot):
    from relafford_drake.config import SequencerConfig
    from relafford_drake.graph import SequencerStatus
    from relafford_drake.systems.sequencer import GraspData, SequencerMemory

    plant, handles = robot
    ee = handles.ee_frame(plant)
    config = SequencerConfig()
    system = Sequencer(plant, ee, period=0.01, config=config)
    context = system.CreateDefaultContext()
    graph = _two_candidate_graph().graph
    (X_alt,) = graph.grasp_alternatives
    q0 = np.array(PANDA.q_home)
    memory = SequencerMemory(
        status=SequencerStatus(phase=Phase.GRASP, t_phase=0.0),
        data=GraspData(q_grasp=q0, candidate=0, candidates=2),
        q_command=q0,
    )
    context.get_mutable_abstract_state(0).set_value(memory)
    system.GetInputPort("perception").FixValue(context, PerceptionState(graph=graph))
    system.GetInputPort("tracked_poses").FixValue(context, TrackerState())
    system.GetInputPort("robot_state").FixValue(context, np.r_[q0, np.zeros(9)])
    system.GetInputPort("vacuum").FixValue(context, [0.0])
    system.GetInputPort("replanner_status").FixValue(context, ReplannerState())
    system.GetInputPort("manifold_progress").FixValue(context, ManifoldProgress())
    context.SetTime(config.grasp_timeout + 0.01)
    system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
    m = system.memory(context)
    assert m.status.phase == Phase.REACH and m.data.plan.candidate == 1
    pc = plant.CreateDefaultContext()
    plant.SetPositions(pc, m.data.plan.q_grasp)
    assert np.allclose(ee.CalcPoseInWorld(pc).translation(), X_alt.translation(), atol=5e-3)
    # The last candidate does not seal either: the episode fails, naming how many it tried.
    context.get_mutable_abstract_state(0).set_value(
        SequencerMemory(
            status=SequencerStatus(phase=Phase.GRASP, t_phase=0.0),
            data=GraspData(q_grasp=q0, candidate=1, candidates=2),
            q_command=q0,
        )
    )
    context.SetTime(config.grasp_timeout + 0.01)
    system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
    status = system.GetOutputPort("status").Eval(context)
    assert status.phase == Phase.FAILED
    assert status.failure == (
        "grasp_failed: the suction cup did not seal on the primary part (2 grasp candidates)"
    )


def test_a_stall_at_a_joint_limit_after_motion_asks_for_a_regrasp(robot):
    """Half-way round, the arm's wrist at its limit: release and grasp again (no stall
    replan), then the next execution goes on from the coordinate achieved."""
    from relafford_drake.kinematics.manifolds import manifold_pose

    plant, _ = robot
    system, context, X_WA, X_WE0 = _executing_replanner(robot, ReplannerConfig(probe=False))
    q_limit = np.array(PANDA.q_home, float)
    q_limit[4] = plant.GetPositionLowerLimits()[4] + 0.01  # joint 5 at its limit
    system.GetInputPort("robot_state").FixValue(context, np.r_[q_limit, np.zeros(9)])
    axis = _plan().axis
    status = None
    for k in range(16):
        context.SetTime(0.1 * k)
        system.GetInputPort("X_WE_measured").FixValue(
            context, manifold_pose(X_WA, axis, X_WE0, 0.3 if k else 0.0)
        )
        system.GetInputPort("manifold_progress").FixValue(
            context, ManifoldProgress(0.6 if k else 0.0, 0.5)
        )
        system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
        status = system.GetOutputPort("replanner_status").Eval(context)
    assert status.regrasp and status.regrasps == 1
    assert status.stall_replans == 0 and status.failure is None
    assert status.q_achieved == pytest.approx(0.3, abs=1e-4)
    old = status.plan
    # While the sequencer is still in that execution, nothing changes.
    context.SetTime(1.7)
    system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
    waiting = system.GetOutputPort("replanner_status").Eval(context)
    assert waiting.regrasp and waiting.plan.version == old.version
    # A new execution (a new grasp, elsewhere): a plan over the rest, counting from 0.3.
    system.GetInputPort("sequencer_status").FixValue(
        context, SequencerStatus(Phase.EXECUTE, t_phase=5.0)
    )
    X_WE_new = manifold_pose(X_WA, axis, X_WE0, 0.3) @ RigidTransform([0, 0.03, 0])
    system.GetInputPort("X_WE_measured").FixValue(context, X_WE_new)
    system.GetInputPort("robot_state").FixValue(context, np.r_[PANDA.q_home, np.zeros(9)])
    context.SetTime(5.1)
    system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
    status = system.GetOutputPort("replanner_status").Eval(context)
    assert not status.regrasp and status.t_execute == 5.0
    assert status.plan.version == old.version + 1
    assert status.plan.q_offset == pytest.approx(0.3, abs=1e-4)
    assert status.plan.q_offset + status.plan.q_goal == pytest.approx(TOPOLOGY.q_target)
    assert status.q_achieved == pytest.approx(0.3, abs=1e-4)


def test_a_second_stall_after_motion_asks_for_a_regrasp_and_before_it_fails(robot):
    # Stuck 0.2 rad on (a lid past the arm's reach from its grasp): the stall replan, then
    # at the second stall a regrasp rather than the failure.
    status, _ = _stuck_replanner(robot, 0.2, updates=32)
    assert status.stall_replans == 1 and status.failure is None
    assert status.regrasp and status.regrasps == 1
    assert status.q_achieved == pytest.approx(0.2, abs=1e-3)
    # Stuck from the start (both senses tried): a new grasp would not help; it fails.
    status, _ = _stuck_replanner(robot, 0.0, updates=32)
    assert not status.regrasp and status.failure.startswith("stalled")


def test_a_traversal_that_ends_with_the_hand_far_behind_is_a_stall_not_a_short_traversal(robot):
    # The command reached the traversal's end, the hand stuck 0.3 rad behind it (a laptop's
    # screen past the arm's reach): not planned again as a traversal that ended short (that
    # hid the stall, and the episode ended "done" at 0.69 of 1.05 rad), but the stall's
    # course: its replan, then a regrasp.
    status, _ = _stuck_replanner(robot, 0.2, updates=32, fraction=1.0)
    assert status.completions == 0
    assert status.stall_replans == 1 and status.regrasp and status.regrasps == 1


def test_a_stall_at_a_joint_limit_before_the_part_moved_is_not_a_regrasp(robot):
    plant, _ = robot
    status, _ = _stuck_replanner(robot, 0.0)
    assert not status.regrasp and status.regrasps == 0


def test_sequencer_releases_and_reaches_again_on_a_regrasp_request(robot):
    from dataclasses import replace

    from relafford_drake.planning.replanning import initial_plan
    from relafford_drake.systems.sequencer import ExecuteData, Inputs, ReleaseData, SequencerMemory

    plant, handles = robot
    system = Sequencer(plant, handles.ee_frame(plant), period=0.01)
    q = np.r_[PANDA.q_home]
    X_WA, X_WE = RigidTransform([1, 0, 0]), RigidTransform([0.7, 0, 0.2])
    plan = initial_plan(X_WA, _plan().axis, X_WE, TOPOLOGY.q_target, 2.0)
    planner = ReplannerState(plan=plan, regrasp=True, t_execute=2.0, q_achieved=0.3)
    poses = TrackedPoses(3.0, X_WE, X_WA, True, True)
    memory = SequencerMemory(
        status=SequencerStatus(Phase.EXECUTE, t_phase=2.0), data=ExecuteData(q_grasp=q), q_command=q
    )

    def inputs(t, tau, vacuum, planner):
        return Inputs(
            t,
            tau,
            _graph_state(),
            TrackerState(poses=poses),
            q,
            vacuum,
            planner,
            ManifoldProgress(),
        )

    # A request from an earlier execution (another t_execute) is not this one's.
    stale = system._step(inputs(3.0, 1.0, True, replace(planner, t_execute=1.0)), memory)
    assert stale.status.phase == Phase.EXECUTE and stale.suction_on
    released = system._step(inputs(3.0, 1.0, True, planner), memory)
    assert released.status.phase == Phase.RELEASE and not released.suction_on
    assert isinstance(released.data, ReleaseData) and released.data.regrasp
    assert released.data.failure is None
    after = system._step(inputs(4.1, 1.1, False, planner), released)
    assert after.status.phase != Phase.DONE
    assert [p["phase"] for p in after.status.log][-2:] == ["release", after.status.phase.value]


def test_admittance_step_gives_way_by_the_ratio_and_decays_back():
    from relafford_drake.systems.compliance import admittance_step

    offset = np.zeros(2)
    deflection = np.array([0.1, -0.2])
    for _ in range(200):
        offset = admittance_step(offset, deflection, np.zeros(2), 0.75, 0.3)
    np.testing.assert_allclose(offset, 0.75 * deflection, atol=1e-9)
    # One step moves alpha of the way; a zero ratio (not held) lets it decay back.
    once = admittance_step(offset, deflection, np.zeros(2), 0.0, 0.3)
    np.testing.assert_allclose(once, 0.7 * offset)
    for _ in range(200):
        offset = admittance_step(offset, deflection, np.zeros(2), 0.0, 0.3)
    np.testing.assert_allclose(offset, 0.0, atol=1e-9)
    # Within the deadband the command stays stiff; beyond it only the excess gives.
    inside = admittance_step(np.zeros(2), deflection, np.zeros(2), 0.75, 1.0, deadband=0.3)
    np.testing.assert_allclose(inside, 0.0)
    beyond = admittance_step(np.zeros(2), deflection, np.zeros(2), 0.75, 1.0, deadband=0.05)
    np.testing.assert_allclose(beyond, 0.75 * np.array([0.05, -0.15]))


@pytest.mark.parametrize(
    "phase,vacuum,enabled,yields",
    [
        (Phase.EXECUTE, 1.0, True, True),
        (Phase.EXECUTE, 0.0, True, False),  # no seal: stiff
        (Phase.REACH, 1.0, True, False),  # reaching: stiff
        (Phase.EXECUTE, 1.0, False, False),  # switched off
    ],
)
def test_joint_compliance_yields_only_while_held_in_execute(phase, vacuum, enabled, yields):
    from relafford_drake.config import ComplianceConfig
    from relafford_drake.systems.compliance import JointCompliance

    n, arm = 9, 7
    system = JointCompliance(n, arm, 0.01, ComplianceConfig(enabled=enabled, ratio=0.5))
    context = system.CreateDefaultContext()
    q_d, v_d = np.zeros(n), np.full(n, 0.1)
    q, v = np.full(n, 0.2), np.full(n, 0.5)  # the hand pushed off its command
    system.GetInputPort("desired_state").FixValue(context, np.r_[q_d, v_d])
    system.GetInputPort("robot_state").FixValue(context, np.r_[q, v])
    system.GetInputPort("sequencer_status").FixValue(context, SequencerStatus(phase=phase))
    system.GetInputPort("vacuum").FixValue(context, [vacuum])
    from pydrake.systems.analysis import Simulator

    Simulator(system, context).AdvanceTo(1.0)  # 100 control steps, 33 time constants
    out = system.GetOutputPort("desired_state").Eval(context)
    expected_q, expected_v = q_d.copy(), v_d.copy()
    if yields:  # half the stiffness, the damping by sqrt(1/2); the fingers stay stiff
        expected_q[:arm] = 0.5 * 0.2
        expected_v[:arm] = 0.1 + (1 - np.sqrt(0.5)) * (0.5 - 0.1)
    np.testing.assert_allclose(out[:n], expected_q, atol=1e-6)
    np.testing.assert_allclose(out[n:], expected_v, atol=1e-6)


def test_joint_compliance_hands_over_without_a_velocity_kick():
    """When the part is let go, the next phase starts from the measured joints: the desired
    state's finite difference would jump, so for the hand-over steps the velocity command is
    the measured velocity."""
    from pydrake.systems.analysis import Simulator

    from relafford_drake.config import ComplianceConfig
    from relafford_drake.systems.compliance import HANDOVER_STEPS, JointCompliance

    n = 7
    system = JointCompliance(n, n, 0.01, ComplianceConfig(ratio=0.5))
    context = system.CreateDefaultContext()
    v = np.full(n, 0.05)
    system.GetInputPort("robot_state").FixValue(context, np.r_[np.full(n, 0.2), v])
    system.GetInputPort("vacuum").FixValue(context, [1.0])
    desired = system.GetInputPort("desired_state")
    status = system.GetInputPort("sequencer_status")
    desired.FixValue(context, np.zeros(2 * n))
    status.FixValue(context, SequencerStatus(phase=Phase.EXECUTE))
    simulator = Simulator(system, context)
    simulator.AdvanceTo(0.1)
    # Released: the release path starts at the measured joints, its finite difference a spike.
    status.FixValue(context, SequencerStatus(phase=Phase.RELEASE))
    desired.FixValue(context, np.r_[np.full(n, 0.2), np.full(n, 20.0)])
    simulator.AdvanceTo(0.1 + 0.01 * (HANDOVER_STEPS - 0.5))
    out = system.GetOutputPort("desired_state").Eval(context)
    np.testing.assert_allclose(out[n:], v)  # the measured velocity, not the spike
    np.testing.assert_allclose(out[:n], 0.2, atol=1e-9)  # the position offset is gone
    simulator.AdvanceTo(0.1 + 0.01 * (HANDOVER_STEPS + 1.5))
    out = system.GetOutputPort("desired_state").Eval(context)
    np.testing.assert_allclose(out[n:], 20.0)  # afterwards the desired state passes through


@pytest.mark.parametrize(
    "text,match",
    [
        ("{compliance: {ratio: 1.0}}", "below 1"),
        ("{compliance: {ratio: -0.1}}", "compliance.ratio"),
        ("{compliance: {stiff_torque_fraction: .nan}}", "finite"),
    ],
)
def test_a_bad_compliance_setting_is_a_scenario_error(text, match):
    from relafford_drake.errors import ScenarioError
    from relafford_drake.scenes.scenario import load_scenario

    with pytest.raises(ScenarioError, match=match):
        load_scenario("microwave", scenario_text=text)


def test_sequencer_reach_path_is_the_reach_it_commands_and_none_after(robot):
    """``reach_path``: in the reach, the joint commands from the plan's start (at the phase's
    start) through the transit and the approach to the grasp; none in the other phases."""
    from relafford_drake.config import SequencerConfig
    from relafford_drake.graph import Phase, PlannedJointPath, SequencerStatus
    from relafford_drake.planning.reach import ReachPlan, reach_command
    from relafford_drake.systems.sequencer import GraspData, ReachData, SequencerMemory

    plant, handles = robot
    config = SequencerConfig()
    system = Sequencer(plant, handles.ee_frame(plant), period=0.01, config=config)
    context = system.CreateDefaultContext()
    q0 = np.array(PANDA.q_home)
    q_pre, q_grasp = q0 + 0.2, q0 + 0.25
    plan = ReachPlan(q_start=q0, q_pre=q_pre, q_grasp=q_grasp, T_transit=1.5, X_PG=RigidTransform())
    status = SequencerStatus(phase=Phase.REACH, t_phase=2.0)
    memory = SequencerMemory(status=status, data=ReachData(plan=plan), q_command=q0)
    context.get_mutable_abstract_state(0).set_value(memory)
    path = system.GetOutputPort("reach_path").Eval(context)
    assert isinstance(path, PlannedJointPath) and path.t_planned == 2.0
    assert not path.collision_free  # no RRT-Connect transit in this plan
    np.testing.assert_allclose(path.times[[0, -1]], [2.0, 2.0 + 1.5 + config.approach_time])
    np.testing.assert_allclose(path.qs[0], q0)
    np.testing.assert_allclose(path.qs[-1], q_grasp)
    k = len(path.times) // 2
    np.testing.assert_allclose(
        path.qs[k], reach_command(plan, path.times[k] - 2.0, config.approach_time)
    )
    grasp = GraspData(q_grasp=q_grasp)
    context.get_mutable_abstract_state(0).set_value(
        SequencerMemory(status=SequencerStatus(phase=Phase.GRASP), data=grasp, q_command=q0)
    )
    assert system.GetOutputPort("reach_path").Eval(context) is None


def _two_candidate_graph():
    """A perceived door panel in front of the arm with two reachable grasp candidates."""
    from relafford_drake.graph import OrientedBox, PartObservation, RelationalGraph

    R = RotationMatrix(np.column_stack([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]]))
    X_WG, X_alt = RigidTransform(R, [0.62, -0.1, 0.5]), RigidTransform(R, [0.62, -0.1, 0.56])
    box = OrientedBox(RigidTransform([0.62, 0, 0.5]), np.array([0.02, 0.3, 0.3]))
    part = PartObservation("p", RigidTransform([0.62, 0, 0.5]), box, np.zeros((0, 3)))
    anchor = PartObservation("a", RigidTransform([0.9, 0, 0.4]), box, np.zeros((0, 3)))
    axis = ScrewAxis(JointType.REVOLUTE, np.array([0.0, 0.0, 1.0]), np.array([-0.26, -0.35, 0.1]))
    graph = RelationalGraph(TOPOLOGY, part, anchor, axis, X_WG, grasp_alternatives=(X_alt,))
    return PerceptionState(graph=graph)


@pytest.mark.parametrize("why", ["stayed", "tore", "stalled"])
def test_sequencer_lets_go_of_a_grasp_on_something_else_and_tries_the_next_candidate(robot, why):
    """The cup sealed, but not on the part: the camera saw the part stay as the hand moved,
    or the seal tore or the hand stalled before the part moved. Let go, back off and reach
    for the next candidate; with none left, fail with the reason named."""
    from relafford_drake.systems.sequencer import ExecuteData, Inputs, ReleaseData, SequencerMemory

    plant, handles = robot
    system = Sequencer(plant, handles.ee_frame(plant), period=0.01)
    q = np.r_[PANDA.q_home]
    poses = TrackedPoses(3.0, RigidTransform([0.7, 0, 0.2]), RigidTransform([1, 0, 0]), True, True)
    tracked = TrackerState(poses=poses, held_follows=False if why == "stayed" else None)
    planner = ReplannerState(
        t_execute=2.0,
        q_achieved=0.01,
        failure="stalled: the hand lags its command" if why == "stalled" else None,
    )
    vacuum = why != "tore"
    graph = _two_candidate_graph()

    def run(candidate, candidates):
        memory = SequencerMemory(
            status=SequencerStatus(Phase.EXECUTE, t_phase=2.0),
            data=ExecuteData(q_grasp=q, candidate=candidate, candidates=candidates),
            q_command=q,
        )
        inputs = Inputs(3.0, 1.0, graph, tracked, q, vacuum, planner, ManifoldProgress())
        released = system._step(inputs, memory)
        assert released.status.phase == Phase.RELEASE and not released.suction_on
        assert isinstance(released.data, ReleaseData)
        later = Inputs(4.1, 1.1, graph, tracked, q, False, planner, ManifoldProgress())
        return released, system._step(later, released)

    released, after = run(0, 2)
    assert released.data.retry == 1 and released.data.failure is None
    assert after.status.phase == Phase.REACH and after.data.plan.candidate == 1
    released, after = run(1, 2)
    assert released.data.retry is None
    assert after.status.phase == Phase.FAILED
    expected = {"stayed": "wrong_part", "tore": "grasp_lost", "stalled": "stalled"}[why]
    assert after.status.failure.startswith(expected), after.status.failure
    assert "(2 grasp candidates)" in after.status.failure


def _step_executing_sequencer(robot, planner, vacuum: bool, candidates: int):
    """One step of a Sequencer executing since t = 2 s (at t = 3 s, the arm at home, the part
    tracked in view) with the replanner's status ``planner``; returns its memory after."""
    from relafford_drake.systems.sequencer import ExecuteData, Inputs, SequencerMemory

    plant, handles = robot
    system = Sequencer(plant, handles.ee_frame(plant), period=0.01)
    q = np.r_[PANDA.q_home]
    poses = TrackedPoses(3.0, RigidTransform([0.7, 0, 0.2]), RigidTransform([1, 0, 0]), True, True)
    memory = SequencerMemory(
        status=SequencerStatus(Phase.EXECUTE, t_phase=2.0),
        data=ExecuteData(q_grasp=q, candidate=0, candidates=candidates),
        q_command=q,
    )
    inputs = Inputs(
        3.0, 1.0, _graph_state(), TrackerState(poses=poses), q, vacuum, planner, ManifoldProgress()
    )
    return system._step(inputs, memory)


def test_sequencer_keeps_a_grasp_whose_part_has_moved(robot):
    """A stall after the part moved is the replanner's business (regrasp, stall replan), not
    a wrong part."""
    planner = ReplannerState(t_execute=2.0, q_achieved=0.4, failure="stalled: twice")
    released = _step_executing_sequencer(robot, planner, vacuum=True, candidates=3)
    assert released.status.phase == Phase.RELEASE and released.data.retry is None
    assert released.data.failure == "stalled: twice"


def test_a_regrasp_is_ready_once_the_part_moved_past_the_regrasp_motion(robot):
    config = ReplannerConfig(probe=False)
    steps = np.radians([0.0, 2.0, 4.0, 6.0, 8.0])
    statuses = _replanner_on_arc(robot, config, _plan().axis, steps)
    ready = [s.regrasp_ready for s in statuses]
    assert ready == [False, False, False, True, True]  # 5° since the grasp
    exhausted = ReplannerConfig(probe=False, max_regrasps=0)
    assert not any(
        s.regrasp_ready for s in _replanner_on_arc(robot, exhausted, _plan().axis, steps)
    )


@pytest.mark.parametrize("ready", [True, False])
def test_a_seal_that_tears_with_the_part_well_on_its_way_is_grasped_again(robot, ready):
    """The vacuum drops in execution. With the part well on its way since this grasp and a
    regrasp left (the replanner's ``regrasp_ready``), the sequencer lets go to grasp it again,
    and the replanner takes that for a regrasp from the coordinate achieved; otherwise the
    episode fails ``grasp_lost``."""
    plant, handles = robot
    planner = ReplannerState(plan=_plan(), t_execute=2.0, q_achieved=0.9, regrasp_ready=ready)
    after = _step_executing_sequencer(robot, planner, vacuum=False, candidates=1)
    if not ready:
        assert after.status.phase == Phase.FAILED
        assert after.status.failure.startswith("grasp_lost")
        return
    assert after.status.phase == Phase.RELEASE and after.status.regrasp
    assert after.data.regrasp and after.data.failure is None
    # The replanner, told so in the release, asks for that regrasp itself.
    replanner = Replanner(0.1, plant, handles.ee_frame(plant), ReplannerConfig())
    context = replanner.CreateDefaultContext()
    context.get_mutable_abstract_state(0).set_value(planner)
    replanner.GetInputPort("sequencer_status").FixValue(context, after.status)
    replanner.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
    status = replanner.GetOutputPort("replanner_status").Eval(context)
    assert status.regrasp and status.regrasps == 1 and status.q_achieved == pytest.approx(0.9)


def test_an_opening_starts_with_a_probe_that_picks_the_hinge_the_part_turns_about(robot):
    """The first plan is the probe: a straight pull back along the cup's axis. When its
    traversal is done, the direction the hand turned about picks, of the perceived axis and
    its hypotheses, the one the part hinges on; the whole motion is then planned on it."""
    from relafford_drake.kinematics.manifolds import manifold_pose

    perceived = _plan().axis  # u = z through (0, 0.3) in A
    other = ScrewAxis(JointType.REVOLUTE, np.array([0.0, 0.0, -1.0]), np.array([0.0, -0.3, 0.0]))
    system, context, X_WA, X_WE0 = _executing_replanner(
        robot, ReplannerConfig(), hypotheses=(other,)
    )
    system.GetInputPort("X_WE_measured").FixValue(context, X_WE0)
    system.GetInputPort("manifold_progress").FixValue(context, ManifoldProgress(0.0, 0.0))
    system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
    first = system.GetOutputPort("replanner_status").Eval(context)
    assert first.probing and first.plan.axis.joint == JointType.PRISMATIC
    v_W = X_WA.rotation() @ first.plan.axis.u_A
    assert np.allclose(v_W, -X_WE0.rotation().matrix()[:, 2])  # straight back from the face
    assert first.plan.q_goal == pytest.approx(ReplannerConfig().probe_distance)
    assert first.q_achieved is None
    # The part turns about the hypothesis (the other edge), not the perceived hinge.
    for k, q in enumerate(np.radians(np.linspace(0.5, 6.0, 10))):
        context.SetTime(0.1 * (k + 1))
        system.GetInputPort("X_WE_measured").FixValue(context, manifold_pose(X_WA, other, X_WE0, q))
        done = ManifoldProgress(0.04, 1.0 if k == 9 else 0.5)
        system.GetInputPort("manifold_progress").FixValue(context, done)
        system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
    status = system.GetOutputPort("replanner_status").Eval(context)
    assert not status.probing and status.probe.source == "hypothesis 0"
    assert np.allclose(status.plan.axis.u_A, other.u_A)
    assert status.q_achieved == pytest.approx(np.radians(6.0), abs=1e-3)
    assert status.plan.q_offset + status.plan.q_goal == pytest.approx(TOPOLOGY.q_target)
    assert status.probes == 1 and status.refined_axis is not None
    # Without it (the ablation, or probe: false), the first plan is on the perceived axis.
    for config in (ReplannerConfig(probe=False), ReplannerConfig(enabled=False)):
        system, context, X_WA, X_WE0 = _executing_replanner(robot, config, hypotheses=(other,))
        system.GetInputPort("X_WE_measured").FixValue(context, X_WE0)
        system.GetInputPort("manifold_progress").FixValue(context, ManifoldProgress(0.0, 0.0))
        system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
        s = system.GetOutputPort("replanner_status").Eval(context)
        assert not s.probing and np.allclose(s.plan.axis.u_A, perceived.u_A)


@pytest.mark.parametrize("step", [0.003, 0.0015])
def test_a_probe_that_tips_a_light_box_reads_the_hinge_against_the_tipped_body_and_returns(
    robot, step
):
    """A light box under a lid held level by the cup: the straight pull lifts the lid's hinge
    edge and tips the whole box up, the hand turns nothing in the world. Against the tracked
    (tipped) body the hand turned about the real hinge: the probe picks that hypothesis, then
    takes the hand straight back to where the probe began (the box settles), and only from
    there plans the whole motion on the hinge found. A hand held back (1.5 cm of a 4 cm pull) reads
    nothing off the body's track: there the body's turn is the track's jitter."""
    from relafford_drake.kinematics.manifolds import manifold_pose

    other = ScrewAxis(JointType.REVOLUTE, np.array([0.0, 0.0, -1.0]), np.array([0.0, -0.3, 0.0]))
    system, context, X_WA, X_WE0 = _executing_replanner(
        robot, ReplannerConfig(), hypotheses=(other,)
    )

    def feed(t, X_WE, X_WA_live, progress):
        context.SetTime(t)
        system.GetInputPort("X_WE_measured").FixValue(context, X_WE)
        poses = TrackedPoses(t, X_WE, X_WA_live, False, True)
        system.GetInputPort("tracked_poses").FixValue(context, TrackerState(poses=poses))
        system.GetInputPort("manifold_progress").FixValue(context, progress)
        system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
        return system.GetOutputPort("replanner_status").Eval(context)

    first = feed(0.0, X_WE0, X_WA, ManifoldProgress(0.0, 0.0))
    assert first.probing
    X_AE0 = X_WA.inverse() @ X_WE0
    pull_W = -X_WE0.rotation().matrix()[:, 2]
    for k, q in enumerate(np.radians(np.linspace(0.5, 6.0, 10))):
        # The hand goes straight back, level; the body tips so that, in it, the hand turned
        # by q about the other edge.
        X_WE = RigidTransform(X_WE0.rotation(), X_WE0.translation() + step * (k + 1) * pull_W)
        X_AE = manifold_pose(RigidTransform(), other, X_AE0, q)
        done = ManifoldProgress(0.03, 1.0 if k == 9 else 0.5)
        status = feed(0.1 * (k + 1), X_WE, X_WE @ X_AE.inverse(), done)
    if step < 0.002:
        assert not status.probe.source.startswith("hypothesis")  # perceived, after the return
        assert np.allclose(status.probe_found.u_A, _plan().axis.u_A)
        return
    assert status.probe.source == "hypothesis 0"
    assert status.probing and status.probe_found is not None
    # The return: straight back along the pull, in the frame where the probe began.
    back = status.plan
    assert back.axis.joint == JointType.PRISMATIC and back.X_WA.IsExactlyEqualTo(X_WA)
    assert np.allclose(X_WA.rotation() @ back.axis.u_A, -pull_W)
    assert back.q_goal == pytest.approx(0.03)
    assert np.allclose(
        manifold_pose(back.X_WA, back.axis, back.X_WE0, back.q_goal).translation(),
        X_WE0.translation(),
    )
    # Back there, the box settled: the motion on the hinge found, from the grasp.
    status = feed(1.2, X_WE0, X_WA, ManifoldProgress(0.03, 1.0))
    assert not status.probing and status.probe_found is None
    assert np.allclose(status.plan.axis.u_A, other.u_A) and np.allclose(
        status.plan.axis.p_A, other.p_A
    )
    assert status.plan.q_offset == 0.0 and status.plan.q_goal == pytest.approx(TOPOLOGY.q_target)
    assert status.q_achieved == pytest.approx(0.0, abs=1e-9)


def test_a_slider_is_not_probed_off_its_face_but_doors_lids_and_drawers_are():
    from relafford_drake.knowledge import resolve_topology
    from relafford_drake.systems.replanner import probe_first

    probed = {
        text: probe_first(resolve_topology(text)[0])
        for text in (
            "open the microwave door",
            "open the laptop",
            "pull out the drawer",
            "slide the window open",
            "close the microwave door",
        )
    }
    assert probed == {
        "open the microwave door": True,
        "open the laptop": True,
        "pull out the drawer": True,
        "slide the window open": False,
        "close the microwave door": False,
    }


def test_a_hand_that_follows_the_plans_arc_keeps_the_plan_whatever_its_wrist_does(robot):
    """On the suction cup's compliance the hand's orientation wanders off the part's (here
    it tilts by an eighth of the door's turn about its own x axis) while its position stays on
    the plan's arc: the fit's direction departs, but the hand's path says nothing against
    the plan, which is kept. The check is off with ``refine_plan_residual`` 0."""
    from relafford_drake.kinematics.manifolds import manifold_pose

    def statuses(config):
        system, context, X_WA, X_WE0 = _executing_replanner(robot, config)
        out = []
        for k, q in enumerate(np.radians(np.arange(0.0, 25.0, 1.0))):
            context.SetTime(0.1 * k)
            X_WE = manifold_pose(X_WA, _plan().axis, X_WE0, q)
            X_WE = X_WE @ RigidTransform(RotationMatrix.MakeXRotation(q / 8.0))
            system.GetInputPort("X_WE_measured").FixValue(context, X_WE)
            system.GetInputPort("manifold_progress").FixValue(context, ManifoldProgress(q, 0.5))
            system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
            out.append(system.GetOutputPort("replanner_status").Eval(context))
        return out

    assert statuses(ReplannerConfig(probe=False))[-1].refinements == 0
    assert statuses(ReplannerConfig(probe=False, refine_plan_residual=0.0))[-1].refinements > 0
