"""Replanning keeps the manifold attached to the anchor and measures progress from the grasp."""

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix

from relafford_drake.graph import JointType, ScrewAxis
from relafford_drake.kinematics.manifolds import manifold_pose
from relafford_drake.planning.replanning import (
    achieved_coordinate,
    anchor_moved,
    initial_plan,
    replan,
)

AXIS = ScrewAxis(JointType.REVOLUTE, np.array([0, 0, 1.0]), np.array([0.2, 0.25, 0.0]))
X_WA0 = RigidTransform(RotationMatrix.MakeZRotation(np.pi), [0.8, 0.0, 0.4])
X_WE0 = RigidTransform(RotationMatrix.MakeYRotation(np.pi / 2), [0.55, -0.2, 0.45])


def hand_at(X_WA, q):
    """Where the hand is when the joint is at q and the anchor at X_WA (it moved rigidly)."""
    motion = X_WA @ X_WA0.inverse()
    return manifold_pose(X_WA, AXIS, motion @ X_WE0, q)


def test_replan_after_a_knock_continues_from_the_achieved_coordinate():
    plan = initial_plan(X_WA0, AXIS, X_WE0, 1.0, 0.0)
    knocked = RigidTransform(RotationMatrix.MakeZRotation(np.pi + 0.25), [0.8, 0.15, 0.4])
    X_WE = hand_at(knocked, 0.3)
    assert anchor_moved(plan, knocked, 0.05, np.radians(10))
    assert abs(achieved_coordinate(plan, knocked, X_WE) - 0.3) < 1e-9
    new = replan(plan, knocked, X_WE, 1.0, 2.0)
    assert new.version == 1 and abs(new.q_offset - 0.3) < 1e-9 and abs(new.q_goal - 0.7) < 1e-9
    # The new manifold ends where the door is fully open in the knocked anchor's frame.
    end = manifold_pose(new.X_WA, new.axis, new.X_WE0, new.q_goal)
    assert np.allclose(end.GetAsMatrix4(), hand_at(knocked, 1.0).GetAsMatrix4(), atol=1e-9)


def test_progress_is_measured_from_the_grasp_not_accumulated():
    plan = initial_plan(X_WA0, AXIS, X_WE0, 1.0, 0.0)
    moved = RigidTransform(RotationMatrix.MakeZRotation(np.pi + 0.2), [0.8, 0.12, 0.4])
    # A replan mid-knock, from an anchor estimate that lags the truth by 5 degrees...
    lagging = RigidTransform(
        RotationMatrix.MakeZRotation(np.pi + 0.2 - np.radians(5)), [0.8, 0.1, 0.4]
    )
    mid = replan(plan, lagging, hand_at(moved, 0.2), 1.0, 1.0)
    # ...does not bias the progress measured later from a correct anchor estimate.
    assert abs(achieved_coordinate(mid, moved, hand_at(moved, 0.6)) - 0.6) < 1e-9


def test_a_resumed_plan_after_a_regrasp_keeps_counting_the_total_coordinate():
    from relafford_drake.planning.replanning import resumed_plan

    plan = initial_plan(X_WA0, AXIS, X_WE0, 1.0, 0.0)
    # The door was left at 0.4; the new grasp holds it elsewhere (a turned, shifted hand).
    X_WE_new = hand_at(X_WA0, 0.4) @ RigidTransform(RotationMatrix.MakeZRotation(1.0), [0, 0.05, 0])
    new = resumed_plan(plan, X_WA0, X_WE_new, 1.0, 0.4, 3.0)
    assert new.version == 1 and abs(new.q_offset - 0.4) < 1e-9 and abs(new.q_goal - 0.6) < 1e-9
    assert abs(achieved_coordinate(new, X_WA0, X_WE_new) - 0.4) < 1e-9
    # Moving the new grasp on by 0.35 counts 0.75 in all.
    X_later = manifold_pose(new.X_WA, new.axis, new.X_WE0, 0.35)
    assert abs(achieved_coordinate(new, X_WA0, X_later) - 0.75) < 1e-9


