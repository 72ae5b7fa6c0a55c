"""One episode: build, simulate, measure, in three places with one builder.

:func:`make_episode_diagram` is the only place the episode is wired, shaped like
manipulation's ``MakeHardwareStation(scenario, meshcat)``: the station (simulated, or the
hardware station when ``scenario.hardware``), the pipeline (``pipeline.py``), connected by
port name, and in simulation the disturbance harness. :func:`simulate` runs it to
termination through ``Simulator.set_monitor`` with the scenario's ``SimulatorConfig``, and
measures the result with ``evaluation.py``, the only reader of ground truth outside
``scenes/`` besides the oracle evaluation mode (``bench/oracle.py``, wired in here only when
``scenario.oracle``). Nothing here prints; the CLI does.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

from pydrake.geometry import Meshcat
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorStatus
from pydrake.systems.framework import Diagram, DiagramBuilder, EventStatus

from relafford_drake.evaluation import (
    HeldMotion,
    ReachContacts,
    RefinedTruth,
    capture_initial_truth,
    measure,
)
from relafford_drake.graph import EpisodeResult, Phase, SequencerStatus, Topology
from relafford_drake.pipeline import Pipeline, make_pipeline
from relafford_drake.scenes.scenario import Scenario
from relafford_drake.scenes.station import Station, make_station
from relafford_drake.systems.latency import LatencyLog


@dataclass
class EpisodeDiagram:
    """The built episode: the diagram and its two halves."""

    scenario: Scenario
    diagram: Diagram
    station: Station
    pipeline: Pipeline
    meshcat: Meshcat | None = None
    # perf_counter() when building began (the "init" latency runs to the first step).
    started: float = field(default_factory=time.perf_counter)

    @property
    def topology(self) -> Topology:
        return self.pipeline.topology

    @property
    def latency(self) -> LatencyLog:
        return self.pipeline.latency

    def pipeline_output(self, name: str, root_context):
        """The value of the pipeline's exported output ``name`` (``status``, ``perception``,
        ``tracked_poses``, ``manifold_plan``, ``replanner_status``, ``X_WE_measured``,
        ``X_WE_desired``, ``reach_path``; a rigid task's: ``status``, ``cube_scene``,
        ``planned_path``)."""
        pipeline = self.diagram.GetSubsystemByName("pipeline")
        return pipeline.GetOutputPort(name).Eval(pipeline.GetMyContextFromRoot(root_context))


def make_episode_diagram(
    scenario: Scenario,
    meshcat: Meshcat | None = None,
    station: Station | None = None,
    show_truth: bool = False,
    segmenter=None,
) -> EpisodeDiagram:
    """Station + pipeline (+ the disturbance harness), wired by port name; with ``meshcat``,
    also what the pipeline thought (``systems/meshcat_overlay.py``), and with ``show_truth``
    the simulator's joint axis beside it (evaluation only).

    ``station`` defaults to ``make_station(scenario, meshcat)``; pass one to use a station
    built elsewhere (e.g. a hardware station on a given LCM); ``segmenter``, a part segmenter
    of your own for the articulated pipeline (``perception/segmentation.py``:
    ``PromptedModelSegmenter`` around a mask network). Resolves the instruction first,
    so a bad instruction raises its named error before anything is built.
    """
    started = time.perf_counter()
    latency = LatencyLog()
    from relafford_drake.systems.topology_source import TopologySource

    with latency.time("topology"):
        topology = TopologySource(scenario.instruction, scenario.reasoner or None).topology
    check_task(scenario, topology)
    station = station or make_station(scenario, meshcat)
    if scenario.task:
        from relafford_drake.pipeline import make_cube_pipeline

        pipeline = make_cube_pipeline(scenario, station, latency, topology=topology)
    else:
        stages = None
        if scenario.oracle:
            # Evaluation only (the oracle suite): perception's and the tracker's systems are
            # replaced by ones that read the simulator's part poses and joint axis.
            from relafford_drake.bench.oracle import oracle_stages

            stages = oracle_stages(station)
        pipeline = make_pipeline(
            scenario, station, latency, topology=topology, stages=stages, segmenter=segmenter
        )

    builder = DiagramBuilder()
    st = builder.AddNamedSystem("station", station.diagram)
    pl = builder.AddNamedSystem("pipeline", pipeline.diagram)
    for i in range(pl.num_input_ports()):
        port = pl.get_input_port(i)
        builder.Connect(st.GetOutputPort(port.get_name()), port)
    for i in range(pl.num_output_ports()):
        port = pl.get_output_port(i)
        if st.HasInputPort(port.get_name()):
            builder.Connect(port, st.GetInputPort(port.get_name()))
    if scenario.disturbance is not None and station.ground_truth is not None:
        from relafford_drake.scenes.disturbance import Pusher

        gt = station.ground_truth
        body = gt.root_body()
        plant_context = station.plant.CreateDefaultContext()
        inertia = body.CalcSpatialInertiaInBodyFrame(plant_context)
        R_WB = station.plant.EvalBodyPoseInWorld(plant_context, body).rotation().matrix()
        I_cm = inertia.Shift(inertia.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
        pusher = builder.AddNamedSystem(
            "pusher",
            Pusher(
                body.index(),
                scenario.disturbance,
                gt.mass(),
                p_BoBcm_B=inertia.get_com(),
                I_zz=float((R_WB @ I_cm @ R_WB.T)[2, 2])
                * gt.mass()
                / max(inertia.get_mass(), 1e-9),
                seed=scenario.random_seed,
            ),
        )
        builder.Connect(pl.GetOutputPort("status"), pusher.GetInputPort("sequencer_status"))
        builder.Connect(st.GetOutputPort("body_poses"), pusher.GetInputPort("body_poses"))
        builder.Connect(
            st.GetOutputPort("body_spatial_velocities"),
            pusher.GetInputPort("body_spatial_velocities"),
        )
        builder.Connect(
            pusher.GetOutputPort("spatial_forces"), st.GetInputPort("object.applied_spatial_force")
        )
    if meshcat is not None:
        add_meshcat_overlay(builder, meshcat, scenario, station, pipeline, show_truth)
    diagram = builder.Build()
    diagram.set_name("relafford_episode")
    return EpisodeDiagram(
        scenario=scenario,
        diagram=diagram,
        station=station,
        pipeline=pipeline,
        meshcat=meshcat,
        started=started,
    )


def add_meshcat_overlay(
    builder: DiagramBuilder,
    meshcat: Meshcat,
    scenario: Scenario,
    station: Station,
    pipeline: Pipeline,
    show_truth: bool = False,
) -> None:
    """What the pipeline thought, from its monitor ports (``systems/meshcat_overlay.py``):
    the articulated overlay, or the rigid tasks' (``CubeTaskOverlay``); with ``show_truth``,
    the simulator's joint axis beside it (evaluation only)."""
    from relafford_drake.systems.meshcat_overlay import CubeTaskOverlay, MeshcatOverlay

    pl = builder.GetSubsystemByName("pipeline")
    context = dict(topology=pipeline.topology, latency=pipeline.latency)
    if scenario.task:
        overlay = CubeTaskOverlay(meshcat, pipeline.robot, pipeline.ee_frame, **context)
        inputs = {"cube_scene": "cube_scene", "planned_path": "planned_path"}
    else:
        truth = None
        if show_truth and station.ground_truth is not None:
            gt = station.ground_truth
            X_WO = gt.object.X_WO
            truth = (X_WO @ gt.object.joint.point_O, X_WO.rotation() @ gt.object.joint.axis_O)
        overlay = MeshcatOverlay(
            meshcat, truth=truth, robot=pipeline.robot, ee_frame=pipeline.ee_frame, **context
        )
        names = ("perception", "tracked_poses", "manifold_plan", "replanner_status", "reach_path")
        inputs = {name: name for name in names}
    inputs["sequencer_status"] = "status"
    overlay = builder.AddNamedSystem("meshcat_overlay", overlay)
    for port, output in inputs.items():
        builder.Connect(pl.GetOutputPort(output), overlay.GetInputPort(port))


