"""Left alone, an object stays put (issue 8: a part that moves by itself is no success).

In the full station, with the robot held at home and the suction cup off, 5 s of simulation
move no joint of the object (the task joint and every other one) by more than 0.01 rad or m:
for every procedural category, and for every real PartNet-Mobility object in the development
set (``PARTNET_DEV`` below; skipped where it is absent). Real
objects hold still through the loader's joint friction and damping (``scenes/partnet.py``);
that the robot can still open them is checked against the same numbers.
"""

import os
from pathlib import Path

import numpy as np
import pytest
from held_station import held_simulator
from test_objects import object_plant

from relafford_drake.graph import JointType
from relafford_drake.scenes.objects import categories
from relafford_drake.scenes.partnet import HOLD, load_partnet
from relafford_drake.scenes.scenario import Scenario
from relafford_drake.scenes.station import make_station

DURATION = 5.0  # s
TOLERANCE = 0.01  # rad or m
# A folder of PartNet-Mobility objects to check (e.g. a development set), when one is given.
PARTNET_DEV = Path(os.environ.get("RELAFFORD_PARTNET_DIR", "/nonexistent"))
FIXTURES = Path(__file__).parent / "fixtures" / "partnet"
DEV_OBJECTS = (
    sorted(p.name for p in PARTNET_DEV.iterdir() if p.is_dir()) if PARTNET_DEV.is_dir() else []
)
# The robot's slow manifold motion (peak speed, rad/s; taken as m/s for a slider, which is
# pulled slower) and what the suction cup may pull with before it tears (150 N), with margin.
OPEN_SPEED = 0.45
PULL_BUDGET = 60.0  # N


def joint_motion(obj: str, q_task: float | None = None) -> dict[str, float]:
    """Largest |q(t) − q(0)| of each 1-dof object joint over DURATION, robot at home; the
    task joint starts at ``q_task`` when given (simulator convention)."""
    station = make_station(Scenario(object=obj))
    q = np.array(station.robot.spec.q_home)
    sim, _ = held_simulator(station, q)
    plant, instance = station.plant, station.ground_truth.object_instance
    context = plant.GetMyContextFromRoot(sim.get_mutable_context())
    joints = [
        plant.get_joint(j)
        for j in plant.GetJointIndices(instance)
        if plant.get_joint(j).num_positions() == 1
    ]
    if q_task is not None:
        task = plant.GetJointByName(station.object.joint.name, instance)
        positions = plant.GetPositions(context)
        positions[task.position_start()] = q_task
        plant.SetPositions(context, positions)
    start = {j.name(): j.GetOnePosition(context) for j in joints}
    worst = dict.fromkeys(start, 0.0)
    for t in np.arange(0.25, DURATION + 1e-9, 0.25):
        sim.AdvanceTo(t)
        for j in joints:
            worst[j.name()] = max(worst[j.name()], abs(j.GetOnePosition(context) - start[j.name()]))
    return worst


@pytest.mark.parametrize("category", categories())
def test_procedural_object_stands_still(category):
    moved = {k: v for k, v in joint_motion(category).items() if not v <= TOLERANCE}
    assert moved == {}, (category, moved)


def test_a_laptop_screen_stays_where_it_is_left():
    """The laptop's friction hinge holds the screen part-open (0.6 rad), as a real laptop's
    does; without it gravity closes the screen."""
    moved = {k: v for k, v in joint_motion("laptop", q_task=0.6).items() if not v <= TOLERANCE}
    assert moved == {}, moved


@pytest.mark.parametrize("category", ["oven", "dishwasher"])
def test_a_drop_down_door_stays_where_it_is_left(category):
    """Spring-balanced hinges hold an oven's or dishwasher's door part-open (0.8 rad, where
    gravity pulls hardest short of flat); without them the door falls to its stop."""
    moved = {k: v for k, v in joint_motion(category, q_task=0.8).items() if not v <= TOLERANCE}
    assert moved == {}, moved


@pytest.mark.slow
@pytest.mark.skipif(not DEV_OBJECTS, reason=f"no PartNet-Mobility objects at {PARTNET_DEV}")
@pytest.mark.parametrize("name", DEV_OBJECTS or ["none"])
def test_partnet_object_stands_still(name):
    moved = {k: v for k, v in joint_motion(str(PARTNET_DEV / name)).items() if not v <= TOLERANCE}
    assert moved == {}, (name, moved)


def _pull_to_open(obj) -> float:
    """The force (N) at the nominal grasp point that opens the task joint against its
    friction, damping at OPEN_SPEED and its largest gravity load (as if gravity resisted)."""
    drag = obj.params["joint_drag"][obj.joint.name]
    load = drag["friction"] + drag["gravity"] + drag["damping"] * OPEN_SPEED
    if obj.joint.joint == JointType.PRISMATIC:
        return load
    _, plant, _, instance, root, _ = object_plant(obj)
    context = plant.CreateDefaultContext()
    X_WG = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(obj.grasp_link, instance))
    X_WG = X_WG @ obj.X_LG
    X_WO = plant.EvalBodyPoseInWorld(context, root)
    p_OG = (X_WO.inverse() @ X_WG).translation()
    r = p_OG - obj.joint.point_O
    a = obj.joint.axis_O
    return load / float(np.linalg.norm(r - (r @ a) * a))


@pytest.mark.parametrize("folder", ["cabinet_door", "cabinet_drawer"])
def test_loader_gives_every_joint_friction_and_damping(folder):
    """Friction holds HOLD × the largest gravity load (plus a bearing term), damping is on the
    joint, and the friction is a PD-controlled actuator (Kp = 0) limited to that effort."""
    obj = load_partnet(FIXTURES / folder, np.random.default_rng(0))
    drag = obj.params["joint_drag"]
    assert obj.joint.name in drag and obj.joint.damping == drag[obj.joint.name]["damping"] > 0
    _, plant, _, instance, _, _ = object_plant(obj)
    actuators = [plant.get_joint_actuator(a) for a in plant.GetJointActuatorIndices(instance)]
    assert {a.joint().name() for a in actuators} == set(drag)
    for a in actuators:
        d = drag[a.joint().name()]
        assert d["friction"] >= HOLD * d["gravity"] and d["friction"] > 0
        assert a.effort_limit() == pytest.approx(d["friction"], rel=1e-5)
        assert a.get_controller_gains().p == 0 and a.get_controller_gains().d > 0
        assert a.joint().default_damping() == pytest.approx(d["damping"], rel=1e-5)
    assert _pull_to_open(obj) < PULL_BUDGET


@pytest.mark.skipif(not DEV_OBJECTS, reason=f"no PartNet-Mobility objects at {PARTNET_DEV}")
def test_partnet_parts_open_within_the_cups_pull():
    """Every real object's task joint opens with a moderate pull at its grasp point."""
    pulls = {}
    for name in DEV_OBJECTS:
        obj = load_partnet(PARTNET_DEV / name, np.random.default_rng(0))
        pulls[name] = round(_pull_to_open(obj), 1)
    assert max(pulls.values()) < PULL_BUDGET, pulls
