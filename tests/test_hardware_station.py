"""The hardware station: same ports as the simulated one, served over LCM by a simulated driver.

Both diagrams share one in-process ``memq://`` LCM and are stepped alternately, 10 ms at a
time, as two processes on a robot's network would run side by side.
"""

import dataclasses

import numpy as np
import pytest
from drake import lcmt_drake_signal
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from relafford_drake.errors import ModelLoadError, ScenarioError
from relafford_drake.scenes.hardware_station import (
    SignalReceiver,
    SignalSender,
    make_hardware_station,
    make_simulated_driver,
    make_simulated_robot_episode,
    wait_for_robot,
)
from relafford_drake.scenes.scenario import load_scenario

HARDWARE = "{hardware: true, hardware_config: {lcm_url: 'memq://'}}"
STEP = 0.01

ROBOT_PORTS_IN = {"robot.desired_state", "suction.command"}
ROBOT_PORTS_OUT = {"robot.state_estimated", "suction.vacuum"} | {
    f"{camera}.{port}"
    for camera in ("static_camera", "wrist_camera")
    for port in ("color_image", "depth_image_32f", "label_image")
}


def port_names(diagram, inputs: bool) -> set[str]:
    if inputs:
        return {diagram.get_input_port(i).get_name() for i in range(diagram.num_input_ports())}
    return {diagram.get_output_port(i).get_name() for i in range(diagram.num_output_ports())}


def step_alternately(driver_sim, station_sim, t_end, before_step=None):
    """Advance the driver, then the station, by STEP until ``t_end``."""
    t = driver_sim.get_context().get_time()
    while t < t_end - 1e-9:
        t = min(t + STEP, t_end)
        if before_step is not None:
            before_step(t)
        driver_sim.AdvanceTo(t)
        station_sim.AdvanceTo(t)


def arm_positions(driver, driver_sim) -> np.ndarray:
    plant = driver.station.plant
    q = plant.GetPositions(
        plant.GetMyContextFromRoot(driver_sim.get_context()), driver.station.robot.instance
    )
    return q[: len(driver.station.robot_spec.arm_joints)]


def test_hardware_station_ports_and_robots():
    scenario = load_scenario("microwave", scenario_text=HARDWARE)
    station = make_hardware_station(scenario, wait_timeout=0.0)
    d = station.diagram
    assert d.get_name() == "station"
    assert port_names(d, inputs=True) == ROBOT_PORTS_IN
    assert port_names(d, inputs=False) == ROBOT_PORTS_OUT
    assert d.HasSubsystemNamed("panda_command_sender") and d.HasSubsystemNamed("lcm")
    assert station.ground_truth is None
    assert set(station.calibrations) == {"static_camera", "wrist_camera"}
    assert station.calibrations["static_camera"].width == 640
    n = 2 * len(station.robot_spec.q_home)
    assert d.GetInputPort("robot.desired_state").size() == n == 18
    assert d.GetOutputPort("robot.state_estimated").size() == n
    with pytest.raises(ModelLoadError, match="only the Franka Panda"):
        make_hardware_station(dataclasses.replace(scenario, robot="rm75"))


def test_no_robot_is_a_named_error():
    scenario = load_scenario("microwave", scenario_text=HARDWARE)
    with pytest.raises(ScenarioError, match="drake-franka-driver"):
        wait_for_robot(scenario, DrakeLcm("memq://"), timeout=0.05)


def test_vacuum_signal_messages_carry_the_value():
    sender, receiver = SignalSender(("vacuum",)), SignalReceiver(("vacuum",), [0.0], "X")
    sc, rc = sender.CreateDefaultContext(), receiver.CreateDefaultContext()
    receiver.get_input_port().FixValue(rc, lcmt_drake_signal())
    assert receiver.get_output_port().Eval(rc)[0] == 0.0  # nothing received yet
    sender.get_input_port().FixValue(sc, [1.0])
    msg = sender.get_output_port().Eval(sc)
    assert (msg.dim, list(msg.coord), list(msg.val)) == (1, ["vacuum"], [1.0])
    receiver.get_input_port().FixValue(rc, msg)
    assert receiver.get_output_port().Eval(rc)[0] == 1.0
    msg.coord = ["gripper"]
    receiver.get_input_port().FixValue(rc, msg)
    with pytest.raises(ScenarioError, match="expected"):
        receiver.get_output_port().Eval(rc)