def check_task(scenario: Scenario, topology: Topology) -> None:
    """Refuse an instruction that asks for another kind of task than the scenario sets up
    (a cube instruction for an articulated object, or for another rigid task, and the
    reverse), with a ScenarioError that says which task the instruction is."""
    from relafford_drake.errors import ScenarioError
    from relafford_drake.knowledge.rigid_tasks import task_of

    asked = task_of(topology)
    if asked == (scenario.task or None):
        return
    if asked is None:
        raise ScenarioError(
            f"the instruction {scenario.instruction!r} is about a {topology.category}, not the "
            f"rigid task {scenario.task!r}; drop --task (and name the object with --object)"
        )
    raise ScenarioError(
        f"the instruction {scenario.instruction!r} is the rigid task {asked!r}; "
        f"run it with --task {asked}"
    )


# Segmenters that read the simulator's ground truth (the label image): oracles, never the
# product's figure.
ORACLE_SEGMENTERS = ("label",)


def perception_of(scenario: Scenario) -> dict:
    """What an episode of ``scenario`` perceives with, as its result and every bench row
    name it: ``segmenter``, ``depth_noise`` (the depth sensor's noise and dropouts on),
    ``oracle`` (any simulator ground truth stands in for perception) and ``oracles`` (which:
    "label image" for the label segmenter, "ground-truth poses and axis" for the
    evaluation-only ``oracle`` mode). Read from the scenario itself, never from defaults."""
    segmenter = scenario.perception.segmenter
    oracles = []
    if segmenter in ORACLE_SEGMENTERS:
        oracles.append("label image")
    if scenario.oracle:
        oracles.append("ground-truth poses and axis")
    return {
        "segmenter": segmenter,
        "depth_noise": bool(scenario.depth_noise.enabled),
        "oracle": bool(oracles),
        "oracles": oracles,
    }


