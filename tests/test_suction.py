"""The simulated suction cup seals only on contact with a face of the part."""

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from scipy.spatial import ConvexHull

from relafford_drake.scenes.hardware import can_seal_on_faces

# A 20 x 20 x 4 cm slab in its frame P, its top face at z = 0.02.
CORNERS = np.array([[x, y, z] for x in (-0.1, 0.1) for y in (-0.1, 0.1) for z in (-0.02, 0.02)])
HULL = ConvexHull(CORNERS)
FACES = [(HULL.equations[:, :3], HULL.equations[:, 3])]
DOWN = RotationMatrix(RollPitchYaw(np.pi, 0.0, 0.0))  # tool z pointing down, into the top


def seals(xyz, R=DOWN):
    return can_seal_on_faces(
        RigidTransform(R, xyz), RigidTransform(), FACES, 0.005, np.radians(30.0)
    )


def test_the_cup_seals_anywhere_on_a_face_it_touches():
    assert seals([0.0, 0.0, 0.023]) and seals([0.07, -0.08, 0.021])  # 3 and 1 mm above
    assert seals([0.0, 0.0, 0.018])  # pressed 2 mm in
    assert seals([0.0, 0.0, 0.022], DOWN @ RotationMatrix.MakeXRotation(np.radians(25.0)))


def test_the_cup_does_not_seal_across_a_gap_off_the_part_or_askew():
    assert not seals([0.0, 0.0, 0.03])  # 1 cm of air
    assert not seals([0.13, 0.0, 0.021])  # beyond the edge
    assert not seals([0.0, 0.0, 0.021], DOWN @ RotationMatrix.MakeXRotation(np.radians(40.0)))
    assert not seals([0.0, 0.0, 0.021], RotationMatrix())  # facing away


def test_the_cup_seals_pressed_into_a_face_near_its_edge():
    # Pressed 1.1 mm into the top, 1 mm in from the side face (x = 0.1): the side's plane is
    # the nearer one, yet the cup is square on, and touching, the top (7119's door handle).
    assert seals([0.099, 0.0, 0.0189])
    # Square to the side instead (tool z along -x), at the same point: it touches the side.
    side = RotationMatrix(RollPitchYaw(0.0, -np.pi / 2, 0.0))
    assert seals([0.099, 0.0, 0.0189], side)
    # Over the edge in the air: 3 mm beyond the side, level with the top.
    assert not seals([0.103, 0.0, 0.0189])
    assert not seals([0.0, 0.0, -0.0189])  # inside, pressed in from the far (bottom) face


def test_the_cup_seals_on_the_rest_of_the_moving_part_and_pulls_that_body():
    """A grasp on a door's panel, not its handle (the knowledge-free ablation's): the cup
    seals on the panel, one of its ``other_parts``, and its wrench acts on the panel."""
    from pydrake.multibody.math import SpatialVelocity
    from pydrake.multibody.tree import BodyIndex

    from relafford_drake.scenes.hardware import SuctionCup

    def cup(other_parts):
        system = SuctionCup(
            BodyIndex(1),
            RigidTransform(),
            BodyIndex(2),  # the handle, far from the tip
            RigidTransform(),
            period=0.01,
            part_faces=FACES,
            other_parts=other_parts,
        )
        context = system.CreateDefaultContext()
        tip = RigidTransform(DOWN, [0.5, 0.0, 0.223])  # 3 mm above the panel's top face
        poses = [
            RigidTransform(),
            tip,
            RigidTransform([0.9, 0, 0.2]),
            RigidTransform([0.5, 0, 0.2]),
        ]
        system.GetInputPort("body_poses").FixValue(context, poses)
        system.GetInputPort("body_spatial_velocities").FixValue(
            context, [SpatialVelocity.Zero()] * 4
        )
        system.GetInputPort("command").FixValue(context, [1.0])
        system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
        return system, context, poses

    system, context, _ = cup([])
    assert system.GetOutputPort("vacuum").Eval(context)[0] == 0.0  # the handle alone: no seal
    system, context, poses = cup([(BodyIndex(3), FACES)])
    assert system.GetOutputPort("vacuum").Eval(context)[0] == 1.0
    assert system.state(context).body == 3
    poses[3] = RigidTransform([0.51, 0, 0.2])  # the panel pulled 1 cm off the cup
    system.GetInputPort("body_poses").FixValue(context, poses)
    on_panel, on_cup = system.GetOutputPort("spatial_forces").Eval(context)
    assert int(on_panel.body_index) == 3 and int(on_cup.body_index) == 1
    assert on_panel.F_Bq_W.translational()[0] < 0 < on_cup.F_Bq_W.translational()[0]


def test_the_station_cup_seals_on_every_body_the_task_joint_moves():
    from relafford_drake.scenes.scenario import load_scenario
    from relafford_drake.scenes.station import make_station

    station = make_station(load_scenario("microwave", seed=0))
    plant, obj = station.plant, station.ground_truth.object
    instance = station.ground_truth.object_instance
    from pydrake.multibody.tree import BodyIndex

    names = [plant.get_body(BodyIndex(i)).name() for i in station.suction.sealable_bodies]
    assert names[0] == obj.grasp_link == "handle"
    assert sorted(names) == ["door", "handle"]  # not the body the door hinges on
    assert int(plant.GetBodyByName("door", instance).index()) in station.suction.sealable_bodies
