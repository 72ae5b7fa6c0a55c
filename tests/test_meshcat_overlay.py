"""The Meshcat overlay (systems/meshcat_overlay.py): the layers it draws, from the pipeline's
monitor values, on a real Meshcat server (localhost)."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource

from relafford_drake.graph import (
    JointType,
    ManifoldPlan,
    PartObservation,
    PerceptionState,
    ScrewAxis,
)
from relafford_drake.systems.meshcat_overlay import ROOT, MeshcatOverlay, plan_path_W


@pytest.fixture(scope="module")
def meshcat():
    return Meshcat()


def _plan(version: int, q_goal: float = 1.0) -> ManifoldPlan:
    axis = ScrewAxis(JointType.REVOLUTE, np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.3, 0.0]))
    return ManifoldPlan(
        X_WA=RigidTransform([0.6, 0.0, 0.2]),
        axis=axis,
        X_WE0=RigidTransform([0.6, 0.0, 0.2]),
        q_goal=q_goal,
        q_offset=0.0,
        t_start=0.0,
        version=version,
    )


def test_a_planned_path_follows_the_arc_about_the_hinge():
    path = plan_path_W(_plan(0, q_goal=np.pi / 2))
    hinge = np.array([0.6, 0.3, 0.2])
    radii = np.linalg.norm(path - hinge[:, None], axis=0)
    assert np.allclose(radii, 0.3) and np.allclose(path[:, 0], [0.6, 0.0, 0.2])
    assert np.allclose(path[:, -1], [0.9, 0.3, 0.2])  # a quarter turn about +z


def _graph():
    from relafford_drake.graph import OrientedBox, RelationalGraph
    from relafford_drake.knowledge.reasoners import get_reasoner

    topology = get_reasoner("rules").resolve("open the microwave door")[0]
    box = OrientedBox(RigidTransform(), np.array([0.1, 0.1, 0.1]))
    pts = np.random.default_rng(0).uniform(-0.05, 0.05, (200, 3)) + [0.6, 0.0, 0.2]
    part = PartObservation("door handle", RigidTransform([0.6, 0.0, 0.2]), box, pts)
    anchor = PartObservation("microwave body", RigidTransform([0.8, 0.0, 0.2]), box, pts + 0.2)
    return RelationalGraph(topology, part, anchor, _plan(0).axis, RigidTransform(), time=0.1)


def _overlay(meshcat, plan_version: int | None):
    builder = DiagramBuilder()
    overlay = builder.AddSystem(MeshcatOverlay(meshcat, truth=([0.6, 0.3, 0.2], [0, 0, 1])))
    values = {
        "perception": PerceptionState(graph=_graph()),
        "tracked_poses": None,
        "manifold_plan": None if plan_version is None else _plan(plan_version),
        "replanner_status": None,
    }
    for name, value in values.items():
        source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(value)))
        builder.Connect(source.get_output_port(), overlay.GetInputPort(name))
    return Simulator(builder.Build())


def test_the_overlay_draws_each_layer_once_the_graph_and_a_plan_exist(meshcat):
    sim = _overlay(meshcat, plan_version=0)
    sim.AdvanceTo(0.3)
    for layer in ("primary/triad/x", "anchor/triad/z", "anchor/axis/shaft", "anchor/axis/head",
                  "points/primary", "points/anchor", "plan/v0", "truth/axis/shaft"):  # fmt: skip
        assert meshcat.HasPath(f"{ROOT}/{layer}"), layer
    assert not meshcat.HasPath(f"{ROOT}/anchor/refined_axis")
    # A new overlay starts from a clean tree, and draws no plan before there is one.
    sim = _overlay(meshcat, plan_version=None)
    sim.AdvanceTo(0.3)
    assert meshcat.HasPath(f"{ROOT}/anchor/axis/shaft")
    assert not meshcat.HasPath(f"{ROOT}/plan/v0")


# --- the reach, the text panel, the rigid tasks ----------------------------------------------


@pytest.fixture(scope="module")
def panda():
    from relafford_drake.scenes.robots import make_robot_plant, robot_spec

    spec = robot_spec("panda")
    plant, handles = make_robot_plant(spec)
    return plant, handles.ee_frame(plant), np.array(spec.q_home)


def _ee_position(plant, frame, q):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return frame.CalcPoseInWorld(context).translation()


def _reach(q0, t_planned=0.2):
    from relafford_drake.graph import PlannedJointPath

    q1 = q0.copy()
    q1[0] += 0.6
    s = np.linspace(0.0, 1.0, 20)[:, None]
    return PlannedJointPath(t_planned, t_planned + 2.0 * s.ravel(), q0 + s * (q1 - q0), True), q1


def test_a_joint_path_is_drawn_where_forward_kinematics_puts_the_hand(panda):
    from relafford_drake.systems.meshcat_overlay import joint_path_W

    plant, ee, q0 = panda
    reach, q1 = _reach(q0)
    points = joint_path_W(plant, ee, reach.qs)
    assert points.shape == (3, 20)
    np.testing.assert_allclose(points[:, 0], _ee_position(plant, ee, q0), atol=1e-12)
    np.testing.assert_allclose(points[:, -1], _ee_position(plant, ee, q1), atol=1e-12)
    # Turning joint 1 (about the vertical) keeps the hand's height and its distance from it.
    assert np.ptp(points[2]) < 1e-9 and np.ptp(np.linalg.norm(points[:2], axis=0)) < 1e-9


def test_the_text_lines_give_the_phase_the_topology_and_the_latencies():
    from relafford_drake.graph import Phase, SequencerStatus
    from relafford_drake.systems.latency import LatencyLog
    from relafford_drake.systems.meshcat_overlay import text_image, text_lines

    latency = LatencyLog()
    latency.record("perception", 812.0)
    latency.record("tracking", 30.0)
    latency.record("tracking", 50.0)
    latency.record("init", 900.0)  # not a stage the panel shows
    status = SequencerStatus(phase=Phase.REACH, t_phase=0.51, failure=None)
    lines = text_lines(_graph().topology, status, latency, t=1.25)
    assert lines[0] == "t   1.2 s   phase: reach (since 0.51 s)"
    assert lines[1] == "door handle -> microwave body: revolute (rotate, q_target +1.05)"
    assert lines[2] == "latency ms (mean): perception 812.0, tracking 40.0"
    failed = SequencerStatus(phase=Phase.FAILED, t_phase=3.0, failure="grasp_failed: no seal")
    assert text_lines(None, failed)[1] == "failed: grasp_failed: no seal"
    image = text_image(lines)
    assert image.shape == (140, 1024, 4)
    dark = image[..., 0] < 128
    # Ink on each of the three rows of text, and a white margin.
    assert all(dark[r * 40 + 5 : r * 40 + 40].sum() > 500 for r in range(3))
    assert not dark[:, :10].any()


def _overlay_with(meshcat, panda, values, phase_at=None):
    """MeshcatOverlay with all six inputs fixed (the sequencer's status from ``phase_at``)."""
    from relafford_drake.graph import Phase, SequencerStatus
    from relafford_drake.systems.latency import LatencyLog

    plant, ee, _ = panda
    latency = LatencyLog()
    latency.record("perception", 30.0)
    builder = DiagramBuilder()
    graph = _graph()
    overlay = builder.AddSystem(
        MeshcatOverlay(meshcat, robot=plant, ee_frame=ee, topology=graph.topology, latency=latency)
    )
    values = {
        "perception": PerceptionState(graph=graph),
        "tracked_poses": None,
        "manifold_plan": None,
        "replanner_status": None,
        "sequencer_status": SequencerStatus(phase=Phase.REACH, t_phase=0.2),
        **values,
    }
    for name, value in values.items():
        source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(value)))
        builder.Connect(source.get_output_port(), overlay.GetInputPort(name))
    return Simulator(builder.Build())


