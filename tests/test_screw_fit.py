"""Screw fits to observed poses (kinematics/screw_fit.py): exact to 1e-9, then with noise and
on a partial arc."""

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from relafford_drake.graph import JointType, ScrewAxis
from relafford_drake.kinematics.manifolds import joint_motion_A
from relafford_drake.kinematics.screw_fit import (
    direction_angle,
    fit_prismatic,
    fit_revolute,
    line_distance,
)


def random_pose(rng):
    return RigidTransform(RollPitchYaw(rng.uniform(-np.pi, np.pi, 3)), rng.uniform(-1, 1, 3))


def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def trajectory(axis, X_0, qs):
    """The poses of a body at X_0 (in A) after the joint moved by each q."""
    return [joint_motion_A(axis, q) @ X_0 for q in qs]


def noisy(rng, poses, sigma_p, sigma_r):
    out = []
    for X in poses:
        dR = RotationMatrix(RollPitchYaw(rng.normal(0.0, sigma_r, 3)))
        out.append(RigidTransform(dR @ X.rotation(), X.translation() + rng.normal(0, sigma_p, 3)))
    return out


def foot(u, p, x):
    """The point of the line (u, p) nearest x."""
    return p + ((x - p) @ u) * u


def test_revolute_fit_is_exact_on_exact_data():
    rng = np.random.default_rng(1)
    for _ in range(5):
        u = unit(rng.normal(size=3))
        axis = ScrewAxis(JointType.REVOLUTE, u, rng.uniform(-0.5, 0.5, 3))
        X_0 = random_pose(rng)
        qs = np.linspace(0.0, 1.0, 12) ** 1.5  # uneven steps, as a min-jerk profile gives
        prior = rng.uniform(-1, 1, 3)
        fit = fit_revolute(trajectory(axis, X_0, qs), p_prior=prior)
        assert np.allclose(fit.u, u, atol=1e-9)
        assert np.allclose(fit.p, foot(u, axis.p_A, prior), atol=1e-9)
        assert np.allclose(fit.q, qs, atol=1e-9)
        assert fit.angle == pytest.approx(1.0, abs=1e-9) and fit.span == pytest.approx(1.0)
        assert fit.rotation_residual < 1e-9 and fit.position_residual < 1e-9


def test_revolute_fit_orients_the_axis_along_the_observed_motion():
    axis = ScrewAxis(JointType.REVOLUTE, np.array([0.0, 0.0, 1.0]), np.array([0.3, 0.1, 0.0]))
    X_0 = RigidTransform([0.5, -0.2, 0.4])
    # The body turned the negative way about +z: the fit says +0.6 about −z.
    fit = fit_revolute(trajectory(axis, X_0, np.linspace(0.0, -0.6, 7)))
    assert np.allclose(fit.u, [0, 0, -1], atol=1e-9) and fit.angle == pytest.approx(0.6)
    # Without a prior, the point is the axis point nearest the first position.
    assert np.allclose(fit.p, [0.3, 0.1, 0.4], atol=1e-9)
    # Out and (almost) back: the largest excursion decides the sign.
    fit = fit_revolute(trajectory(axis, X_0, [0.0, 0.2, 0.4, 0.3, 0.01]))
    assert np.allclose(fit.u, [0, 0, 1], atol=1e-9) and fit.span == pytest.approx(0.4)


def test_revolute_fit_with_noise():
    rng = np.random.default_rng(2)
    u = unit([0.1, -0.2, 1.0])
    axis = ScrewAxis(JointType.REVOLUTE, u, np.array([0.8, 0.3, 0.4]))
    X_0 = RigidTransform(RollPitchYaw(0.1, 1.4, -0.3), [0.5, 0.0, 0.45])  # 45 cm off the hinge
    poses = noisy(rng, trajectory(axis, X_0, np.linspace(0.0, np.radians(40), 40)), 1e-3, 0.003)
    fit = fit_revolute(poses, p_prior=axis.p_A)
    assert np.degrees(direction_angle(fit.u, u)) < 1.0
    assert line_distance(fit.u, fit.p, u, axis.p_A, X_0.translation()) < 0.01
    assert 5e-4 < fit.position_residual < 3e-3  # the noise shows as residual


