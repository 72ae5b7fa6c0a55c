"""The oracle evaluation mode (bench/oracle.py): ground-truth part poses and joint axis handed
to the executor, for the benchmark's ``oracle`` suite only, never the real pipeline."""

import ast
import dataclasses
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from relafford_drake.bench.oracle import (
    OracleBodies,
    OraclePoseTracker,
    nearest_link_axes,
    oracle_graph,
)
from relafford_drake.bench.suite import Trial, run_trial
from relafford_drake.errors import ScenarioError
from relafford_drake.evaluation import screw_axis_errors
from relafford_drake.graph import (
    Action,
    AxisRule,
    Direction,
    JointType,
    PerceptionState,
    Topology,
)
from relafford_drake.kinematics.axis_rules import estimate_axes
from relafford_drake.perception.parts import observe_anchor, observe_part
from relafford_drake.scenes.objects.base import JointGroundTruth
from relafford_drake.scenes.scenario import Scenario, load_scenario

PACKAGE = Path(__file__).parent.parent / "relafford_drake"
TOPOLOGY = Topology(
    "microwave",
    "door handle",
    "microwave body",
    Action.ROTATE,
    JointType.REVOLUTE,
    AxisRule.FAR_EDGE_OF_FRONT,
    Direction.OPEN,
    1.047,
)


def _box_surface(size, X_WB, n=3000, seed=0):
    """Points on the faces of a box of ``size`` at ``X_WB`` (all six: the test needs no view)."""
    rng = np.random.default_rng(seed)
    half = np.asarray(size) / 2.0
    p = rng.uniform(-half, half, size=(n, 3))
    k = rng.integers(0, 3, size=n)
    p[np.arange(n), k] = np.where(rng.uniform(size=n) < 0.5, -1.0, 1.0) * half[k]
    return (X_WB.GetAsMatrix34()[:, :3] @ p.T).T + X_WB.translation()


def _microwave():
    """A microwave body turned 0.3 rad on a counter, its door (the link the cup seals to)
    hinged on the body's right front edge: the true links, joint and perceived parts."""
    X_WO = RigidTransform(RollPitchYaw(0.0, 0.0, np.pi + 0.3), [0.7, 0.05, 0.4])
    body = (0.35, 0.5, 0.3)
    joint = JointGroundTruth(
        name="door_hinge",
        joint=JointType.REVOLUTE,
        axis_O=np.array([0.0, 0.0, 1.0]),
        point_O=np.array([0.175, -0.25, 0.0]),
        lower=0.0,
        upper=2.0,
        damping=0.1,
    )
    X_WD = X_WO @ RigidTransform([0.19, 0.0, 0.0])  # the door's link, on the front
    anchor_pts = _box_surface(body, X_WO)
    primary_pts = _box_surface((0.02, 0.45, 0.28), X_WD, n=800, seed=1)
    primary = observe_part("door handle", primary_pts)
    anchor = observe_anchor("microwave body", anchor_pts, primary, floor_z=0.25)
    return X_WO, X_WD, joint, primary, anchor


def _turned(part, deg):
    """``part`` as perception might see it, its frame and box turned ``deg`` about up."""
    R = RotationMatrix.MakeZRotation(np.radians(deg))
    box = dataclasses.replace(
        part.box, X_WB=RigidTransform(R @ part.box.X_WB.rotation(), part.box.X_WB.translation())
    )
    return dataclasses.replace(
        part, X_WB=RigidTransform(R @ part.X_WB.rotation(), part.X_WB.translation()), box=box
    )


def test_the_oracle_graph_carries_the_true_axis_in_frames_turned_onto_the_true_links():
    X_WO, X_WD, joint, primary, anchor = _microwave()
    # Perception's frames 4° off (as a partial view leaves them): its own axis is off too.
    primary, anchor = _turned(primary, 4.0), _turned(anchor, -4.0)
    perceived, _ = estimate_axes(TOPOLOGY.axis_rule, primary, anchor, TOPOLOGY.joint)
    angle, distance = screw_axis_errors(
        perceived, anchor.X_WB, primary.X_WB.translation(), joint, X_WO
    )
    assert angle > 1.0 or distance > 1.0  # the rule's axis on these parts is not the truth

    bodies = OracleBodies(root=0, anchor=0, primary=1, joint=joint)
    graph = oracle_graph(TOPOLOGY, primary, anchor, bodies, [X_WO, X_WD], time=0.0)
    angle, distance = screw_axis_errors(
        graph.axis, graph.X_WA, graph.X_WP.translation(), joint, X_WO
    )
    assert angle == pytest.approx(0.0, abs=1e-6) and distance == pytest.approx(0.0, abs=1e-6)
    assert graph.axis_hypotheses == () and graph.turned == (True, True)
    # A's axes are the body's own (a signed permutation), +z up, +x towards the door.
    R_OA = (X_WO.rotation().inverse() @ graph.X_WA.rotation()).matrix()
    assert np.allclose(np.abs(R_OA).sum(axis=0), 1.0) and np.allclose(
        np.abs(R_OA), np.abs(R_OA).round()
    )
    assert graph.X_WA.rotation().matrix()[:, 2] == pytest.approx([0.0, 0.0, 1.0])
    assert graph.X_WA.rotation().matrix()[:, 0] @ (X_WD.translation() - X_WO.translation()) > 0
    assert graph.anchor.box.X_WB.IsNearlyEqualTo(graph.X_WA, 1e-12)
    # The frames sit fixed on their bodies; the points and extents are perception's.
    assert (X_WO @ graph.X_LaA).IsNearlyEqualTo(graph.X_WA, 1e-12)
    assert (X_WD @ graph.X_LpP).IsNearlyEqualTo(graph.X_WP, 1e-12)
    assert graph.anchor.points_W is anchor.points_W
    assert np.array_equal(graph.anchor.box.extents, anchor.box.extents)
    # The grasp faces the body's true front.
    approach = -graph.X_WG.rotation().matrix()[:, 2]
    assert approach == pytest.approx(X_WO.rotation().matrix()[:, 0], abs=1e-9)