def test_turning_axis_names_the_hypothesis_the_hand_turns_about():
    from relafford_drake.planning.replanning import hand_turn, turning_axis

    along_x = ScrewAxis(JointType.REVOLUTE, np.array([1.0, 0, 0]), np.zeros(3))
    along_y = ScrewAxis(JointType.REVOLUTE, np.array([0, -1.0, 0]), np.array([0, 0.1, 0]))
    axes = (along_x, along_y)
    X_AE0 = RigidTransform(RotationMatrix.MakeZRotation(0.4), [0.3, 0.2, 0.1])

    def turned(u, deg):
        u = np.asarray(u, float) / np.linalg.norm(u)
        R = RotationMatrix(AngleAxis(np.radians(deg), u))
        return RigidTransform(R @ X_AE0.rotation(), X_AE0.translation() + [0, 0, 0.02])

    args = (np.radians(3.0), np.radians(30.0))
    assert turning_axis(hand_turn(X_AE0, turned([0, -1, 0], 5.0)), axes, *args) == 1
    assert turning_axis(hand_turn(X_AE0, turned([1, 0, 0], 5.0)), axes, *args) == 0
    # Within 30 degrees of it, not beyond; a turn too small, or against the opening sense.
    assert turning_axis(hand_turn(X_AE0, turned([0.4, -1, 0], 5.0)), axes, *args) == 1
    assert turning_axis(hand_turn(X_AE0, turned([1, -1, 0], 5.0)), axes, *args) is None
    assert turning_axis(hand_turn(X_AE0, turned([0, -1, 0], 2.0)), axes, *args) is None
    assert turning_axis(hand_turn(X_AE0, turned([0, 1, 0], 5.0)), axes, *args) is None
    assert turning_axis(hand_turn(X_AE0, turned([0, 0, 1], 20.0)), axes, *args) is None


def test_arc_residual_is_zero_on_the_arc_and_grows_off_it():
    from relafford_drake.kinematics.manifolds import joint_motion_A
    from relafford_drake.planning.replanning import arc_residual, hand_turn

    edge = ScrewAxis(JointType.REVOLUTE, np.array([0, -1.0, 0]), np.array([0.1, 0, 0.2]))
    X_AE0 = RigidTransform(RotationMatrix.MakeZRotation(0.4), [-0.1, 0.05, 0.2])
    turned = joint_motion_A(edge, np.radians(10.0)) @ X_AE0
    w = hand_turn(X_AE0, turned)
    assert np.degrees(w @ edge.u_A) == pytest.approx(10.0, abs=1e-6)
    assert arc_residual(edge, X_AE0, turned, w) < 1e-9
    # The same turn about a line 10 cm away: the hand is 10 cm x 0.17 rad off that arc.
    other = ScrewAxis(JointType.REVOLUTE, edge.u_A, np.array([0.2, 0, 0.2]))
    assert arc_residual(other, X_AE0, turned, w) == pytest.approx(0.1 * 2 * np.sin(np.radians(5)))


def test_the_anchors_turn_about_the_parts_own_axis_is_dropped_its_tilt_kept():
    from relafford_drake.planning.replanning import without_turn_about_axis

    own = ScrewAxis(JointType.REVOLUTE, np.array([0, 0, 1.0]), np.zeros(3))
    X_WA = RigidTransform(RotationMatrix.MakeZRotation(np.pi), [0.55, -0.1, 0.3])
    plan = initial_plan(X_WA, own, RigidTransform([0.55, -0.1, 0.4]), 1.0, 0.0)
    tilt = RotationMatrix.MakeXRotation(np.radians(6))
    live = RigidTransform(
        tilt @ RotationMatrix.MakeZRotation(np.radians(20)) @ X_WA.rotation(), [0.56, -0.1, 0.3]
    )
    kept = without_turn_about_axis(plan, live)
    assert np.allclose(kept.translation(), live.translation())
    turn = kept.rotation() @ X_WA.rotation().inverse()
    assert np.allclose(turn.matrix(), tilt.matrix(), atol=1e-9)  # the swing, no twist
    # So the hand's turn on the axis measures the joint, whatever the track's turn about it.
    X_WE = manifold_pose(X_WA, own, plan.X_WE0, 0.3)
    jittered = RigidTransform(
        RotationMatrix.MakeZRotation(np.radians(25)) @ X_WA.rotation(), [0.55, -0.1, 0.3]
    )
    assert achieved_coordinate(
        plan, without_turn_about_axis(plan, jittered), X_WE
    ) == pytest.approx(0.3)


def test_a_hand_that_does_not_turn_with_its_command_on_the_axis_lags():
    # A knob turned on its own axis, the tool on the axis: the tip stays where it is, and
    # only the hand's turn tells it lags its command (a turn the wrong way against the
    # valve's stop).
    from relafford_drake.planning.replanning import TURN_LAG_LEVER, hand_lag

    own = ScrewAxis(JointType.REVOLUTE, np.array([0, 0, 1.0]), np.zeros(3))
    X_WA = RigidTransform([0.55, -0.1, 0.3])
    X_WE = RigidTransform(RotationMatrix.MakeXRotation(np.pi), [0.55, -0.1, 0.38])
    plan = initial_plan(X_WA, own, X_WE, 1.0, 0.0)
    assert hand_lag(plan, 0.5, X_WE) == pytest.approx(TURN_LAG_LEVER * 0.5)
    assert hand_lag(plan, 0.5, manifold_pose(X_WA, own, X_WE, 0.5)) == pytest.approx(0.0, abs=1e-9)
