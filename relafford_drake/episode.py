"""One episode: build station + pipeline, simulate closed loop, measure against ground truth.

The pipeline (TopologySource → PerceptionSystem → PoseTracker → Replanner →
ManifoldTrajectorySource → Sequencer → differential IK → joint PD) sees only the station's
robot-side ports: camera images, joint states, the vacuum switch, and its own commands.
Ground truth (object pose, joint axis and angle) is read here, after the fact, for the
result, and by the disturbance that knocks the object.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
)
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import StateInterpolatorWithDiscreteDerivative

from relafford_drake.errors import UnknownObjectError
from relafford_drake.graph import Direction, EpisodeResult, JointType, Phase, SequencerStatus
from relafford_drake.perception.segmentation import LabelImageSegmenter
from relafford_drake.scenes.objects import GeneratedObject, generate
from relafford_drake.scenes.robots import make_robot_plant
from relafford_drake.scenes.scenario import Disturbance, Scenario
from relafford_drake.scenes.station import Station, make_station, quiet_drake_parser_warnings
from relafford_drake.systems.command_mux import JointCommandMux
from relafford_drake.systems.differential_ik import GuidedDifferentialIK
from relafford_drake.systems.end_effector import EndEffectorPose
from relafford_drake.systems.latency import LatencyLog
from relafford_drake.systems.manifold_trajectory_source import ManifoldTrajectorySource
from relafford_drake.systems.perception_system import PerceptionSystem
from relafford_drake.systems.pose_tracker import PoseTracker
from relafford_drake.systems.replanner import Replanner
from relafford_drake.systems.sequencer import Sequencer
from relafford_drake.systems.topology_source import TopologySource


@dataclass
class EpisodeDiagram:
    """The built episode and handles the runner needs."""

    diagram: object
    station: Station
    topology_source: TopologySource
    perception: PerceptionSystem
    tracker: PoseTracker
    replanner: Replanner
    sequencer: Sequencer
    diff_ik: GuidedDifferentialIK
    interpolator: StateInterpolatorWithDiscreteDerivative
    pusher: LeafSystem | None
    latency: LatencyLog


class Pusher(LeafSystem):
    """Evaluation harness: shoves the object's root body ``delay`` s into the execute phase.

    Not part of the pipeline; it reads the sequencer's phase only to time the knock.
    """

    def __init__(self, body_index, disturbance: Disturbance, mass: float, mu: float = 0.8):
        super().__init__()
        self._body = body_index
        self._d = disturbance
        direction = np.asarray(disturbance.direction, float)
        self._direction = direction / np.linalg.norm(direction)
        # Enough to overcome friction and cover `distance` in `duration` if unopposed.
        self._force = mass * (mu * 9.81 + 4.0 * disturbance.distance / disturbance.duration**2)
        self._status = self.DeclareAbstractInputPort(
            "sequencer_status", AbstractValue.Make(SequencerStatus())
        )
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc,
        )

    def _calc(self, context, output) -> None:
        status: SequencerStatus = self._status.Eval(context)
        forces = []
        tau = context.get_time() - status.t_phase - self._d.delay
        if status.phase == Phase.EXECUTE and 0.0 <= tau <= self._d.duration:
            f = ExternallyAppliedSpatialForce()
            f.body_index = self._body
            f.p_BoBq_B = np.zeros(3)
            f.F_Bq_W = SpatialForce(np.zeros(3), self._force * self._direction)
            forces.append(f)
        output.set_value(forces)


def build_episode(
    scenario: Scenario,
    obj: GeneratedObject | None = None,
    meshcat: Meshcat | None = None,
    latency: LatencyLog | None = None,
) -> EpisodeDiagram:
    """Station + pipeline, wired; raises the knowledge base's errors for bad instructions."""
    quiet_drake_parser_warnings()
    latency = latency or LatencyLog()
    with latency.time("topology"):
        topology_source = TopologySource(scenario.instruction, scenario.reasoner or None)
    obj = obj or load_object(scenario)
    station = make_station(scenario, obj, meshcat)
    robot, handles = make_robot_plant(station.robot.spec)
    ee = handles.ee_frame(robot)
    dt = scenario.control_period

    builder = DiagramBuilder()
    st = builder.AddNamedSystem("station", station.diagram)
    builder.AddNamedSystem("topology_source", topology_source)
    # The label image stands in for a text-prompted segmentation model (see segmentation.py).
    segmenter = LabelImageSegmenter(station.part_labels)
    cam = station.calibrations["static_camera"]
    perception = builder.AddNamedSystem(
        "perception", PerceptionSystem(cam, segmenter, period=0.05, latency=latency)
    )
    tracker = builder.AddNamedSystem(
        "pose_tracker", PoseTracker(cam, segmenter, period=scenario.tracker_period, latency=latency)
    )
    ee_pose = builder.AddNamedSystem("end_effector_pose", EndEffectorPose(robot, ee))
    replanner = builder.AddNamedSystem(
        "replanner",
        Replanner(
            period=scenario.tracker_period,
            max_translation=scenario.replan_translation if scenario.replanning else np.inf,
            max_rotation=np.radians(scenario.replan_rotation_deg)
            if scenario.replanning
            else np.inf,
            max_completions=2 if scenario.replanning else 0,
            latency=latency,
            robot=robot,
            ee_frame=ee,
        ),
    )
    trajectory = builder.AddNamedSystem(
        "manifold_trajectory_source",
        ManifoldTrajectorySource(
            scenario.revolute_rate,
            scenario.prismatic_rate,
            q_rest=np.array(station.robot.spec.q_home, float),
        ),
    )
    sequencer = builder.AddNamedSystem(
        "sequencer",
        Sequencer(
            robot,
            ee,
            period=dt,
            X_WE_initial=_home_pose(robot, ee, station),
            q_initial=np.array(station.robot.spec.q_home, float),
            pregrasp_distance=scenario.pregrasp_distance,
            latency=latency,
        ),
    )
    diff_ik = builder.AddNamedSystem("differential_ik", _make_diff_ik(robot, ee, station, dt))
    interpolator = builder.AddNamedSystem(
        "desired_state",
        StateInterpolatorWithDiscreteDerivative(
            robot.num_positions(), dt, suppress_initial_transient=True
        ),
    )

    c = builder.Connect
    for port in ("color_image", "depth_image_32f", "label_image"):
        c(st.GetOutputPort(f"static_camera.{port}"), perception.GetInputPort(port))
    for port in ("depth_image_32f", "label_image"):
        c(st.GetOutputPort(f"static_camera.{port}"), tracker.GetInputPort(port))
    c(topology_source.GetOutputPort("topology"), perception.GetInputPort("topology"))
    c(st.GetOutputPort("robot.state_estimated"), ee_pose.GetInputPort("robot_state"))
    c(perception.GetOutputPort("perception"), tracker.GetInputPort("perception"))
    c(ee_pose.GetOutputPort("X_WE_measured"), tracker.GetInputPort("X_WE_measured"))
    c(st.GetOutputPort("suction.vacuum"), tracker.GetInputPort("vacuum"))
    c(perception.GetOutputPort("perception"), replanner.GetInputPort("perception"))
    c(tracker.GetOutputPort("tracked_poses"), replanner.GetInputPort("tracked_poses"))
    c(ee_pose.GetOutputPort("X_WE_measured"), replanner.GetInputPort("X_WE_measured"))
    c(sequencer.GetOutputPort("status"), replanner.GetInputPort("sequencer_status"))
    c(replanner.GetOutputPort("manifold_plan"), trajectory.GetInputPort("manifold_plan"))
    c(trajectory.GetOutputPort("progress"), replanner.GetInputPort("manifold_progress"))
    c(st.GetOutputPort("robot.state_estimated"), replanner.GetInputPort("robot_state"))
    c(trajectory.GetOutputPort("q_nominal"), diff_ik.GetInputPort("q_nominal"))
    c(perception.GetOutputPort("perception"), sequencer.GetInputPort("perception"))
    c(tracker.GetOutputPort("tracked_poses"), sequencer.GetInputPort("tracked_poses"))
    c(st.GetOutputPort("robot.state_estimated"), sequencer.GetInputPort("robot_state"))
    c(ee_pose.GetOutputPort("X_WE_measured"), sequencer.GetInputPort("X_WE_measured"))
    c(st.GetOutputPort("suction.vacuum"), sequencer.GetInputPort("vacuum"))
    c(replanner.GetOutputPort("manifold_plan"), sequencer.GetInputPort("manifold_plan"))
    c(trajectory.GetOutputPort("X_WE_desired"), sequencer.GetInputPort("manifold_X_WE_desired"))
    c(trajectory.GetOutputPort("progress"), sequencer.GetInputPort("manifold_progress"))
    c(sequencer.GetOutputPort("X_WE_desired"), diff_ik.GetInputPort("X_WE_desired"))
    mux = builder.AddNamedSystem("joint_command_mux", JointCommandMux(robot.num_positions()))
    c(st.GetOutputPort("robot.state_estimated"), diff_ik.GetInputPort("robot_state"))
    c(sequencer.GetOutputPort("use_robot_state"), diff_ik.GetInputPort("use_robot_state"))
    c(diff_ik.GetOutputPort("joint_positions"), mux.GetInputPort("q_diff_ik"))
    c(sequencer.GetOutputPort("q_desired"), mux.GetInputPort("q_joint"))
    c(sequencer.GetOutputPort("use_joint_command"), mux.GetInputPort("select"))
    c(mux.GetOutputPort("q_desired"), interpolator.get_input_port())
    c(interpolator.get_output_port(), st.GetInputPort("robot.desired_state"))
    c(sequencer.GetOutputPort("suction_command"), st.GetInputPort("suction.command"))

    pusher = None
    if scenario.disturbance is not None:
        root = station.plant.GetBodyByName(obj.root_link, station.object_instance)
        mass = sum(
            station.plant.get_body(b).default_mass()
            for b in station.plant.GetBodyIndices(station.object_instance)
        )
        pusher = builder.AddNamedSystem("pusher", Pusher(root.index(), scenario.disturbance, mass))
        c(sequencer.GetOutputPort("status"), pusher.GetInputPort("sequencer_status"))
        c(pusher.GetOutputPort("spatial_forces"), st.GetInputPort("object.applied_spatial_force"))

    diagram = builder.Build()
    diagram.set_name("relafford_episode")
    return EpisodeDiagram(
        diagram=diagram,
        station=station,
        topology_source=topology_source,
        perception=perception,
        tracker=tracker,
        replanner=replanner,
        sequencer=sequencer,
        diff_ik=diff_ik,
        interpolator=interpolator,
        pusher=pusher,
        latency=latency,
    )


