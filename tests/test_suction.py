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


def _slab(body: int, half_z: float = 0.02):
    """Body ``body`` as a 20 × 20 cm slab, ``2 half_z`` thick, centred on its frame."""
    from relafford_drake.scenes.hardware import SealableBody
    from relafford_drake.scenes.scenario import SuctionConfig

    corners = CORNERS * [1.0, 1.0, half_z / 0.02]
    hull = ConvexHull(corners)
    faces = ((hull.equations[:, :3], hull.equations[:, 3]),)
    return SealableBody(
        body, faces, np.zeros(3), float(np.linalg.norm(corners[0])), SuctionConfig()
    )


def _cup_over(sealable, poses):
    """The cup system with its tip at body 1's pose, commanded on, stepped once."""
    from pydrake.multibody.math import SpatialVelocity
    from pydrake.multibody.tree import BodyIndex

    from relafford_drake.scenes.hardware import SuctionCup

    system = SuctionCup(BodyIndex(1), RigidTransform(), sealable, period=0.01)
    context = system.CreateDefaultContext()
    system.GetInputPort("body_poses").FixValue(context, poses)
    system.GetInputPort("body_spatial_velocities").FixValue(
        context, [SpatialVelocity.Zero()] * len(poses)
    )
    system.GetInputPort("command").FixValue(context, [1.0])
    system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
    return system, context


def test_the_cup_seals_on_whatever_body_it_touches_and_pulls_that_body():
    """No list of the right bodies: pressed on body 3 (the door's frame, the body the part
    hinges on, a distractor: the cup cannot tell), it seals on body 3 and pulls it; pressed
    between nothing, it does not seal."""
    tip = RigidTransform(DOWN, [0.5, 0.0, 0.223])  # 3 mm above body 3's top face
    poses = [RigidTransform(), tip, RigidTransform([0.9, 0, 0.2]), RigidTransform([0.5, 0, 0.2])]
    system, context = _cup_over([_slab(2)], poses)
    assert system.GetOutputPort("vacuum").Eval(context)[0] == 0.0  # body 3 not sealable
    system, context = _cup_over([_slab(2), _slab(3)], poses)
    assert system.GetOutputPort("vacuum").Eval(context)[0] == 1.0
    assert system.state(context).body == 3
    poses[3] = RigidTransform([0.51, 0, 0.2])  # body 3 pulled 1 cm off the cup
    system.GetInputPort("body_poses").FixValue(context, poses)
    on_body, on_cup = system.GetOutputPort("spatial_forces").Eval(context)
    assert int(on_body.body_index) == 3 and int(on_cup.body_index) == 1
    assert on_body.F_Bq_W.translational()[0] < 0 < on_cup.F_Bq_W.translational()[0]


def test_the_cup_seals_on_the_nearest_of_two_bodies_it_touches():
    # Body 3's top at z = 0.222, body 2's at 0.220: the lip 1 mm above 3, 3 mm above 2.
    tip = RigidTransform(DOWN, [0.5, 0.0, 0.223])
    poses = [RigidTransform(), tip, RigidTransform([0.5, 0, 0.2]), RigidTransform([0.5, 0, 0.202])]
    system, context = _cup_over([_slab(2), _slab(3)], poses)
    assert system.state(context).body == 3
    poses[2], poses[3] = RigidTransform([0.5, 0, 0.202]), RigidTransform([0.5, 0, 0.2])
    system, context = _cup_over([_slab(2), _slab(3)], poses)
    assert system.state(context).body == 2


def _station(text=""):
    from relafford_drake.scenes.scenario import load_scenario
    from relafford_drake.scenes.station import make_station

    return make_station(load_scenario("microwave", seed=0, scenario_text=text or "{}"))


def test_the_station_cup_seals_on_every_body_but_the_robot():
    """The microwave's handle, door, body, the table and a distractor can all be sealed on;
    the robot's own links cannot. Each body has gains stable for it."""
    from pydrake.multibody.tree import BodyIndex

    station = _station("{distractors: 1}")
    plant, robot = station.plant, station.robot
    bodies = [plant.get_body(BodyIndex(i)) for i in station.suction.sealable_bodies]
    names = {b.name() for b in bodies}
    assert {"handle", "door", "body", "table"} <= names, names
    assert not any(b.model_instance() in robot.instances for b in bodies)
    instance = station.ground_truth.object_instance
    others = [b for b in bodies if b.model_instance() != instance and b.name() != "table"]
    assert others, "the distractor is sealable"
    handle = plant.GetBodyByName("handle", instance)
    table = plant.GetBodyByName("table")
    # The light handle's gains are capped for stability; the welded table keeps the configured.
    assert station.suction.gains(handle.index()).d <= station.suction.gains(table.index()).d


def test_a_tip_carried_through_a_thin_part_seals_on_it_not_on_what_lies_behind():
    """A laptop's 1 cm screen closed on its base: the approach overshot and carried the tip
    (the lip has no collision geometry) 8 mm into the screen, 2 mm over the base's top face,
    which it touches from outside. A real lip would have met the screen's face and sealed
    there. Pushed deeper into a part than the lip's travel (``max_press_depth``), nothing."""
    tip = RigidTransform(DOWN, [0.5, 0.0, 0.202])
    # Body 2, the base: top at z = 0.20; body 3, the screen: z 0.20..0.21.
    poses = [RigidTransform(), tip, RigidTransform([0.5, 0, 0.18]), RigidTransform([0.5, 0, 0.205])]
    system, context = _cup_over([_slab(2), _slab(3, half_z=0.005)], poses)
    assert system.GetOutputPort("vacuum").Eval(context)[0] == 1.0
    assert system.state(context).body == 3
    deep = [RigidTransform(), RigidTransform(DOWN, [0.5, 0.0, 0.2]), RigidTransform([0.5, 0, 0.2])]
    system, context = _cup_over([_slab(2, half_z=0.05)], deep)
    assert system.GetOutputPort("vacuum").Eval(context)[0] == 0.0
