"""Evaluation against ground truth: the success rule, held motion and axis errors."""

from types import SimpleNamespace

import numpy as np
import pytest
from held_station import held_simulator
from pydrake.math import RigidTransform, RotationMatrix

from relafford_drake.evaluation import HeldMotion, InitialTruth, axis_errors, judge, judged_joint
from relafford_drake.graph import (
    Action,
    AxisRule,
    Direction,
    JointType,
    OrientedBox,
    PartObservation,
    Phase,
    RelationalGraph,
    ScrewAxis,
    Topology,
)
from relafford_drake.scenes.objects.base import JointGroundTruth


def _topology(direction=Direction.OPEN, q_target=1.0, joint=JointType.REVOLUTE):
    return Topology(
        "microwave",
        "door handle",
        "microwave body",
        Action.ROTATE,
        joint,
        AxisRule.FAR_EDGE_OF_FRONT,
        direction,
        q_target,
    )


def test_success_needs_the_motion_while_held():
    t = _topology()
    assert judge(0.5, t) == (True, False)
    assert judge(1.02, t, held_delta=1.0) == (True, True)
    # The door swung open by itself (gravity) or was nudged without a seal: no success.
    assert judge(0.5, t, held_delta=0.02) == (False, False)
    assert judge(0.5, t, held_delta=0.0)[0] is False
    # Pushed all the way to the target during the reach, never held: not reached either.
    assert judge(t.q_target, t, held_delta=0.0) == (False, False)
    # Closing asks for the negative sense.
    c = _topology(Direction.CLOSE, q_target=-1.0)
    assert judge(-0.5, c, held_delta=-0.5)[0] and not judge(0.5, c, held_delta=0.5)[0]
    assert judge(0.14, _topology(joint=JointType.PRISMATIC, q_target=0.15))[1]


def test_a_lift_left_open_past_its_target_reached_it():
    import dataclasses

    lid = dataclasses.replace(_topology(q_target=1.396), action=Action.LIFT)
    # Left resting open past the vertical (105°) is open; short of the target is not.
    assert judge(1.83, lid, held_delta=1.7) == (True, True)
    assert judge(1.2, lid, held_delta=1.2) == (True, False)
    # A door (rotate) overshooting by 24° did not reach its target.
    assert judge(1.83, _topology(q_target=1.396), held_delta=1.7) == (True, False)


def test_held_motion_records_the_joint_across_execution():
    q = {"value": 0.0}
    gt = SimpleNamespace(joints=(None,), joint_positions=lambda context: np.array([q["value"]]))
    held = HeldMotion(SimpleNamespace(ground_truth=gt))
    for phase, value in [
        (Phase.REACH, 0.3),  # moved by itself before the grasp: not counted
        (Phase.EXECUTE, 0.3),
        (Phase.EXECUTE, 0.9),
        (Phase.RELEASE, 1.0),
        (Phase.DONE, 1.4),  # swung on after release: not counted
    ]:
        q["value"] = value
        held.observe(phase, None)
    assert held.delta(None) == pytest.approx(0.7)
    # A regrasp: let go, reach and seal again, execute on; only the executions count.
    for phase, value in [
        (Phase.REACH, 1.5),
        (Phase.GRASP, 1.5),
        (Phase.EXECUTE, 1.5),
        (Phase.EXECUTE, 1.8),
        (Phase.RELEASE, 1.9),
    ]:
        q["value"] = value
        held.observe(phase, None)
    assert held.delta(None) == pytest.approx(0.7 + 0.4)
    never = HeldMotion(SimpleNamespace(ground_truth=gt))
    never.observe(Phase.GRASP, None)
    assert never.delta(None) is None


def test_the_episode_is_judged_on_the_twin_the_robot_opened_not_one_that_moved_by_itself():
    """A double oven: "open the oven" is done by opening either door. The judged joint is the
    one that moved furthest the asked way while held; a twin that swung by itself outside
    execution, or a task joint that moved at least as far, leaves the task joint judged."""
    q = np.zeros(2)
    task = SimpleNamespace(either_way=False)
    twin = SimpleNamespace(either_way=False)
    gt = SimpleNamespace(joints=(task, twin), joint_positions=lambda context: q.copy())
    initial = InitialTruth(X_WO=RigidTransform(), q=0.0, q_joints=(0.0, 0.0))
    held = HeldMotion(SimpleNamespace(ground_truth=gt))
    assert judged_joint(gt, initial, None, held, _topology()) == 0  # nothing executed
    for phase, value in [(Phase.REACH, (0.0, 0.3)), (Phase.EXECUTE, (0.0, 0.3))]:
        q[:] = value  # the twin swung 0.3 before the grasp: not the robot's
        held.observe(phase, None)
    q[:] = (0.05, 0.3)
    assert judged_joint(gt, initial, None, held, _topology()) == 0
    q[:] = (0.05, 1.2)  # the cup was on the other door, and it opened
    assert judged_joint(gt, initial, None, held, _topology()) == 1
    assert held.deltas(None) == pytest.approx([0.05, 0.9])
    # Asked to close: the twin opening is no closing.
    assert judged_joint(gt, initial, None, held, _topology(direction=Direction.CLOSE)) == 0
    # One joint only (a procedural object): the task joint.
    one = SimpleNamespace(joints=(task,), joint_positions=lambda context: q[:1].copy())
    assert (
        judged_joint(one, InitialTruth(RigidTransform(), 0.0, (0.0,)), None, None, _topology()) == 0
    )


