"""Probing: a short pull under the compliant arm tells which edge a door hinges on."""

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix

from relafford_drake.graph import JointType, ScrewAxis
from relafford_drake.kinematics.manifolds import manifold_pose
from relafford_drake.planning.replanning import probe_axis

# A door in the anchor frame A: its front at x = 0, 40 cm wide (y in [-0.2, 0.2]), 40 cm
# tall; the hand holds it 5 cm in from the -y edge, at mid height, pulling along -x.
GRASP = RigidTransform(RotationMatrix.MakeYRotation(np.pi / 2), [-0.02, -0.15, 0.2])
RIGHT = ScrewAxis(JointType.REVOLUTE, np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.2, 0.0]))
LEFT = ScrewAxis(JointType.REVOLUTE, np.array([0.0, 0.0, -1.0]), np.array([0.0, -0.2, 0.0]))
BOTTOM = ScrewAxis(JointType.REVOLUTE, np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, 0.0]))
SLIDE = ScrewAxis(JointType.PRISMATIC, np.array([-1.0, 0.0, 0.0]), np.zeros(3))


def _pull(true_axis, distance=0.04, hand_turn_fraction=0.4, n=10):
    """The hand's poses in A over a probe: the part moves ``distance`` at the grasp about
    (or along) the true joint; through the compliant cup the hand turns only a fraction of
    the part's turn."""
    out = []
    lever = np.linalg.norm(np.cross(true_axis.u_A, GRASP.translation() - true_axis.p_A))
    for s in np.linspace(0.0, 1.0, n):
        if true_axis.joint == JointType.PRISMATIC:
            out.append(manifold_pose(RigidTransform(), true_axis, GRASP, s * distance))
            continue
        q = s * distance / lever
        X = manifold_pose(RigidTransform(), true_axis, GRASP, q)
        # The hand's orientation lags the part's: back by (1 - fraction) of the turn.
        back = RotationMatrix(AngleAxis(-(1 - hand_turn_fraction) * q, true_axis.u_A))
        out.append(RigidTransform(back @ X.rotation(), X.translation()))
    return out


@pytest.mark.parametrize(
    "true_axis, perceived, hypotheses, expected",
    [
        (RIGHT, RIGHT, (LEFT, BOTTOM), "perceived"),
        (RIGHT, LEFT, (RIGHT, BOTTOM), "hypothesis 0"),  # guessed the opposite edge (180°)
        (RIGHT, BOTTOM, (LEFT, RIGHT), "hypothesis 1"),  # guessed a perpendicular edge (90°)
        (BOTTOM, RIGHT, (LEFT, BOTTOM), "hypothesis 1"),  # a drop-down door
    ],
)
def test_a_probe_finds_the_edge_the_door_hinges_on(true_axis, perceived, hypotheses, expected):
    found = probe_axis(_pull(true_axis), perceived, hypotheses)
    assert found.source == expected and found.joint == JointType.REVOLUTE
    assert np.allclose(found.axis.u_A, true_axis.u_A) and np.allclose(found.axis.p_A, true_axis.p_A)


def test_a_probe_that_slid_says_prismatic_and_one_that_barely_moved_cannot_tell():
    found = probe_axis(_pull(SLIDE), SLIDE)
    assert found.joint == JointType.PRISMATIC and found.source == "none"
    assert probe_axis(_pull(SLIDE), RIGHT, (LEFT,)).source == "other joint"
    stuck = probe_axis(_pull(RIGHT, distance=0.004), LEFT, (RIGHT,))
    assert stuck.source == "none" and stuck.axis is LEFT


def test_a_turn_about_no_proposed_axis_keeps_the_perceived_one():
    found = probe_axis(_pull(BOTTOM), RIGHT, (LEFT,))
    assert found.source == "none" and found.axis is RIGHT
    assert np.allclose(found.turn_axis_A, BOTTOM.u_A, atol=1e-6)


def test_a_door_may_hinge_on_any_edge_of_its_face():
    from relafford_drake.graph import OrientedBox, PartObservation
    from relafford_drake.kinematics.axis_rules import front_face_edges

    # The body: 40 x 40 x 40 cm, its front at x = -0.2 in A (= W here); a handle on it.
    body = PartObservation(
        "body",
        RigidTransform(),
        OrientedBox(RigidTransform(), np.array([0.4, 0.4, 0.4])),
        np.zeros((0, 3)),
    )
    handle_box = OrientedBox(RigidTransform([-0.22, -0.15, 0.0]), np.array([0.02, 0.03, 0.16]))
    handle = PartObservation("handle", handle_box.X_WB, handle_box, np.zeros((0, 3)))
    edges = front_face_edges(handle, body, JointType.REVOLUTE)
    assert len(edges) == 4
    lines = {(tuple(np.abs(e.u_A).round(6)), tuple(e.p_A.round(6))) for e in edges}
    assert ((0.0, 0.0, 1.0), (-0.2, 0.2, 0.0)) in lines  # the far vertical edge
    assert ((0.0, 0.0, 1.0), (-0.2, -0.2, 0.0)) in lines  # the near one
    assert ((0.0, 1.0, 0.0), (-0.2, 0.0, -0.2)) in lines  # the bottom (a drop-down door)
    # Each opens: the handle comes out towards -x for a small positive turn.
    from relafford_drake.kinematics.manifolds import joint_motion_A

    for e in edges:
        moved = joint_motion_A(e, 0.05) @ handle_box.X_WB.translation()
        assert moved[0] < -0.22 + 1e-9
