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
    on_arm = lambda p: np.all((p >= arm.lo - 0.005) & (p <= arm.hi + 0.005), axis=1)  # noqa: E731
    pull = RigidTransform([-0.06, 0, 0])
    assert held_part_follows(hidden, K, X_WC, pts, pull, exclude=on_arm) is None
    # Not known as the robot, a surface in front of where the part was says it is not there.
    assert held_part_follows(hidden, K, X_WC, pts, pull) is True
    assert held_part_follows(depth, K, X_WC, pts, RigidTransform([-0.06, 0, 0])) is False
    # The hand hides the whole part: nothing is testable.
    everything = lambda p: np.ones(len(p), bool)  # noqa: E731
    assert (
        held_part_follows(depth, K, X_WC, pts, RigidTransform([-0.06, 0, 0]), exclude=everything)
        is None
    )


def test_icp_does_not_slide_along_what_the_template_does_not_constrain():
    """A box's top face alone fixes no horizontal direction: a registration of it keeps its
    horizontal position (it slid a microwave's track 3 cm as the arm approached)."""
    from relafford_drake.perception.tracking import TemplateTracker, weak_motions

    g = np.linspace(-0.15, 0.15, 40)
    top = np.array([[x, y, 0.4] for x in g for y in g])
    _, _, weak = weak_motions(top, 0.024)
    assert len(weak) == 3  # two slides in its plane and the turn about its normal
    assert np.allclose(weak[:, [0, 1, 5]], 0.0, atol=1e-6)  # no tilt, no lift
    corner = np.vstack(
        [
            top,
            [[0.15, y, z] for y in g for z in np.linspace(0.1, 0.4, 30)],
            [[x, 0.15, z] for x in g for z in np.linspace(0.1, 0.4, 30)],
        ]
    )
    assert len(weak_motions(corner, 0.024)[2]) == 0
    rng = np.random.default_rng(0)
    tracker = TemplateTracker(top)
    # Seen again in part, shifted 2 cm sideways in its own plane (noise, the arm hiding its
    # far side): the step along what it does not constrain is not taken.
    seen = top[np.abs(top[:, 0]) < 0.1] + [0.02, 0.0, 0.0]
    reg = tracker.register(seen + rng.normal(0.0, 0.001, seen.shape), RigidTransform())
    assert np.linalg.norm(reg.T.translation()[:2]) < 1e-9
    # Lifted 1 cm as well: a motion along what it fixes is taken.
    lifted = top + [0.0, 0.0, 0.01]
    reg = tracker.register(lifted + rng.normal(0.0, 0.001, lifted.shape), RigidTransform())
    assert abs(reg.T.translation()[2] - 0.01) < 0.002


def _window(sash_offset=(0.0, 0.0, 0.0)):
    """A window unit facing the robot: a frame box with a 40 × 30 cm sash 1 cm in front of
    it, slid along its own plane (y) by ``sash_offset``."""
    floor = Box(np.array([-2.0, -2.0, -0.05]), np.array([3.0, 2.0, 0.0]), 3)
    frame = Box(np.array([0.62, -0.45, 0.05]), np.array([0.68, 0.45, 0.45]), 1)
    sash = Box(np.array([0.60, -0.40, 0.10]), np.array([0.61, 0.0, 0.40]), 2)
    return [floor, frame, sash.moved(sash_offset)]


def test_a_sash_slid_along_its_own_plane_is_seen_to_follow_the_hand():
    """An in-plane slide leaves most of the sash's old pixels on the sash: only the strip it
    uncovered tells, and the moved sash must cover its old place without resampling holes."""
    depth, label = render(_window(), CALIB)
    # Perception keeps a subsample of the part's pixels (a voxel grid): every third one here.
    pts = depth_to_points(depth, K, X_WC, label == 2)[::3]
    slide = RigidTransform([0.0, 0.04, 0.0])  # the hand slid 4 cm along the frame
    assert held_part_follows(render(_window([0.0, 0.04, 0.0]), CALIB)[0], K, X_WC, pts, slide)
    assert held_part_follows(depth, K, X_WC, pts, slide) is False