class Spy:
    """A Meshcat that notes each call (name, args) before making it."""

    def __init__(self, meshcat):
        self.meshcat, self.calls = meshcat, []

    def __getattr__(self, name):
        def call(*args, **kwargs):
            self.calls.append((name, args))
            return getattr(self.meshcat, name)(*args, **kwargs)

        return call


def test_the_reach_and_the_text_panel_are_drawn_from_the_sequencers_ports(meshcat, panda):
    from relafford_drake.systems.meshcat_overlay import REACH_RGBA, joint_path_W

    plant, ee, q0 = panda
    reach, _ = _reach(q0)
    spy = Spy(meshcat)
    sim = _overlay_with(spy, panda, {"reach_path": reach})
    sim.AdvanceTo(0.3)
    lines = [args for name, args in spy.calls if name == "SetLine"]
    assert [args[0] for args in lines] == [f"{ROOT}/reach/t0.200"]  # drawn once, in grey
    np.testing.assert_allclose(lines[0][1], joint_path_W(plant, ee, reach.qs))
    assert lines[0][3] == REACH_RGBA
    visible = [a for n, a in spy.calls if n == "SetProperty" and a[0].endswith("reach/t0.200")]
    assert [(a[2], a[3]) for a in visible] == [(False, 0.0), (True, 0.0)]  # from its time
    assert meshcat.HasPath(f"{ROOT}/text/0")
    # One panel per phase, rewritten at most once a second while the phase lasts.
    assert not meshcat.HasPath(f"{ROOT}/text/1")
    sim.AdvanceTo(1.05)
    assert meshcat.HasPath(f"{ROOT}/text/1") and not meshcat.HasPath(f"{ROOT}/text/2")
    # The panel is a textured mesh: its PNG is embedded in the page (and in a recording).
    assert "data:image/png" in meshcat.StaticHtml()
    # No reach (outside the reach phase): no reach layer.
    sim = _overlay_with(meshcat, panda, {"reach_path": None})
    sim.AdvanceTo(0.3)
    assert not meshcat.HasPath(f"{ROOT}/reach")