def test_revolute_fit_on_a_partial_arc_with_noise():
    """5-10 degrees of a door 45 cm from its hinge, 15 poses with 0.5 mm / 0.03 deg noise:
    the hinge line to 1-2 cm (200 trials: 95th percentile 2.3 cm at 5 deg, 1.2 cm at 10)."""
    rng = np.random.default_rng(3)
    axis = ScrewAxis(JointType.REVOLUTE, np.array([0.0, 0.0, 1.0]), np.array([0.9, 0.35, 0.2]))
    X_0 = RigidTransform(RotationMatrix.MakeYRotation(np.pi / 2), [0.55, -0.2, 0.45])
    for arc, tolerance in ((5.0, 0.03), (8.0, 0.02), (10.0, 0.015)):
        qs = np.radians(arc) * np.linspace(0.0, 1.0, 15)
        fit = fit_revolute(noisy(rng, trajectory(axis, X_0, qs), 5e-4, 5e-4), p_prior=axis.p_A)
        assert np.degrees(direction_angle(fit.u, [0, 0, 1])) < 2.0
        assert fit.span == pytest.approx(np.radians(arc), abs=np.radians(0.3))
        assert line_distance(fit.u, fit.p, [0, 0, 1], axis.p_A, X_0.translation()) < tolerance


def test_revolute_fit_without_rotation_falls_back_to_the_prior_direction():
    X = RigidTransform([0.1, 0.2, 0.3])
    fit = fit_revolute([X, X, X], p_prior=[0.0, 0.0, 0.0], u_prior=[0.0, 1.0, 0.0])
    assert np.allclose(fit.u, [0, 1, 0]) and fit.span == 0.0 and np.allclose(fit.p, 0.0)
    with pytest.raises(ValueError):
        fit_revolute([X])


def test_prismatic_fit_is_exact_on_exact_data_and_with_noise():
    rng = np.random.default_rng(4)
    v = unit(rng.normal(size=3))
    axis = ScrewAxis(JointType.PRISMATIC, v, np.zeros(3))
    X_0 = random_pose(rng)
    qs = np.linspace(0.0, 0.2, 10)
    fit = fit_prismatic(trajectory(axis, X_0, qs))
    assert np.allclose(fit.u, v, atol=1e-9) and np.allclose(fit.q, qs, atol=1e-9)
    assert fit.distance == pytest.approx(0.2, abs=1e-9)
    assert fit.position_residual < 1e-9 and fit.rotation_residual < 1e-9
    # Pushed back in: the direction flips with the observed motion.
    fit = fit_prismatic(trajectory(axis, X_0, -qs))
    assert np.allclose(fit.u, -v, atol=1e-9)
    # 3 cm with 0.5 mm noise: the direction to about a degree.
    qs = np.linspace(0.0, 0.03, 15)
    fit = fit_prismatic(noisy(rng, trajectory(axis, X_0, qs), 5e-4, 1e-3))
    assert np.degrees(direction_angle(fit.u, v)) < 2.0
    assert fit.distance == pytest.approx(0.03, abs=2e-3)


def test_line_distance_and_direction_angle():
    z = np.array([0.0, 0.0, 1.0])
    assert line_distance(z, [0, 0, 0], z, [0.1, 0, 5.0], [1, 1, 1]) == pytest.approx(0.1)
    # Skew lines: the distance where line a passes the reference point.
    tilted = unit([0.1, 0.0, 1.0])
    assert line_distance(z, [0, 0, 0], tilted, [0, 0, 0], [0, 0, 1.0]) == pytest.approx(
        np.sin(np.arctan(0.1))
    )
    assert direction_angle(z, -z) == pytest.approx(np.pi)
    assert direction_angle(z, tilted) == pytest.approx(np.arctan(0.1))


