"""Segmentation by motion: did the part the robot holds move with its hand?"""

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from relafford_drake.perception.pointcloud import depth_to_points
from relafford_drake.perception.tracking import held_part_follows, motion_evidence
from tests.synthetic_rgbd import HANDLE_LABEL, Box, calibration, microwave_scene, render

CALIB = calibration()
K, X_WC = CALIB.intrinsics(), CALIB.X_PC


def _handle_points():
    depth, label = render(microwave_scene(), CALIB)
    return depth_to_points(depth, K, X_WC, label == HANDLE_LABEL)


def _frame(handle_offset):
    """The microwave with its handle moved by ``handle_offset`` (the body stays)."""
    floor, body, handle = microwave_scene()
    return render([floor, body, handle.moved(handle_offset)], CALIB)[0]


def test_a_part_that_moved_with_the_hand_is_seen_where_the_hand_took_it():
    pts = _handle_points()
    pull = RigidTransform([-0.06, 0.0, 0.0])  # the hand pulled 6 cm towards the robot
    depth = _frame([-0.06, 0.0, 0.0])
    moved, n = motion_evidence(depth, K, X_WC, pts, pull)
    stayed, _ = motion_evidence(depth, K, X_WC, pts, RigidTransform())
    assert n > 30 and moved > 0.9 and stayed < 0.3
    assert held_part_follows(depth, K, X_WC, pts, pull) is True


def test_a_part_the_hand_did_not_take_is_seen_where_it_was():
    """The cup sealed on something else and pulled it away: the handle is still there."""
    pts = _handle_points()
    pull = RigidTransform([-0.06, 0.0, 0.0])
    depth = _frame([0.0, 0.0, 0.0])
    assert held_part_follows(depth, K, X_WC, pts, pull) is False


def test_a_turn_about_a_hinge_is_told_apart_too():
    pts = _handle_points()
    hinge = np.array([0.60, 0.24, 0.0])
    R = RotationMatrix.MakeZRotation(-0.25)  # the door swung 14 degrees towards the robot
    turn = RigidTransform(hinge) @ RigidTransform(R) @ RigidTransform(-hinge)
    assert held_part_follows(_frame([0.0, 0.0, 0.0]), K, X_WC, pts, turn) is False


def test_without_a_view_of_where_it_was_it_cannot_tell():
    pts = _handle_points()
    depth = _frame([0.0, 0.0, 0.0])
    # The arm between the camera and the handle's place: unknown, not evidence.
    floor, body, handle = microwave_scene()
    mid = 0.5 * (handle.centre + X_WC.translation())
    arm = Box(mid - 0.08, mid + 0.08, 9)
    hidden = render([floor, body, handle, arm], CALIB)[0]
    assert held_part_follows(hidden, K, X_WC, pts, RigidTransform([-0.06, 0, 0])) is None
    assert held_part_follows(depth, K, X_WC, pts, RigidTransform([-0.06, 0, 0])) is False
    # The hand hides the whole part: nothing is testable.
    everything = lambda p: np.ones(len(p), bool)  # noqa: E731
    assert (
        held_part_follows(depth, K, X_WC, pts, RigidTransform([-0.06, 0, 0]), exclude=everything)
        is None
    )