def simulate(
    episode: EpisodeDiagram,
    record: str | None = None,
    alongside: Simulator | None = None,
    step: float = 0.01,
) -> EpisodeResult:
    """Simulate ``episode`` until the sequencer is done or failed (then ``settle_time`` more,
    so the object comes to rest before it is measured) or ``max_sim_time`` passes, and
    measure it. With ``record`` and a Meshcat, writes a self-contained HTML recording.

    ``alongside`` is another diagram's simulator that runs beside the episode's, as another
    process on the robot's network would (the simulated driver behind a hardware station,
    on a shared in-process LCM: ``scenes/hardware_station.py``): it is initialized first, so
    that its first messages are there when the station waits for them, then the two advance
    in turns, ``step`` s at a time, it first."""
    scenario = episode.scenario
    simulator = Simulator(episode.diagram)
    ApplySimulatorConfig(scenario.simulator_config, simulator)
    root = simulator.get_mutable_context()
    pipeline = episode.diagram.GetSubsystemByName("pipeline")
    status_port = pipeline.GetOutputPort("status")
    ended = {"at": None, "timed_out": False}
    held = HeldMotion(episode.station)
    contacts = ReachContacts(episode.station)
    refined = RefinedTruth(episode.station)
    # A rigid task's pipeline has no replanner.
    planner_port = (
        pipeline.GetOutputPort("replanner_status")
        if pipeline.HasOutputPort("replanner_status")
        else None
    )

    def monitor(root_context):
        status: SequencerStatus = status_port.Eval(pipeline.GetMyContextFromRoot(root_context))
        t = root_context.get_time()
        if status.phase != Phase.PERCEIVE and ended.get("moving") is None:
            # The first command that moves the robot (the reach, planned): wall time since
            # the episode began to be built.
            ended["moving"] = time.perf_counter()
            episode.latency.record("first_motion", (ended["moving"] - episode.started) * 1e3)
        held.observe(status.phase, root_context)
        contacts.observe(status.phase, root_context)
        if status.phase == Phase.EXECUTE and planner_port is not None:
            refined.observe(
                planner_port.Eval(pipeline.GetMyContextFromRoot(root_context)), root_context
            )
        if status.phase in (Phase.DONE, Phase.FAILED):
            ended["at"] = t if ended["at"] is None else ended["at"]
            if t >= ended["at"] + scenario.settle_time:
                return EventStatus.ReachedTermination(episode.diagram, status.phase.value)
        elif t >= scenario.max_sim_time:
            ended["timed_out"] = True
            return EventStatus.ReachedTermination(episode.diagram, "timeout")
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    if alongside is not None:
        alongside.Initialize()
    simulator.Initialize()
    episode.latency.record("init", (time.perf_counter() - episode.started) * 1e3)
    initial = capture_initial_truth(episode.station, root)
    meshcat = episode.meshcat if record else None
    if meshcat is not None:
        meshcat.StartRecording(set_visualizations_while_recording=False)
    t_end = scenario.max_sim_time + scenario.settle_time
    if alongside is None:
        simulator.AdvanceTo(t_end)
    else:
        t, ended_by_monitor = root.get_time(), False
        while t < t_end - 1e-9 and not ended_by_monitor:
            t = min(t + step, t_end)
            alongside.AdvanceTo(t)
            reason = simulator.AdvanceTo(t).reason()
            ended_by_monitor = reason == SimulatorStatus.ReturnReason.kReachedTerminationCondition
    if meshcat is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
        with open(record, "w") as f:
            f.write(meshcat.StaticHtml())
    if scenario.task:
        from relafford_drake.evaluation_cubes import measure_cube_task

        result = measure_cube_task(
            episode, root, ended["timed_out"], time.perf_counter() - episode.started
        )
    else:
        result = measure(
            episode,
            root,
            initial,
            ended["timed_out"],
            time.perf_counter() - episode.started,
            held,
            contacts,
            refined,
        )
    return dataclasses.replace(result, perception=perception_of(scenario))


def run_episode(
    scenario: Scenario,
    meshcat: Meshcat | None = None,
    record: str | None = None,
    show_truth: bool = False,
) -> EpisodeResult:
    """Build and simulate one episode of ``scenario``; returns its EpisodeResult."""
    return simulate(make_episode_diagram(scenario, meshcat, show_truth=show_truth), record=record)