def _home_pose(robot, ee, station: Station) -> RigidTransform:
    context = robot.CreateDefaultContext()
    robot.SetPositions(context, np.array(station.robot.spec.q_home, float))
    return ee.CalcPoseInWorld(context)


def _make_diff_ik(robot, ee, station: Station, dt: float) -> GuidedDifferentialIK:
    spec = station.robot.spec
    n = robot.num_positions()
    params = DifferentialInverseKinematicsParameters(n, n)
    params.set_time_step(dt)
    q_home = np.array(spec.q_home, float)
    params.set_nominal_joint_position(q_home)
    n_arm = len(spec.arm_joints)
    v = np.array(spec.velocity_limits, float)
    v[n_arm:] = 0.0  # fingers stay where they are: the suction cup does the grasping
    params.set_joint_velocity_limits((-v, v))
    params.set_joint_position_limits(
        (robot.GetPositionLowerLimits(), robot.GetPositionUpperLimits())
    )
    params.set_end_effector_angular_speed_limit(2.0)
    params.set_end_effector_translational_velocity_limits(-0.6 * np.ones(3), 0.6 * np.ones(3))
    # Null-space pull towards the planned joint path (GuidedDifferentialIK's q_nominal).
    params.set_joint_centering_gain(1.0 * np.eye(n))
    return GuidedDifferentialIK(robot, ee, dt, params)


