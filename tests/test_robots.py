"""Robots: the RM75-B model against its DH table, user-supplied arms, the RM75 station."""

import numpy as np
import pytest
from held_station import held_simulator
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from relafford_drake.errors import UnknownObjectError
from relafford_drake.scenes import rm75
from relafford_drake.scenes.robots import (
    PANDA,
    RM75,
    effort_limits_in_file,
    make_robot_plant,
    robot_spec,
    robot_spec_from_file,
)
from relafford_drake.scenes.scenario import Scenario
from relafford_drake.scenes.station import make_station


def _rm75_plant():
    plant = MultibodyPlant(0.0)
    (instance,) = Parser(plant).AddModels(str(rm75.URDF_PATH))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("rm75_base_link"))
    plant.Finalize()
    return plant, instance


def test_rm75_urdf_is_generated_from_the_table():
    assert rm75.URDF_PATH.read_text() == rm75.urdf_text()


def test_rm75_forward_kinematics_matches_dh_table():
    plant, instance = _rm75_plant()
    context = plant.CreateDefaultContext()
    flange = plant.GetFrameByName("rm75_link7")
    plant.SetPositions(context, np.zeros(7))
    assert np.allclose(flange.CalcPoseInWorld(context).translation(), [0, 0, 0.8505], atol=1e-9)
    assert np.allclose(rm75.dh_forward_kinematics(np.zeros(7))[:3, 3], [0, 0, 0.8505])
    rng = np.random.default_rng(7)
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    for _ in range(200):
        q = rng.uniform(lo, hi)
        plant.SetPositions(context, q)
        X = flange.CalcPoseInWorld(context).GetAsMatrix4()
        assert np.abs(X - rm75.dh_forward_kinematics(q)).max() < 1e-6


def test_rm75_limits_efforts_and_mass():
    plant, instance = _rm75_plant()
    assert np.allclose(np.degrees(plant.GetPositionUpperLimits()), rm75.LIMITS_DEG)
    assert np.allclose(plant.GetVelocityUpperLimits(), 3.14)
    efforts = effort_limits_in_file(rm75.URDF_PATH)
    assert tuple(efforts[j] for j in RM75.arm_joints) == rm75.EFFORTS
    mass = sum(plant.get_body(b).default_mass() for b in plant.GetBodyIndices(instance))
    assert mass == pytest.approx(7.8)


def test_robot_from_a_users_file():
    spec = robot_spec(f"{rm75.URDF_PATH}#rm75_link7")
    assert spec.name == "rm75" and spec.finger_joints == ()
    assert spec.arm_joints == RM75.arm_joints and spec.efforts == rm75.EFFORTS
    with pytest.raises(UnknownObjectError, match="rm75_link7"):
        robot_spec_from_file(str(rm75.URDF_PATH), "no_such_frame")
    with pytest.raises(UnknownObjectError):
        robot_spec("kuka")
    assert robot_spec("panda") is PANDA


def test_rm75_station_holds_home():
    station = make_station(Scenario(robot="rm75"))
    q = np.array(RM75.q_home)
    sim, st = held_simulator(station, q)
    root = sim.get_mutable_context()
    # Knock the arm off home: PD + gravity compensation must bring it back.
    plant_context = station.plant.GetMyMutableContextFromRoot(root)
    station.plant.SetPositions(plant_context, station.robot.instance, q + 0.05)
    sim.AdvanceTo(1.0)
    state = st.GetOutputPort("robot.state_estimated").Eval(st.GetMyContextFromRoot(root))
    assert np.allclose(state[:7], q, atol=0.01)


def test_rm75_does_not_need_pybullet_data(monkeypatch):
    """Only the Panda's model comes from pybullet_data; the RM75 is the project's own."""
    import relafford_drake.scenes.robots as robots

    def missing():
        raise AssertionError("pybullet_data was looked up for the RM75")

    monkeypatch.setattr(robots, "_pybullet_franka_dir", missing)
    plant, handles = make_robot_plant(RM75)
    assert plant.num_positions() == 7 and handles.spec.name == "rm75"