def test_commands_out_status_vacuum_and_images_in():
    scenario = load_scenario("microwave", scenario_text=HARDWARE)
    lcm = DrakeLcm("memq://")
    driver = make_simulated_driver(scenario, lcm)
    station = make_hardware_station(scenario, lcm=lcm)
    driver_sim, station_sim = Simulator(driver.diagram), Simulator(station.diagram)
    d, ctx = station.diagram, station_sim.get_mutable_context()
    q_home = np.array(station.robot_spec.q_home)
    k = len(station.robot_spec.arm_joints)
    q_goal = q_home.copy()
    q_goal[0] += 0.3
    q_goal[3] += 0.2
    desired = d.GetInputPort("robot.desired_state")
    desired.FixValue(ctx, np.r_[q_home, np.zeros_like(q_home)])
    d.GetInputPort("suction.command").FixValue(ctx, [1.0])
    driver_sim.Initialize()  # publishes the first status and images
    station_sim.Initialize()  # waits for them
    x0 = d.GetOutputPort("robot.state_estimated").Eval(ctx)
    np.testing.assert_allclose(x0[: len(q_home)], q_home, atol=1e-9)

    def ramp(t):  # a 0.5 s ramp to q_goal, then hold
        a = min(t / 0.5, 1.0)
        desired.FixValue(ctx, np.r_[q_home + a * (q_goal - q_home), np.zeros_like(q_home)])

    step_alternately(driver_sim, station_sim, 1.0, ramp)

    # Commands flowed out: the driver's arm went to the commanded joints.
    q_driver = arm_positions(driver, driver_sim)
    np.testing.assert_allclose(q_driver, q_goal[:k], atol=5e-3)
    # Status flowed in: the station reports the driver's joints, fingers at home, at rest.
    x = d.GetOutputPort("robot.state_estimated").Eval(ctx)
    np.testing.assert_allclose(x[:k], q_driver, atol=2e-3)
    np.testing.assert_allclose(x[k : len(q_home)], q_home[k:], atol=1e-12)
    assert np.all(np.abs(x[len(q_home) :]) < 0.05)
    # Vacuum: the command reached the cup; its (unsealed: nothing in reach) state came back.
    st = driver.diagram.GetSubsystemByName("station")
    st_ctx = st.GetMyContextFromRoot(driver_sim.get_context())
    assert st.GetInputPort("suction.command").Eval(st_ctx)[0] == 1.0
    vacuum_msg = (
        d.GetSubsystemByName("suction_status_subscriber")
        .get_output_port()
        .Eval(d.GetSubsystemByName("suction_status_subscriber").GetMyContextFromRoot(ctx))
    )
    assert vacuum_msg.dim == 1 and vacuum_msg.timestamp > 900  # ms: a recent message arrived
    assert (
        d.GetOutputPort("suction.vacuum").Eval(ctx)[0]
        == st.GetOutputPort("suction.vacuum").Eval(st_ctx)[0]
    )
    # Images arrived, as rendered (the arm has settled, so the newest frame is still current).
    depth = np.array(d.GetOutputPort("static_camera.depth_image_32f").Eval(ctx).data)
    assert depth.shape == (480, 640, 1) and depth.dtype == np.float32
    assert np.isfinite(depth).mean() > 0.5
    rendered = np.array(st.GetOutputPort("static_camera.depth_image_32f").Eval(st_ctx).data)
    same = np.isclose(depth, rendered, atol=1e-3) | (np.isinf(depth) & np.isinf(rendered))
    assert same.mean() > 0.99
    labels = np.array(d.GetOutputPort("static_camera.label_image").Eval(ctx).data)
    rendered = np.array(st.GetOutputPort("static_camera.label_image").Eval(st_ctx).data)
    assert (labels == rendered).mean() > 0.99
    assert set(driver.station.part_labels["door handle"]) <= set(np.unique(labels))
    color = d.GetOutputPort("wrist_camera.color_image").Eval(ctx)
    assert (color.height(), color.width()) == (240, 320)


def test_pipeline_reaches_over_lcm():
    # The one builder, given the hardware station: the same pipeline, wired by port name. The
    # default segmenter needs no part names: the hardware station has none.
    episode, driver = make_simulated_robot_episode(load_scenario("microwave"))
    station = episode.station
    assert station.part_labels == {}
    # With the label-image oracle, its vocabulary is the label values the driver renders.
    oracle, oracle_driver = make_simulated_robot_episode(
        load_scenario("microwave", scenario_text="{perception: {segmenter: label}}")
    )
    assert oracle.station.part_labels == oracle_driver.station.part_labels != {}
    assert episode.scenario.hardware and episode.scenario.hardware_config.lcm_url == "memq://"
    pl = episode.diagram.GetSubsystemByName("pipeline")
    robot_sim = Simulator(episode.diagram)
    driver_sim = Simulator(driver.diagram)
    driver_sim.Initialize()
    robot_sim.Initialize()
    q_home = np.array(station.robot_spec.q_home)
    k = len(station.robot_spec.arm_joints)

    receiver = driver.diagram.GetSubsystemByName("panda_command_receiver")

    def commanded():
        return receiver.get_commanded_position_output_port().Eval(
            receiver.GetMyContextFromRoot(driver_sim.get_context())
        )

    step_alternately(driver_sim, robot_sim, 2 * STEP)
    # The first command is the configuration the robot is in, not the status receiver's zeros.
    np.testing.assert_allclose(commanded(), q_home[:k], atol=1e-3)
    step_alternately(driver_sim, robot_sim, 1.5)

    status = pl.GetOutputPort("status").Eval(pl.GetMyContextFromRoot(robot_sim.get_context()))
    phases = [entry["phase"] for entry in status.log]
    assert "reach" in phases, (phases, status.failure)
    assert status.failure is None
    # The reach moved the arm: commanded over LCM, followed by the driver's plant.
    assert np.linalg.norm(commanded() - q_home[:k]) > 0.05
    assert np.linalg.norm(arm_positions(driver, driver_sim) - q_home[:k]) > 0.05