def load_object(scenario: Scenario) -> GeneratedObject:
    """A procedural category by name, or a PartNet-Mobility folder (see scenes.partnet)."""
    from pathlib import Path

    folder = Path(scenario.object).expanduser()
    if folder.is_dir():
        from relafford_drake.scenes.partnet import load_partnet

        obj = load_partnet(folder, np.random.default_rng(scenario.random_seed))
    else:
        obj = generate(scenario.object, scenario.random_seed)
    if scenario.object_state == "open":
        q_open = obj.params.get("q_open")
        if q_open is None:
            raise UnknownObjectError(f"object {obj.category!r} has no open start state")
        obj = dataclasses.replace(obj, q0=float(q_open) * obj.joint.sign)
    elif scenario.object_state != "closed":
        raise UnknownObjectError(
            f"unknown object_state {scenario.object_state!r}; use 'closed' or 'open'"
        )
    return obj


def _axis_errors(ep: EpisodeDiagram, root_context, X_WO0: RigidTransform):
    """Angle (deg) and line distance (cm) between the estimated and the true joint axis."""
    graph = (
        ep.perception.GetOutputPort("perception")
        .Eval(ep.perception.GetMyContextFromRoot(root_context))
        .graph
    )
    if graph is None:
        return None, None
    gt = ep.station.object.joint
    u_true = X_WO0.rotation() @ gt.axis_O
    X_WA = graph.anchor.X_WP
    u_est = X_WA.rotation() @ (graph.axis.u_A / np.linalg.norm(graph.axis.u_A))
    angle = float(np.degrees(np.arccos(np.clip(u_est @ u_true, -1.0, 1.0))))
    if gt.joint == JointType.PRISMATIC:
        return angle, None
    p_true = X_WO0 @ gt.point_O
    p_est = X_WA @ graph.axis.p_A
    # Point of the estimated axis closest to the primary, then its distance to the true axis.
    c = graph.primary.X_WP.translation()
    p_near = p_est + ((c - p_est) @ u_est) * u_est
    d = np.linalg.norm(np.cross(p_near - p_true, u_true))
    return angle, float(100.0 * d)


