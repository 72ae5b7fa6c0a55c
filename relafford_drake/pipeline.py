"""The pipeline diagram: RelAfford6D's systems wired once, for any station.

    TopologySource → PerceptionSystem → PoseTracker → Replanner → ManifoldTrajectorySource
      → GuidedDifferentialIK ┐
        Sequencer's joints   ┴→ PortSwitch (control_mode) → desired state → robot

The pipeline's input ports carry the station's output names and its output ports the
station's input names, so :func:`relafford_drake.episode.make_episode_diagram` connects it
to the simulated station or to the hardware station by name, unchanged. It reads only what a
real robot has: the perception camera's images, the joint states and the vacuum switch. The
topology comes from the instruction and K alone, never from the scene's part names. The
default segmenter (``perception.segmenter: geometric``) reads no label image at all; the
label image is an oracle, the named condition ``label`` (``LabelImageSegmenter``, a stand-in
for a text-prompted segmentation model that knows the scene's vocabulary).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import PortSwitch, StateInterpolatorWithDiscreteDerivative

from relafford_drake.graph import Topology
from relafford_drake.knowledge.grounding import topology_hypotheses
from relafford_drake.perception.segmentation import make_segmenter
from relafford_drake.systems.compliance import JointCompliance, stiff_deadband
from relafford_drake.systems.differential_ik import (
    GuidedDifferentialIK,
    make_differential_ik_parameters,
)
from relafford_drake.systems.end_effector import EndEffectorPose
from relafford_drake.systems.latency import LatencyLog
from relafford_drake.systems.manifold_trajectory_source import ManifoldTrajectorySource
from relafford_drake.systems.perception_system import PerceptionSystem
from relafford_drake.systems.pose_tracker import PoseTracker
from relafford_drake.systems.replanner import Replanner
from relafford_drake.systems.sequencer import (
    COMMAND_SWITCH_INPUTS,
    DIFFERENTIAL_IK,
    JOINT_TRAJECTORY,
    Sequencer,
)
from relafford_drake.systems.topology_source import TopologySource

# Exported outputs other than the robot commands: what evaluation, the harness and the
# visualization may watch (the pipeline's own beliefs, never ground truth).
MONITOR_PORTS = {
    "status": ("sequencer", "status"),
    "perception": ("perception", "perception"),
    "tracked_poses": ("pose_tracker", "tracked_poses"),
    "manifold_plan": ("replanner", "manifold_plan"),
    "replanner_status": ("replanner", "replanner_status"),
    "X_WE_measured": ("end_effector_pose", "X_WE_measured"),
    "X_WE_desired": ("manifold_trajectory_source", "X_WE_desired"),
    "reach_path": ("sequencer", "reach_path"),
}


@dataclass
class Pipeline:
    """The built pipeline diagram, the topology it acts on and its latency log; ``robot`` and
    ``ee_frame`` are the controller's own model of the arm and its end-effector frame (what the
    sequencer plans with, for drawing its joint-space paths)."""

    diagram: Diagram
    topology: Topology
    latency: LatencyLog
    robot: MultibodyPlant | None = None
    ee_frame: Frame | None = None


# The stages ``make_pipeline(stages=...)`` may replace (a PerceptionSystem and a PoseTracker
# by default).
REPLACEABLE_STAGES = ("perception", "pose_tracker")


def make_pipeline(
    scenario,
    station,
    latency: LatencyLog | None = None,
    topology=None,
    stages: dict | None = None,
    segmenter=None,
) -> Pipeline:
    """The pipeline for ``scenario``, for a station that provides ``robot_spec`` and
    ``calibrations`` (simulated or hardware), and ``part_labels`` only for the label-image
    oracle.

    ``topology`` skips the reasoner (it is resolved from ``scenario.instruction`` otherwise,
    raising the knowledge base's named errors for a bad instruction). ``segmenter`` replaces
    the scenario's ``perception.segmenter`` with a user's ``PartSegmenter`` (e.g.
    ``PromptedModelSegmenter(my_network)``).

    ``stages`` replaces systems by name (``perception``, ``pose_tracker``): each a callable
    taking the arguments of the system it replaces (calibration, segmenter, config, latency)
    and returning a system with the same ports; an input port it declares beyond those is
    exported from the pipeline under its own name, which the episode connects to the
    station's output of that name. Only the oracle evaluation mode passes any
    (``bench/oracle.py``, chosen by the episode builder); this module imports nothing of it.
    """
    stages = dict(stages or {})
    unknown = sorted(set(stages) - set(REPLACEABLE_STAGES))
    if unknown:
        raise ValueError(f"cannot replace pipeline stage(s) {unknown}; only {REPLACEABLE_STAGES}")
    from relafford_drake.scenes.robots import add_robot, home_positions, make_robot_plant

    latency = latency or LatencyLog()
    if topology is None:
        with latency.time("topology"):
            topology = TopologySource(scenario.instruction, scenario.reasoner or None).topology
    # ``segmenter``: a user's PartSegmenter (a network behind PromptedModelSegmenter), else
    # the scenario's. Only the label-image oracle reads the scene's part names.
    if segmenter is None:
        labels = getattr(station, "part_labels", None)
        segmenter = make_segmenter(scenario.perception.segmenter, labels)
    # What K also allows for the instruction: perception tries these when the topology's own
    # parts are not seen.
    hypotheses = topology_hypotheses(topology, scenario.instruction)
    topology_source = TopologySource(scenario.instruction, topology=topology)
    spec = station.robot_spec
    robot, handles = make_robot_plant(spec)
    ee = handles.ee_frame(robot)
    n = robot.num_positions()
    dt = scenario.control_period
    camera = scenario.perception.camera
    calibration = station.calibrations[camera]

    builder = DiagramBuilder()
    add = builder.AddNamedSystem
    add("topology_source", topology_source)
    make_tracker = stages.get("pose_tracker", PoseTracker)
    if "perception" in stages:
        perception = stages["perception"](calibration, segmenter, scenario.perception, latency)
    else:
        perception = PerceptionSystem(  # with the arm's model: a self-filter of the robot
            calibration,
            segmenter,
            scenario.perception,
            latency,
            hypotheses=hypotheses,
            robot=robot,
            ee_frame=ee,
        )
    perception = add("perception", perception)
    if "pose_tracker" in stages:
        tracker = make_tracker(calibration, segmenter, scenario.tracker, latency)
    else:  # with the arm's model: a self-filter of the robot's own links
        tracker = PoseTracker(calibration, segmenter, scenario.tracker, latency, robot=robot)
    tracker = add("pose_tracker", tracker)
    ee_pose = add("end_effector_pose", EndEffectorPose(robot, ee))
    replanner = add(
        "replanner", Replanner(scenario.tracker.period, robot, ee, scenario.replanner, latency)
    )
    trajectory = add(
        "manifold_trajectory_source",
        ManifoldTrajectorySource(home_positions(spec), scenario.trajectory),
    )
    sequencer = add(
        "sequencer",
        Sequencer(
            robot,
            ee,
            dt,
            scenario.sequencer,
            latency,
            add_robot=functools.partial(add_robot, spec=spec, actuate=False),
        ),
    )
    params = make_differential_ik_parameters(
        robot,
        dt,
        spec.velocity_limits,
        len(spec.arm_joints),
        home_positions(spec),
        scenario.differential_ik,
    )
    diff_ik = add("differential_ik", GuidedDifferentialIK(robot, ee, dt, params))
    switch = add("command_switch", PortSwitch(n))
    for name in COMMAND_SWITCH_INPUTS:
        switch.DeclareInputPort(name)
    assert switch.GetInputPort("joint_trajectory").get_index() == JOINT_TRAJECTORY
    assert switch.GetInputPort("differential_ik").get_index() == DIFFERENTIAL_IK
    desired = add("desired_state", StateInterpolatorWithDiscreteDerivative(n, dt, True))
    compliance = add(
        "compliance",
        JointCompliance(
            n,
            len(spec.arm_joints),
            dt,
            scenario.compliance,
            stiff_deadband(spec.efforts, spec.kp, scenario.compliance.stiff_torque_fraction),
        ),
    )

    connect = builder.Connect
    # Station outputs the pipeline reads, fanned out to their consumers.
    fan_out = {
        "robot.state_estimated": [
            ee_pose.GetInputPort("robot_state"),
            replanner.GetInputPort("robot_state"),
            sequencer.GetInputPort("robot_state"),
            diff_ik.GetInputPort("robot_state"),
            compliance.GetInputPort("robot_state"),
            *([tracker.GetInputPort("robot_state")] if tracker.HasInputPort("robot_state") else []),
            *(
                [perception.GetInputPort("robot_state")]
                if perception.HasInputPort("robot_state")
                else []
            ),
        ],
        "suction.vacuum": [
            tracker.GetInputPort("vacuum"),
            sequencer.GetInputPort("vacuum"),
            compliance.GetInputPort("vacuum"),
        ],
        f"{camera}.color_image": [perception.GetInputPort("color_image")],
        f"{camera}.depth_image_32f": [
            perception.GetInputPort("depth_image_32f"),
            tracker.GetInputPort("depth_image_32f"),
        ],
        f"{camera}.label_image": [
            perception.GetInputPort("label_image"),
            tracker.GetInputPort("label_image"),
        ],
    }
    for name, (first, *rest) in fan_out.items():
        builder.ExportInput(first, name)
        for port in rest:
            builder.ConnectInput(name, port)
    # Perception → tracking → replanning → manifold → differential IK.
    connect(topology_source.GetOutputPort("topology"), perception.GetInputPort("topology"))
    connect(perception.GetOutputPort("perception"), tracker.GetInputPort("perception"))
    connect(ee_pose.GetOutputPort("X_WE_measured"), tracker.GetInputPort("X_WE_measured"))
    connect(perception.GetOutputPort("perception"), replanner.GetInputPort("perception"))
    connect(tracker.GetOutputPort("tracked_poses"), replanner.GetInputPort("tracked_poses"))
    connect(ee_pose.GetOutputPort("X_WE_measured"), replanner.GetInputPort("X_WE_measured"))
    connect(replanner.GetOutputPort("manifold_plan"), trajectory.GetInputPort("manifold_plan"))
    connect(trajectory.GetOutputPort("progress"), replanner.GetInputPort("manifold_progress"))
    connect(trajectory.GetOutputPort("X_WE_desired"), diff_ik.GetInputPort("X_WE_desired"))
    connect(trajectory.GetOutputPort("q_nominal"), diff_ik.GetInputPort("q_nominal"))
    # The sequencer watches and selects; it is not in the pose path.
    connect(perception.GetOutputPort("perception"), sequencer.GetInputPort("perception"))
    connect(tracker.GetOutputPort("tracked_poses"), sequencer.GetInputPort("tracked_poses"))
    connect(replanner.GetOutputPort("replanner_status"), sequencer.GetInputPort("replanner_status"))
    connect(trajectory.GetOutputPort("progress"), sequencer.GetInputPort("manifold_progress"))
    connect(sequencer.GetOutputPort("status"), replanner.GetInputPort("sequencer_status"))
    connect(sequencer.GetOutputPort("reset_diff_ik"), diff_ik.GetInputPort("use_robot_state"))
    connect(sequencer.GetOutputPort("q_desired"), switch.GetInputPort("joint_trajectory"))
    connect(diff_ik.GetOutputPort("joint_positions"), switch.GetInputPort("differential_ik"))
    connect(sequencer.GetOutputPort("control_mode"), switch.get_port_selector_input_port())
    connect(switch.get_output_port(), desired.get_input_port())
    # While the part is held, the command yields to the hand's deflection (systems/compliance.py).
    connect(desired.get_output_port(), compliance.GetInputPort("desired_state"))
    connect(sequencer.GetOutputPort("status"), compliance.GetInputPort("sequencer_status"))

    # A replaced stage's own further inputs (the oracle's ground truth), exported by name.
    extra: set[str] = set()
    for name in stages:
        system = builder.GetSubsystemByName(name)
        for i in range(system.num_input_ports()):
            port = system.get_input_port(i)
            if builder.IsConnectedOrExported(port):
                continue
            if port.get_name() in extra:
                builder.ConnectInput(port.get_name(), port)
            else:
                builder.ExportInput(port, port.get_name())
                extra.add(port.get_name())

    builder.ExportOutput(compliance.GetOutputPort("desired_state"), "robot.desired_state")
    builder.ExportOutput(sequencer.GetOutputPort("suction_command"), "suction.command")
    for name, (system, port) in MONITOR_PORTS.items():
        builder.ExportOutput(builder.GetSubsystemByName(system).GetOutputPort(port), name)
    diagram = builder.Build()
    diagram.set_name("pipeline")
    return Pipeline(
        diagram=diagram,
        topology=topology_source.topology,
        latency=latency,
        robot=robot,
        ee_frame=ee,
    )


def make_cube_pipeline(scenario, station, latency: LatencyLog | None = None, topology=None):
    """The rigid tasks' pipeline (``systems/cube_task.py``): the object-level topology →
    CubePerception → CubeTaskSequencer → desired state (arm and fingers) → robot.

    Same port names as the articulated pipeline (``robot.state_estimated``, the perception
    camera's images in; ``robot.desired_state``, ``status`` out) and ``cube_scene``, its
    perceived poses, and ``planned_path``, the joint path it follows, for evaluation and
    visualization."""
    from relafford_drake.scenes.robots import home_positions, make_robot_plant
    from relafford_drake.systems.cube_task import CubePerception, CubeTaskSequencer

    latency = latency or LatencyLog()
    if topology is None:
        with latency.time("topology"):
            topology = TopologySource(scenario.instruction, scenario.reasoner or None).topology
    spec = station.robot_spec
    robot, handles = make_robot_plant(spec, end_effector="fingers")
    n = robot.num_positions()
    dt = scenario.control_period
    camera = scenario.perception.camera
    from relafford_drake.perception.cube_detection import Shapes

    c = scenario.cube_task
    # The geometric segmenter finds the cubes and the goal by colour and these known models;
    # the label one (the oracle) by the station's part labels.
    shapes = Shapes(c.cube_half_size, c.goal_marker_radius, c.goal_disc_radius)
    labels = getattr(station, "part_labels", None)
    segmenter = make_segmenter(scenario.perception.segmenter, labels, shapes)
    builder = DiagramBuilder()
    perception = builder.AddNamedSystem(
        "perception",
        CubePerception(
            station.calibrations[camera], segmenter, scenario.cube_task, topology, latency
        ),
    )
    sequencer = builder.AddNamedSystem(
        "sequencer",
        CubeTaskSequencer(
            robot,
            handles.ee_frame(robot),
            home_positions(spec),
            dt,
            scenario.cube_task,
            topology,
            latency,
            num_arm_joints=len(spec.arm_joints),
        ),
    )
    desired = builder.AddNamedSystem(
        "desired_state", StateInterpolatorWithDiscreteDerivative(n, dt, True)
    )
    builder.ExportInput(sequencer.GetInputPort("robot_state"), "robot.state_estimated")
    for port in ("color_image", "depth_image_32f", "label_image"):
        builder.ExportInput(perception.GetInputPort(port), f"{camera}.{port}")
    builder.Connect(perception.GetOutputPort("cube_scene"), sequencer.GetInputPort("cube_scene"))
    builder.Connect(sequencer.GetOutputPort("q_desired"), desired.get_input_port())
    builder.ExportOutput(desired.get_output_port(), "robot.desired_state")
    builder.ExportOutput(sequencer.GetOutputPort("status"), "status")
    builder.ExportOutput(perception.GetOutputPort("cube_scene"), "cube_scene")
    builder.ExportOutput(sequencer.GetOutputPort("planned_path"), "planned_path")
    diagram = builder.Build()
    diagram.set_name("pipeline")
    return Pipeline(
        diagram=diagram,
        topology=topology,
        latency=latency,
        robot=robot,
        ee_frame=handles.ee_frame(robot),
    )
