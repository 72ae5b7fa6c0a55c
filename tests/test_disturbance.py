"""The disturbance harness (scenes/disturbance.py): seeded draws and the movable base."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, CoulombFriction
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource

from relafford_drake.errors import ScenarioError
from relafford_drake.graph import Phase, SequencerStatus
from relafford_drake.scenes.disturbance import Pusher, resolve
from relafford_drake.scenes.scenario import Disturbance, load_scenario


def test_a_randomized_disturbance_is_drawn_from_its_ranges_and_the_seed():
    d = Disturbance(mode="base", randomize=True)
    draws = [resolve(d, seed) for seed in range(20)]
    assert all(0.05 <= r.distance <= 0.15 for r in draws)
    assert all(10.0 <= abs(r.turn_deg) <= 25.0 for r in draws)
    assert {np.sign(r.turn_deg) for r in draws} == {-1.0, 1.0}  # both senses
    assert all(
        abs(r.direction[2]) < 1e-12 and np.isclose(np.linalg.norm(r.direction), 1.0) for r in draws
    )
    assert resolve(d, 3) == resolve(d, 3) and resolve(d, 3) != resolve(d, 4)
    fixed = resolve(Disturbance(distance=0.1, direction=[0.0, 2.0, 0.0]), 3)
    assert fixed.distance == 0.1 and fixed.direction == [0.0, 1.0, 0.0]


def test_an_unknown_mode_is_a_scenario_error():
    with pytest.raises(ScenarioError, match="disturbance mode"):
        load_scenario("microwave", scenario_text="{disturbance: {mode: wobble}}")


@pytest.mark.parametrize("turn_deg", [20.0, -15.0])
def test_the_movable_base_moves_and_turns_a_free_box_where_it_aims(turn_deg):
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=0.002)
    friction = CoulombFriction(0.8, 0.8)
    plant.RegisterCollisionGeometry(
        plant.world_body(), RigidTransform([0, 0, -0.05]), Box(2, 2, 0.1), "floor", friction
    )
    body = plant.AddRigidBody("crate", SpatialInertia.SolidBoxWithMass(8.0, 0.4, 0.3, 0.3))
    for k, (x, y) in enumerate([(-0.18, -0.13), (-0.18, 0.13), (0.18, -0.13), (0.18, 0.13)]):
        plant.RegisterCollisionGeometry(
            body, RigidTransform([x, y, -0.14]), Box(0.02, 0.02, 0.02), f"foot{k}", friction
        )
    plant.Finalize()
    d = Disturbance(mode="base", delay=0.2, distance=0.1, turn_deg=turn_deg, duration=0.5)
    inertia = SpatialInertia.SolidBoxWithMass(8.0, 0.4, 0.3, 0.3)
    I_zz = inertia.CalcRotationalInertia().CopyToFullMatrix3()[2, 2]
    pusher = builder.AddSystem(Pusher(body.index(), d, 8.0, I_zz=I_zz))
    status = builder.AddSystem(
        ConstantValueSource(AbstractValue.Make(SequencerStatus(phase=Phase.EXECUTE, t_phase=0.0)))
    )
    builder.Connect(status.get_output_port(), pusher.GetInputPort("sequencer_status"))
    builder.Connect(plant.get_body_poses_output_port(), pusher.GetInputPort("body_poses"))
    builder.Connect(
        plant.get_body_spatial_velocities_output_port(),
        pusher.GetInputPort("body_spatial_velocities"),
    )
    builder.Connect(
        pusher.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port()
    )
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetFreeBodyPose(context, body, RigidTransform([0.5, 0.0, 0.15]))
    simulator.AdvanceTo(0.2)
    X0 = plant.EvalBodyPoseInWorld(context, body)
    simulator.AdvanceTo(2.0)  # the move, the hold, and rest on friction
    X1 = plant.EvalBodyPoseInWorld(context, body)
    moved = X1.translation() - X0.translation()
    R = (X0.rotation().inverse() @ X1.rotation()).matrix()
    turned = np.degrees(np.arctan2(R[1, 0], R[0, 0]))
    assert moved[:2] == pytest.approx([0.0, 0.1], abs=0.01)
    assert turned == pytest.approx(turn_deg, abs=1.5)
