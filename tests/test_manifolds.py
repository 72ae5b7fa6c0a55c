"""The manifold math of docs/architecture.md (Constraint manifolds), to 1e-9."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from relafford_drake.graph import JointType, ScrewAxis
from relafford_drake.kinematics.manifolds import (
    grasp_offset,
    joint_coordinate,
    manifold_pose,
    min_jerk,
)
from relafford_drake.kinematics.se3 import se3_exp, se3_log, so3_exp, so3_log

rng = np.random.default_rng(7)


def random_pose():
    return RigidTransform(RollPitchYaw(rng.uniform(-np.pi, np.pi, 3)), rng.uniform(-1, 1, 3))


def revolute_axis():
    u = rng.normal(size=3)
    return ScrewAxis(JointType.REVOLUTE, u / np.linalg.norm(u), rng.uniform(-0.3, 0.3, 3))


def test_q_zero_returns_start_pose():
    for joint in JointType:
        axis = ScrewAxis(joint, np.array([0, 0, 1.0]), np.array([0.1, 0.2, 0]), pitch=0.01)
        X_WA, X_WE0 = random_pose(), random_pose()
        X = manifold_pose(X_WA, axis, X_WE0, 0.0)
        assert np.allclose(X.GetAsMatrix4(), X_WE0.GetAsMatrix4(), atol=1e-12)


def test_revolute_keeps_grasp_and_axis_distance():
    X_WA, X_WP, X_WE0 = random_pose(), random_pose(), random_pose()
    axis = revolute_axis()
    X_PE = grasp_offset(X_WP, X_WE0)
    u_W = X_WA.rotation() @ axis.u_A
    p_W = X_WA @ axis.p_A

    def dist_to_axis(p):
        return np.linalg.norm(np.cross(p - p_W, u_W))

    d0 = dist_to_axis(X_WE0.translation())
    for q in np.linspace(-2.0, 2.0, 9):
        X_WE = manifold_pose(X_WA, axis, X_WE0, q)
        # The primary moves with the same rigid motion, so X_PE stays what it was.
        X_WPq = manifold_pose(X_WA, axis, X_WP, q)
        assert np.allclose(grasp_offset(X_WPq, X_WE).GetAsMatrix4(), X_PE.GetAsMatrix4(), atol=1e-9)
        assert abs(dist_to_axis(X_WE.translation()) - d0) < 1e-9
        # Rotation by q about u, and the coordinate read back is q.
        X_AE0 = X_WA.inverse() @ X_WE0
        X_AE = X_WA.inverse() @ X_WE
        assert abs(joint_coordinate(axis, X_AE0, X_AE) - q) < 1e-9


def test_prismatic_moves_exactly_q_along_v():
    X_WA, X_WE0 = random_pose(), random_pose()
    v = np.array([0.3, -0.4, 0.5])
    axis = ScrewAxis(JointType.PRISMATIC, v / np.linalg.norm(v), np.zeros(3))
    v_W = X_WA.rotation() @ axis.u_A
    for q in (-0.2, 0.05, 0.3):
        X = manifold_pose(X_WA, axis, X_WE0, q)
        assert np.allclose(X.translation() - X_WE0.translation(), q * v_W, atol=1e-9)
        assert np.allclose(X.rotation().matrix(), X_WE0.rotation().matrix(), atol=1e-12)
        X_AE0, X_AE = X_WA.inverse() @ X_WE0, X_WA.inverse() @ X
        assert abs(joint_coordinate(axis, X_AE0, X_AE) - q) < 1e-9


def test_helical_advances_pitch_times_angle():
    axis = ScrewAxis(JointType.HELICAL, np.array([0, 0, 1.0]), np.array([0.1, 0, 0]), pitch=0.004)
    X_WE0 = RigidTransform([0.1, 0.0, 0.0])  # on the axis
    X = manifold_pose(RigidTransform(), axis, X_WE0, 2 * np.pi)
    assert np.allclose(X.translation(), [0.1, 0.0, 0.004 * 2 * np.pi], atol=1e-9)


@pytest.mark.parametrize("trial", range(20))
def test_exp_log_round_trips(trial):
    xi = rng.uniform(-1, 1, 6)
    xi[:3] *= rng.uniform(0.0, 3.0) / max(np.linalg.norm(xi[:3]), 1e-12)
    X = se3_exp(xi)
    assert np.allclose(se3_log(X), xi, atol=1e-9)
    X2 = se3_exp(se3_log(X))
    assert np.allclose(X2.GetAsMatrix4(), X.GetAsMatrix4(), atol=1e-9)
    w = xi[:3]
    assert np.allclose(so3_log(so3_exp(w)), w, atol=1e-9)


def test_small_and_near_pi_rotations():
    for w in (np.array([1e-10, 0, 0]), np.array([0, 0, np.pi - 1e-8])):
        assert np.allclose(so3_log(so3_exp(w)), w, atol=1e-6)


def test_min_jerk_endpoints():
    assert min_jerk(0.0) == 0.0 and min_jerk(1.0) == 1.0 and abs(min_jerk(0.5) - 0.5) < 1e-12
    assert min_jerk(-1.0) == 0.0 and min_jerk(2.0) == 1.0


def test_a_lift_is_taken_past_the_vertical_where_the_lid_stays_open():
    from relafford_drake.kinematics.manifolds import STAY_OPEN_MARGIN, stay_open_target

    up = np.array([0.0, 0.0, 1.0])
    # A lid lying along +x from its hinge on the y axis; +q about −y lifts it.
    lift = ScrewAxis(JointType.REVOLUTE, np.array([0.0, -1.0, 0.0]), np.zeros(3))
    c = np.array([0.15, 0.0, 0.0])
    assert stay_open_target(lift, c, np.radians(80), up) == pytest.approx(
        np.pi / 2 + STAY_OPEN_MARGIN
    )
    # A centre seen above the hinge line counts as level: it errs to opening further.
    assert stay_open_target(lift, c + [0, 0, 0.02], np.radians(80), up) == pytest.approx(
        np.pi / 2 + STAY_OPEN_MARGIN
    )
    # Targets past the vertical, closing, and a vertical hinge (a door) are kept.
    assert stay_open_target(lift, c, np.radians(110), up) == pytest.approx(np.radians(110))
    assert stay_open_target(lift, c, -np.radians(80), up) == pytest.approx(-np.radians(80))
    door = ScrewAxis(JointType.REVOLUTE, np.array([0.0, 0.0, 1.0]), np.zeros(3))
    assert stay_open_target(door, c, np.radians(80), up) == pytest.approx(np.radians(80))
    # A sense of rotation that lowers the part (a drop-down door opening) is kept too.
    down = ScrewAxis(JointType.REVOLUTE, np.array([0.0, 1.0, 0.0]), np.zeros(3))
    assert stay_open_target(down, c, np.radians(80), up) == pytest.approx(np.radians(80))