def test_the_links_axes_nearest_a_frame_are_a_proper_rotation():
    R_WL = RotationMatrix(RollPitchYaw(0.2, -0.1, 1.0))
    for rpy in ((0.05, 0.0, 1.6), (0.0, 0.1, 3.0), (np.pi / 2, 0.0, 0.1)):
        R = nearest_link_axes(R_WL, R_WL @ RotationMatrix(RollPitchYaw(*rpy)))
        S = (R_WL.inverse() @ R).matrix()
        assert np.allclose(np.abs(S), np.abs(S).round()) and np.linalg.det(S) == pytest.approx(1)


def test_the_oracle_tracker_carries_the_frames_with_their_bodies():
    X_WO, X_WD, joint, primary, anchor = _microwave()
    bodies = OracleBodies(root=0, anchor=0, primary=1, joint=joint)
    graph = oracle_graph(TOPOLOGY, primary, anchor, bodies, [X_WO, X_WD])
    tracker = OraclePoseTracker(bodies=bodies)
    context = tracker.CreateDefaultContext()
    # The body knocked 10 cm and 15° about the vertical, the door swung open 0.4 rad.
    knock = RigidTransform(RotationMatrix.MakeZRotation(0.25), [0.1, -0.05, 0.0])
    X_WO_now = knock @ X_WO
    hinge = X_WO_now @ RigidTransform(joint.point_O)
    X_WD_now = hinge @ RigidTransform(RotationMatrix.MakeZRotation(0.4)) @ hinge.inverse()
    X_WD_now = X_WD_now @ knock @ X_WD
    tracker.GetInputPort("perception").FixValue(context, PerceptionState(graph=graph))
    tracker.GetInputPort("body_poses").FixValue(context, AbstractValue.Make([X_WO_now, X_WD_now]))
    tracker.GetInputPort("vacuum").FixValue(context, [1.0])
    tracker.GetInputPort("X_WE_measured").FixValue(context, RigidTransform())
    tracker.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
    tracked = tracker.GetOutputPort("tracked_poses").Eval(context)
    assert tracked.poses.X_WA.IsNearlyEqualTo(X_WO_now @ graph.X_LaA, 1e-12)
    assert tracked.poses.X_WP.IsNearlyEqualTo(X_WD_now @ graph.X_LpP, 1e-12)
    assert tracked.poses.anchor_visible and not tracked.lost and tracked.held_once
    # The axis in the tracked anchor frame is the knocked object's true joint.
    angle, distance = screw_axis_errors(
        graph.axis, tracked.poses.X_WA, tracked.poses.X_WP.translation(), joint, X_WO_now
    )
    assert angle == pytest.approx(0.0, abs=1e-6) and distance == pytest.approx(0.0, abs=1e-6)


def test_an_oracle_trial_opens_the_microwave_on_the_true_axis_and_says_it_was_an_oracle():
    trial = Trial("oracle", "oracle", "microwave", 0, "microwave", '{"oracle": true}')
    row = run_trial(trial)
    result = row["result"]
    assert row["perception"]["oracle"] and result["oracle"] is True
    assert "ground-truth poses and axis" in row["perception"]["oracles"]
    assert row["perception"] == result["perception"]
    assert result["success"] and result["reached_target"], result["failure_reason"]
    assert result["axis_error_deg"] < 1e-3 and result["axis_distance_cm"] < 1e-3
    assert "oracle: true" in row["scenario_yaml"]


def test_the_oracle_is_off_by_default_and_the_default_pipeline_loads_none_of_it():
    assert Scenario().oracle is False and load_scenario("microwave").oracle is False
    code = (
        "import sys\n"
        "from relafford_drake.episode import make_episode_diagram\n"
        "from relafford_drake.scenes.scenario import load_scenario\n"
        "episode = make_episode_diagram(load_scenario('microwave', seed=0))\n"
        "pipeline = episode.pipeline.diagram\n"
        "names = [type(pipeline.GetSubsystemByName(n)).__name__ "
        "for n in ('perception', 'pose_tracker')]\n"
        "assert names == ['PerceptionSystem', 'PoseTracker'], names\n"
        "assert not pipeline.HasInputPort('body_poses')\n"
        "assert not [m for m in sys.modules if 'oracle' in m], 'oracle loaded'\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=PACKAGE.parent
    )
    assert done.returncode == 0, done.stderr[-2000:]


def test_no_pipeline_module_reads_ground_truth_or_imports_the_oracle():
    truth = re.compile(
        r"ground_truth|EvalBodyPoseInWorld|get_body_poses_output_port|object_instance"
    )
    files = [PACKAGE / "pipeline.py"]
    for package in ("perception", "kinematics", "planning", "systems"):
        files += sorted((PACKAGE / package).rglob("*.py"))
    for path in files:
        text = path.read_text()
        if path.name != "pipeline.py":
            assert not truth.search(text), path
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.ImportFrom | ast.Import):
                names = [node.module or ""] if isinstance(node, ast.ImportFrom) else []
                names += [a.name for a in node.names]
                assert not any(
                    "oracle" in n or n.startswith("relafford_drake.bench") for n in names
                ), path


@pytest.mark.parametrize(
    "text", ["{oracle: true, hardware: true}", "{oracle: true, task: stack_cube}"]
)
def test_the_oracle_refuses_what_has_no_articulated_ground_truth(text):
    with pytest.raises(ScenarioError, match="oracle"):
        load_scenario("", scenario_text=text)