def test_refined_axis_errors_against_the_true_joint():
    """evaluation.screw_axis_errors: the refined axis, in the anchor frame tracked when it was
    fitted, against the true joint in the object frame."""
    from relafford_drake.evaluation import screw_axis_errors
    from relafford_drake.scenes.objects.base import JointGroundTruth

    X_WO = RigidTransform(RotationMatrix.MakeZRotation(0.4), [0.8, 0.1, 0.0])
    joint = JointGroundTruth(
        "hinge", JointType.REVOLUTE, np.array([0, 0, 1.0]), np.array([0.2, 0.3, 0]), 0, 1.5, 0.1
    )
    X_WA = RigidTransform(RotationMatrix.MakeZRotation(-0.3), [0.5, -0.2, 0.3])
    # The true hinge expressed in A, then moved 2 cm off it (⊥ to the line), then tilted.
    u_A = X_WA.rotation().inverse() @ (X_WO.rotation() @ joint.axis_O)
    p_A = X_WA.inverse() @ (X_WO @ joint.point_O)
    off = unit(np.cross(u_A, [1.0, 0, 0]))
    exact = ScrewAxis(JointType.REVOLUTE, u_A, p_A + 0.5 * u_A)
    angle, distance = screw_axis_errors(exact, X_WA, np.zeros(3), joint, X_WO)
    assert angle == pytest.approx(0.0, abs=1e-6) and distance == pytest.approx(0.0, abs=1e-9)
    shifted = ScrewAxis(JointType.REVOLUTE, u_A, p_A + 0.02 * off)
    angle, distance = screw_axis_errors(shifted, X_WA, np.zeros(3), joint, X_WO)
    assert distance == pytest.approx(2.0, abs=1e-9)
    tilted = ScrewAxis(JointType.REVOLUTE, RotationMatrix(AngleAxis(0.1, off)) @ u_A, p_A)
    angle, _ = screw_axis_errors(tilted, X_WA, np.zeros(3), joint, X_WO)
    assert angle == pytest.approx(np.degrees(0.1), abs=1e-6)
    assert screw_axis_errors(None, None, np.zeros(3), joint, X_WO) == (None, None)


def test_compliant_fit_is_exact_on_exact_data_and_undoes_a_twisting_grasp():
    rng = np.random.default_rng(5)
    axis = ScrewAxis(JointType.REVOLUTE, unit([0.05, 0.0, 1.0]), np.array([0.9, 0.35, 0.2]))
    X_0 = RigidTransform(RotationMatrix.MakeYRotation(np.pi / 2), [0.55, -0.2, 0.45])
    qs = np.radians(40.0) * np.linspace(0.0, 1.0, 20) ** 2
    exact = trajectory(axis, X_0, qs)
    fit = fit_revolute(exact, p_prior=axis.p_A, rotation_sigma=np.radians(3.0))
    assert np.allclose(fit.u, axis.u_A, atol=1e-9)
    assert np.allclose(fit.p, foot(axis.u_A, axis.p_A, axis.p_A), atol=1e-9)
    assert fit.position_residual < 1e-9 and fit.twist_residual < 1e-9
    # The hand sits on the part's arc (0.1 mm noise), 70 cm from the hinge, but turns 10 %
    # less than the part, as a suction cup's rotational spring lets it: the rigid fit puts
    # the hinge 7 cm off (70 / 0.9 - 70), the compliant one within about a centimetre
    # (200 trials: median 0.8 cm, the rotation prior's pull; worst 1.2 cm).
    twisted = [
        RigidTransform(joint_motion_A(axis, 0.9 * q).rotation() @ X_0.rotation(), X.translation())
        for q, X in zip(qs, noisy(rng, exact, 1e-4, 0.0), strict=True)
    ]
    near = X_0.translation()
    rigid = fit_revolute(twisted, p_prior=axis.p_A)
    compliant = fit_revolute(twisted, p_prior=axis.p_A, rotation_sigma=np.radians(3.0))
    assert line_distance(rigid.u, rigid.p, axis.u_A, axis.p_A, near) > 0.06
    assert line_distance(compliant.u, compliant.p, axis.u_A, axis.p_A, near) < 0.015
    assert compliant.twist_residual > np.radians(1.0)  # the fit saw the grasp twist


def test_path_residual_is_the_hands_distance_from_an_axis_own_arc_or_line():
    from relafford_drake.graph import JointType
    from relafford_drake.kinematics.screw_fit import path_residual

    u, p = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.3, 0.0])
    start = np.array([-0.3, 0.0, 0.2])
    on_arc = [
        RigidTransform(
            RotationMatrix.MakeZRotation(q), p + RotationMatrix.MakeZRotation(q) @ (start - p)
        )
        for q in np.radians(np.arange(0.0, 20.0, 2.0))
    ]
    assert path_residual(JointType.REVOLUTE, u, p, on_arc) < 1e-9
    # The same arc seen from a hinge 5 cm further out: the hand leaves that circle.
    assert path_residual(JointType.REVOLUTE, u, p + [0.0, 0.05, 0.0], on_arc) > 0.003
    line = [RigidTransform(start + [0.0, 0.0, s]) for s in np.linspace(0.0, 0.1, 6)]
    assert path_residual(JointType.PRISMATIC, u, p, line) < 1e-12
    assert path_residual(JointType.PRISMATIC, [1.0, 0.0, 0.0], p, line) > 0.02
