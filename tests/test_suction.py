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