def test_axis_errors_angle_and_line_distance():
    joint = JointGroundTruth(
        "hinge", JointType.REVOLUTE, np.array([0, 0, 1.0]), np.array([0.2, 0.25, 0.0]), 0, 2, 0
    )
    X_WO = RigidTransform(RotationMatrix.MakeZRotation(np.pi), [0.9, 0.0, 0.4])
    box = OrientedBox(RigidTransform(), np.ones(3))
    X_WA = RigidTransform([0.9, 0.0, 0.4])
    anchor = PartObservation("a", X_WA, box, np.zeros((0, 3)))
    primary = PartObservation("p", RigidTransform([0.6, 0.1, 0.5]), box, np.zeros((0, 3)))
    # The true hinge in W is at (0.7, -0.25); estimate it 2 cm off and tilted 3°.
    tilt = RotationMatrix.MakeXRotation(np.radians(3.0))
    u_A = tilt.matrix() @ np.array([0, 0, 1.0])
    p_A = np.array([-0.2 + 0.02, -0.25, 0.1])
    graph = RelationalGraph(
        _topology(), primary, anchor, ScrewAxis(JointType.REVOLUTE, u_A, p_A), RigidTransform()
    )
    angle, dist = axis_errors(graph, joint, X_WO)
    assert angle == pytest.approx(3.0, abs=1e-6)
    assert dist == pytest.approx(2.0, abs=0.1)
    assert axis_errors(None, joint, X_WO) == (None, None)


@pytest.mark.parametrize("target", ["lid", "free"])
def test_reach_contacts_do_not_count_the_cups_own_touch_nor_free_space(target):
    """The cup pressed onto the box's lid (the grasp's own contact at the end of the approach),
    or the arm held in free space: no arm contact; nothing is counted outside the reach."""

    from relafford_drake.evaluation import ReachContacts
    from relafford_drake.graph import Phase
    from relafford_drake.planning.grasp_ik import solve_pose_ik
    from relafford_drake.scenes.robots import home_positions, make_robot_plant
    from relafford_drake.scenes.scenario import Scenario
    from relafford_drake.scenes.station import make_station

    station = make_station(Scenario(object="box"))
    robot, handles = make_robot_plant(station.robot_spec)
    q_home = home_positions(station.robot_spec)
    obj = station.object
    # 3 cm under the middle of the box's lid: the cup meets the lid and presses on it.
    top = obj.X_WO.translation()[2] + obj.params["height"]
    inside = obj.X_WO @ np.array([0.0, 0.0, 0.0])
    inside[2] = top - 0.03
    down = RotationMatrix.MakeYRotation(np.pi)
    aim = {"lid": inside, "free": [0.3, -0.3, 0.4]}[target]
    q = solve_pose_ik(robot, handles.ee_frame(robot), RigidTransform(down, aim), q_home)
    simulator, _ = held_simulator(station, q)
    context = simulator.get_mutable_context()
    contacts = ReachContacts(station, period=0.05)
    for t in np.arange(0.05, 2.0, 0.05):
        simulator.AdvanceTo(t)
        contacts.observe(Phase.EXECUTE, context)  # not the reach: never counted
    assert contacts.object_s == contacts.table_s == 0.0
    for t in np.arange(2.0, 2.5, 0.05):
        simulator.AdvanceTo(t)
        contacts.observe(Phase.REACH, context)
    assert (contacts.table_s, contacts.object_s) == (0.0, 0.0)
    if target == "lid":
        from relafford_drake.evaluation import contact_body_pairs

        cup = set(station.plant.GetBodyIndices(station.robot.cup_instance))
        assert any(
            a.index() in cup or b.index() in cup for a, b in contact_body_pairs(station, context)
        )


def test_reach_contacts_count_an_arm_link_on_the_object_or_the_table(monkeypatch):
    """Any contact of an arm link (not the cup) with the object, or with the table, is counted
    for as long as it lasts in the reach."""
    from relafford_drake import evaluation
    from relafford_drake.graph import Phase
    from relafford_drake.scenes.scenario import Scenario
    from relafford_drake.scenes.station import make_station

    station = make_station(Scenario(object="box"))
    plant = station.plant
    hand = plant.GetBodyByName("panda_hand") if plant.HasBodyNamed("panda_hand") else None
    link = hand or plant.get_body(plant.GetBodyIndices(station.robot.instance)[-1])
    lid = plant.get_body(plant.GetBodyIndices(station.ground_truth.object_instance)[-1])
    table = plant.GetBodyByName("table")
    cup = plant.get_body(plant.GetBodyIndices(station.robot.cup_instance)[0])
    touching = {"pairs": []}
    monkeypatch.setattr(evaluation, "contact_body_pairs", lambda s, c: touching["pairs"])
    contacts = evaluation.ReachContacts(station, period=0.1)
    context = station.diagram.CreateDefaultContext()
    for k, pairs in enumerate([[(cup, lid)], [(link, lid)], [(table, link)], [(cup, table)]]):
        touching["pairs"] = pairs
        context.SetTime(0.1 * k)
        contacts.observe(Phase.REACH, context)
    assert contacts.object_s == pytest.approx(0.1) and contacts.table_s == pytest.approx(0.1)