def _estimated_delta(ep: EpisodeDiagram, root_context, planner_state) -> float | None:
    """The pipeline's own estimate of the achieved joint change (tracked anchor, hand FK)."""
    from relafford_drake.planning.replanning import achieved_coordinate

    plan = planner_state.plan
    tracked = ep.tracker.GetOutputPort("tracked_poses").Eval(
        ep.tracker.GetMyContextFromRoot(root_context)
    )
    if plan is None or tracked.poses is None:
        return None
    ee = ep.diagram.GetSubsystemByName("end_effector_pose")
    X_WE = ee.GetOutputPort("X_WE_measured").Eval(ee.GetMyContextFromRoot(root_context))
    if ep.sequencer.GetOutputPort("status").Eval(
        ep.sequencer.GetMyContextFromRoot(root_context)
    ).phase in (Phase.RELEASE, Phase.DONE):
        X_WE = ep.sequencer.memory(ep.sequencer.GetMyContextFromRoot(root_context)).X_WE_release
    if X_WE is None:
        return None
    return round(float(achieved_coordinate(plan, tracked.poses.X_WA, X_WE)), 4)


def run_episode(
    scenario: Scenario,
    meshcat: bool | Meshcat = False,
    record: str | None = None,
    verbose: bool = False,
) -> EpisodeResult:
    """Simulate one episode of ``scenario`` and measure it. Returns an EpisodeResult."""
    wall0 = time.perf_counter()
    latency = LatencyLog()
    viz = None
    if isinstance(meshcat, Meshcat):
        viz = meshcat
    elif meshcat or record:
        viz = Meshcat()
        if verbose:
            print(f"Meshcat: {viz.web_url()}")
    ep = build_episode(scenario, meshcat=viz, latency=latency)
    topology = ep.topology_source.topology
    st = ep.station
    if verbose:
        t = topology
        print(
            f"topology: {t.category}: primary '{t.primary}' -> anchor '{t.anchor}', "
            f"{t.joint.value} ({t.action.value}, {t.direction.value}, "
            f"q_target {t.q_target:+.3f}, axis rule {t.axis_rule.value})"
        )

    simulator = Simulator(ep.diagram)
    root = simulator.get_mutable_context()
    st.set_default_context(root)
    q_home = np.array(st.robot.spec.q_home, float)
    ep.interpolator.set_initial_position(ep.interpolator.GetMyMutableContextFromRoot(root), q_home)
    simulator.Initialize()
    latency.record("init", (time.perf_counter() - wall0) * 1e3)
    X_WO0 = st.object_root_pose(root)
    q0 = st.object_joint_position(root)
    if viz is not None and record:
        viz.StartRecording(set_visualizations_while_recording=False)

    seq_context = ep.sequencer.GetMyContextFromRoot(root)
    status_port = ep.sequencer.GetOutputPort("status")
    dt = scenario.control_period
    t = 0.0
    timeout = False
    t_end = None
    while True:
        t += dt
        simulator.AdvanceTo(t)
        status: SequencerStatus = status_port.Eval(seq_context)
        if status.phase in (Phase.DONE, Phase.FAILED):
            t_end = t_end or t + 0.5  # let the object settle before measuring
            if t >= t_end:
                break
        if t >= scenario.max_sim_time:
            timeout = True
            break

    if viz is not None and record:
        viz.StopRecording()
        viz.PublishRecording()
        with open(record, "w") as f:
            f.write(viz.StaticHtml())

    delta = st.object_joint_position(root) - q0
    want_open = topology.direction == Direction.OPEN
    success = bool(delta >= 0.1) if want_open else bool(delta <= -0.1)
    tol = np.radians(5.0) if topology.joint != JointType.PRISMATIC else 0.05
    failure = status.failure
    if timeout and failure is None:
        failure = f"timeout: still in phase '{status.phase.value}' after {scenario.max_sim_time} s"
    if failure is None and not success:
        failure = f"joint moved {delta:+.3f}, short of the 0.1 success threshold"
    angle, dist = _axis_errors(ep, root, X_WO0)
    planner_state = ep.replanner.GetOutputPort("manifold_plan").Eval(
        ep.replanner.GetMyContextFromRoot(root)
    )
    replans = planner_state.replans
    q_estimated = _estimated_delta(ep, root, planner_state)
    summary = latency.summary()
    result = EpisodeResult(
        instruction=scenario.instruction,
        seed=scenario.random_seed,
        robot=st.robot.spec.name,
        category=st.object.category,
        success=success,
        reached_target=bool(abs(delta - topology.q_target) <= tol),
        joint_type=topology.joint.value,
        joint_delta=round(float(delta), 4),
        q_target=round(float(topology.q_target), 4),
        topology={
            "category": topology.category,
            "primary": topology.primary,
            "anchor": topology.anchor,
            "action": topology.action.value,
            "joint": topology.joint.value,
            "axis_rule": topology.axis_rule.value,
            "direction": topology.direction.value,
        },
        phases=list(status.log),
        replans=int(replans),
        latency_ms={
            "init": latency.mean("init"),
            "topology": latency.mean("topology"),
            "perception": latency.mean("perception"),
            "tracking": latency.mean("tracking"),
            "replan": latency.mean("replan"),
            "control": latency.mean("control"),
            "tracking_hz_sim": round(1.0 / scenario.tracker_period, 2),
            "detail": summary,
        },
        failure_reason=None if success else failure,
        axis_error_deg=None if angle is None else round(angle, 3),
        axis_distance_cm=None if dist is None else round(dist, 3),
        sequencer_failure=status.failure,
        joint_delta_estimated=q_estimated,
        completion_replans=int(planner_state.completions),
        object_displacement_m=round(
            float(np.linalg.norm(st.object_root_pose(root).translation() - X_WO0.translation())), 4
        ),
        sim_time_s=round(t, 3),
        wall_time_s=round(time.perf_counter() - wall0, 3),
    )
    if verbose:
        _print_result(result)
    return result


def _print_result(r: EpisodeResult) -> None:
    print("phases: " + " -> ".join(f"{p['phase']}@{p['t']:.2f}s" for p in r.phases))
    lat = r.latency_ms
    print(
        "latency (ms): "
        + ", ".join(
            f"{k} {v:.1f}"
            for k, v in lat.items()
            if isinstance(v, float | int) and k != "tracking_hz_sim"
        )
    )
    if r.axis_error_deg is not None:
        extra = f", {r.axis_distance_cm:.2f} cm" if r.axis_distance_cm is not None else ""
        print(f"axis error: {r.axis_error_deg:.2f} deg{extra}")
    unit = "m" if r.joint_type == "prismatic" else "rad"
    verdict = "SUCCESS" if r.success else f"FAILED ({r.failure_reason})"
    print(
        f"joint moved {r.joint_delta:+.3f} {unit} (target {r.q_target:+.3f}); replans {r.replans}; "
        f"{r.sim_time_s:.1f} s simulated in {r.wall_time_s:.1f} s: {verdict}"
    )