def test_the_rigid_tasks_overlay_draws_the_perceived_cubes_and_the_planned_path(meshcat, panda):
    from relafford_drake.graph import Phase, SequencerStatus
    from relafford_drake.systems.cube_task import CubeScene
    from relafford_drake.systems.meshcat_overlay import CubeTaskOverlay, joint_path_W

    plant, ee, q0 = panda
    path, _ = _reach(q0, t_planned=0.0)
    builder = DiagramBuilder()
    spy = Spy(meshcat)
    overlay = builder.AddSystem(CubeTaskOverlay(spy, plant, ee))
    values = {
        "cube_scene": CubeScene(X_WP=RigidTransform([0.5, 0.1, 0.02]), X_WA=None),
        "planned_path": path,
        "sequencer_status": SequencerStatus(phase=Phase.PERCEIVE),
    }
    for name, value in values.items():
        source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(value)))
        builder.Connect(source.get_output_port(), overlay.GetInputPort(name))
    Simulator(builder.Build()).AdvanceTo(0.25)
    drawn = {args[0] for name, args in spy.calls if name in ("SetObject", "SetLine")}
    for layer in ("cubes/primary/x", "cubes/primary/z", "cubes/path/t0.000", "text/0"):
        assert f"{ROOT}/{layer}" in drawn, layer
    assert not meshcat.HasPath(f"{ROOT}/cubes/anchor")  # the goal not seen yet
    (line,) = [args for name, args in spy.calls if name == "SetLine"]
    np.testing.assert_allclose(line[1], joint_path_W(plant, ee, path.qs))
    # The triad follows the perceived cube.
    poses = [a[1] for n, a in spy.calls if n == "SetTransform" and a[0] == f"{ROOT}/cubes/primary"]
    assert len(poses) == 3 and np.allclose(poses[-1].translation(), [0.5, 0.1, 0.02])


@pytest.mark.parametrize("name", ["microwave", "push_cube"])
def test_the_episode_builder_wires_each_task_familys_overlay(meshcat, name):
    """make_episode_diagram with a Meshcat: the articulated overlay with the reach and the
    text panel connected, or, for a rigid task, the cube overlay; all its inputs connected."""
    from relafford_drake.episode import make_episode_diagram
    from relafford_drake.scenes.scenario import load_scenario
    from relafford_drake.systems.meshcat_overlay import CubeTaskOverlay

    episode = make_episode_diagram(load_scenario(name), meshcat)
    overlay = episode.diagram.GetSubsystemByName("meshcat_overlay")
    assert isinstance(overlay, CubeTaskOverlay) == (name == "push_cube")
    context = overlay.GetMyContextFromRoot(episode.diagram.CreateDefaultContext())
    names = {overlay.get_input_port(i).get_name() for i in range(overlay.num_input_ports())}
    assert "sequencer_status" in names and ("reach_path" in names) == (name == "microwave")
    for port in names:
        assert overlay.GetInputPort(port).HasValue(context), port


def test_the_text_panel_says_what_the_probe_is_doing_and_found():
    from types import SimpleNamespace

    import numpy as np

    from relafford_drake.graph import JointType, ScrewAxis
    from relafford_drake.planning.replanning import ProbeResult
    from relafford_drake.systems.meshcat_overlay import text_lines

    probing = SimpleNamespace(probing=True, probe=None)
    assert any(
        line.startswith("probe: pulling") for line in text_lines(None, None, planner=probing)
    )
    axis = ScrewAxis(JointType.REVOLUTE, np.array([0, 0, 1.0]), np.zeros(3))
    found = SimpleNamespace(
        probing=False, probe=ProbeResult(JointType.REVOLUTE, axis, "hypothesis 1", 0.036, 2.2)
    )
    (line,) = [x for x in text_lines(None, None, planner=found) if x.startswith("probe")]
    assert "revolute, axis hypothesis 1" in line and "3.6 cm" in line
    assert not any(x.startswith("probe") for x in text_lines(None, None))
