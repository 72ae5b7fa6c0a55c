"""Least-squares fits of a joint's screw to the observed poses of the body that it moves.

Why: the axis rules read the joint off two parts' boxes, and a hinge line a few centimetres off
makes the arm fight the door (torn seals, stalls). Once the hand holds the part, its own poses
in the anchor frame, X_AE(t_k) = X_WA(t_k)⁻¹ · X_WE(t_k), trace the real joint (the compliant
arm is pulled most of the way onto the true arc), so the screw can be re-estimated from them
(docs/architecture.md, Replanning: "Online screw refinement").

Every fit takes poses X_k of one rigid body in a fixed frame (here A), the first one the
reference. The relative motions M_k = X_k · X_0⁻¹ (rotation R_k0 = R_k R_0ᵀ, translation
p_k − R_k0 p_0) are all motions of the same joint:

* **Revolute direction** u: the principal direction of the rotation vectors
  ω_k = log(R_k0) = q_k u, i.e. the unit eigenvector of Σ ω_k ω_kᵀ with the largest eigenvalue
  (each relative rotation weighted by its angle; the sign ambiguity of the log does not
  matter). Off-axis rotation is the residual.
* **Revolute point** c: a point on the axis is fixed by every M_k, so the stacked equations
  (I − R_k0) c = p_k − R_k0 p_0 hold for all k (the axis form of SARA, Ehrig et al., "A survey
  of formal methods for determining functional joint axes", J. Biomech. 40(10), 2007; the
  rotation-centre equations of a finite helical axis, Spoor & Veldpaus, J. Biomech. 13, 1980).
  They do not constrain c along u, so c is solved in least squares in the plane ⊥ u through a
  prior point: the result is the point of the fitted axis nearest that prior. The residual
  ‖c + R_k0 (p_0 − c) − p_k‖ is how far each observed position is from the fitted arc.
* **Compliant grasp** (``rotation_sigma``): a hand held to the part through a suction cup
  follows the part's *positions* to a millimetre but its *orientation* only to degrees (the
  cup's rotational spring is soft against the wrist's): on the simulated oven and dishwasher
  the hand turned 8–12 % less than the door, which biases the rotation-centre equations by
  centimetres on a short arc. The point is then re-fitted with the part's angle φ_k at each
  pose free: minimise Σ ‖p_k − c − R_u(φ_k)(p_0 − c)‖² / σ_p² + Σ (φ_k − q_k)² / σ_θ², a
  circle fit of the positions in the plane ⊥ u (geometric, not Kåsa's algebraic one) with the
  observed rotations q_k as a prior. Gauss-Newton from the rigid solution, each φ_k
  eliminated by its Schur complement as in bundle adjustment (Triggs et al., "Bundle
  adjustment — a modern synthesis", 2000). On a short arc the rotations decide; as the arc
  grows, the curvature of the positions does.
* **Prismatic direction** v: the principal direction (total least squares line, via SVD) of
  the positions p_k; the residual is their RMS distance from that line.

Signs follow the observed motion: u or v is oriented so that the net motion (the last pose
against the first) has a positive coordinate; the motion was commanded, so the caller orients
it to the commanded sense. The same kind of model fitting to articulated-object trajectories:
Sturm, Stachniss & Burgard, "A probabilistic framework for learning kinematic models of
articulated objects", JAIR 41, 2011.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform

from relafford_drake.graph import JointType
from relafford_drake.kinematics.se3 import hat, so3_log


@dataclass(frozen=True)
class RevoluteFit:
    """A revolute axis fitted to observed poses, and how well it explains them."""

    # Unit direction, oriented so that the net observed motion is a positive rotation.
    u: np.ndarray
    # The point of the fitted axis nearest the prior point (or the first position).
    p: np.ndarray
    # Net rotation (rad, ≥ 0 by the sign convention) and the largest |rotation| observed.
    angle: float
    span: float
    # RMS off-axis rotation (rad) and RMS distance of the positions from the fitted arc (m).
    rotation_residual: float
    position_residual: float
    # The observed rotation of every pose about u from the first (rad).
    q: np.ndarray
    # RMS difference (rad) between the observed rotations and the angles the compliant fit
    # gives the poses (0 without ``rotation_sigma``).
    twist_residual: float = 0.0


@dataclass(frozen=True)
class PrismaticFit:
    """A prismatic direction fitted to observed positions."""

    # Unit direction, oriented so that the net observed displacement is positive.
    u: np.ndarray
    # Net displacement along u (m, ≥ 0) and the largest |displacement| from the first pose.
    distance: float
    span: float
    # RMS distance of the positions from the fitted line (m) and RMS rotation angle from the
    # first pose (rad; a slide does not rotate).
    position_residual: float
    rotation_residual: float
    # The displacement of every pose along u from the first (m).
    q: np.ndarray


def _split(poses: Sequence[RigidTransform]) -> tuple[np.ndarray, np.ndarray]:
    if len(poses) < 2:
        raise ValueError(f"a screw fit needs at least 2 poses, got {len(poses)}")
    R = np.array([X.rotation().matrix() for X in poses])
    p = np.array([X.translation() for X in poses])
    return R, p


def _orient(u: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flip (u, q) so that the net motion is positive; when the motion came back to (almost)
    where it started, the largest excursion decides."""
    ref = q[-1] if abs(q[-1]) >= 0.5 * np.max(np.abs(q)) else q[np.argmax(np.abs(q))]
    return (-u, -q) if ref < 0 else (u, q)


def _vee_batch(M: np.ndarray) -> np.ndarray:
    """vee of the skew parts of a stack of 3 × 3 matrices (N, 3, 3) → (N, 3)."""
    return 0.5 * np.stack(
        [M[:, 2, 1] - M[:, 1, 2], M[:, 0, 2] - M[:, 2, 0], M[:, 1, 0] - M[:, 0, 1]], axis=1
    )


def _log_batch(R: np.ndarray) -> np.ndarray:
    """so3_log of each rotation of a stack (N, 3, 3) → (N, 3); near π one at a time."""
    cos_theta = np.clip((np.trace(R, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    theta = np.arccos(cos_theta)
    s = _vee_batch(R)
    scale = np.ones_like(theta)
    big = theta >= 1e-9
    scale[big] = theta[big] / np.sin(theta[big]).clip(1e-300)
    w = s * scale[:, None]
    for k in np.flatnonzero(np.pi - theta < 1e-6):
        w[k] = so3_log(R[k])
    return w


def _rotation_about_batch(R: np.ndarray, u: np.ndarray) -> np.ndarray:
    """rotation_about(R_k, u) for a stack of rotations (N, 3, 3) → (N,)."""
    return np.arctan2(_vee_batch(R) @ u, (np.trace(R, axis1=1, axis2=2) - 1.0) / 2.0)


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2))) if x.size else 0.0


def _compliant_centre(
    p: np.ndarray, u: np.ndarray, c_init: np.ndarray, q: np.ndarray, weight: float
) -> tuple[np.ndarray, np.ndarray]:
    """The axis point (3D, ⊥ u from ``c_init``) and the body's angles φ_k that minimise

        Σ_k ‖p_k − c − R_u(φ_k)(p_0 − c)‖² + weight² Σ_k (φ_k − q_k)²

    in the plane ⊥ u (Gauss-Newton from c_init, φ = q; each φ_k is eliminated by its Schur
    complement, so an iteration solves a 2 × 2 system). ``weight`` (m/rad) is σ_p / σ_θ."""
    e1 = np.linalg.svd(np.eye(3) - np.outer(u, u))[0][:, 0]
    E = np.c_[e1, np.cross(u, e1)]  # right-handed about u: R_u(φ) e1 = cos φ e1 + sin φ e2
    P = (p - c_init) @ E
    v0, Pk, qk = P[0], P[1:], q[1:]

    def residuals(c, phi):
        v = v0 - c
        cs, sn = np.cos(phi), np.sin(phi)
        Rv = np.c_[cs * v[0] - sn * v[1], sn * v[0] + cs * v[1]]
        return Pk - c - Rv, weight * (phi - qk), Rv, cs, sn

    def cost(r, rt):
        return float(np.sum(r**2) + np.sum(rt**2))

    c, phi = np.zeros(2), qk.copy()
    r, rt, Rv, cs, sn = residuals(c, phi)
    for _ in range(50):
        # Jacobians of the residuals: ∂r_k/∂c = −(I − R_k), ∂r_k/∂φ_k = −J R_k v, ∂rt_k/∂φ_k = w.
        Jc = -np.stack([np.c_[1 - cs, sn], np.c_[-sn, 1 - cs]], axis=1)  # (K, 2, 2)
        Jp = np.c_[Rv[:, 1], -Rv[:, 0]]
        h = np.sum(Jp**2, axis=1) + weight**2
        Hcp = np.einsum("kij,ki->kj", Jc, Jp)
        gc = np.einsum("kij,ki->j", Jc, r)
        gp = np.sum(Jp * r, axis=1) + weight * rt
        S = np.einsum("kij,kil->jl", Jc, Jc) - np.einsum("ki,kj,k->ij", Hcp, Hcp, 1.0 / h)
        rhs = -gc + np.einsum("ki,k->i", Hcp, gp / h)
        dc = np.linalg.solve(S + 1e-15 * np.eye(2), rhs)
        dphi = (-gp - Hcp @ dc) / h
        step, before = 1.0, cost(r, rt)
        while step > 1e-6:
            trial = residuals(c + step * dc, phi + step * dphi)
            if cost(trial[0], trial[1]) <= before:
                break
            step *= 0.5
        else:
            break
        c, phi = c + step * dc, phi + step * dphi
        r, rt, Rv, cs, sn = trial
        if max(np.max(np.abs(step * dc)), np.max(np.abs(step * dphi), initial=0.0)) < 1e-14:
            break
    return c_init + E @ c, np.r_[0.0, phi]


def fit_revolute(
    poses: Sequence[RigidTransform],
    p_prior: np.ndarray | None = None,
    u_prior: np.ndarray | None = None,
    rotation_sigma: float | None = None,
    position_sigma: float = 1e-3,
) -> RevoluteFit:
    """Fit a revolute axis to the poses of a body turning about it (method: module docstring).

    ``p_prior`` picks the point returned on the axis (the one nearest it; default the first
    position). ``u_prior`` is the direction returned when nothing rotated (default z).

    ``rotation_sigma`` (rad) is for a body held through a compliant grasp, whose observed
    orientation lags the part's (the hand at a suction cup twists by degrees, its position
    moves by millimetres): the point is then re-fitted with each pose's angle free, the
    observed rotation only a prior of standard deviation ``rotation_sigma`` against position
    errors of ``position_sigma`` (m; only their ratio matters). Its limit of a large
    ``rotation_sigma`` is a circle fit of the positions; None (default) trusts the orientations
    exactly (the stacked rotation-centre equations alone).
    """
    R, p = _split(poses)
    R_k0 = R[1:] @ R[0].T
    w = _log_batch(R_k0)
    angles = np.linalg.norm(w, axis=1)
    if np.max(angles) < 1e-12:
        u = np.array([0.0, 0.0, 1.0]) if u_prior is None else np.asarray(u_prior, float)
        u = u / np.linalg.norm(u)
    else:
        # The principal direction of the rotation vectors: Σ ω ωᵀ = Σ q² u uᵀ when exact.
        _, vecs = np.linalg.eigh(w.T @ w)
        u = vecs[:, -1]
    q = np.r_[0.0, _rotation_about_batch(R_k0, u)]
    u, q = _orient(u, q)
    off_axis = w - np.outer(w @ u, u)
    # (I − R_k0) c = p_k − R_k0 p_0, with c = c_0 + B y in the plane ⊥ u through the prior.
    c0 = p[0] if p_prior is None else np.asarray(p_prior, float)
    B = np.linalg.svd(np.eye(3) - np.outer(u, u))[0][:, :2]
    A = (np.eye(3) - R_k0).reshape(-1, 3)
    b = (p[1:] - R_k0 @ p[0]).reshape(-1)
    if np.max(angles) < 1e-12:
        c = c0
    else:
        y = np.linalg.lstsq(A @ B, b - A @ c0, rcond=None)[0]
        c = c0 + B @ y
    phi = q
    if rotation_sigma is not None and np.max(angles) >= 1e-12:
        c, phi = _compliant_centre(p, u, c, q, position_sigma / rotation_sigma)
    # Each position against where the fitted rotation by φ_k puts the first one (Rodrigues).
    K = hat(u)
    sn, cs = np.sin(phi[1:])[:, None, None], np.cos(phi[1:])[:, None, None]
    R_fit = np.eye(3) + sn * K + (1.0 - cs) * (K @ K)
    predicted = c + R_fit @ (p[0] - c)
    return RevoluteFit(
        u=u,
        p=c,
        angle=float(q[-1]),
        span=float(np.max(np.abs(q))),
        rotation_residual=_rms(np.linalg.norm(off_axis, axis=1)),
        position_residual=_rms(np.linalg.norm(p[1:] - predicted, axis=1)),
        q=q,
        twist_residual=_rms(q - phi),
    )


def fit_prismatic(
    poses: Sequence[RigidTransform], u_prior: np.ndarray | None = None
) -> PrismaticFit:
    """Fit a prismatic direction to the positions of a body sliding along it (total least
    squares line). ``u_prior`` is the direction returned when nothing moved (default z)."""
    R, p = _split(poses)
    centred = p - p.mean(axis=0)
    if np.max(np.linalg.norm(p - p[0], axis=1)) < 1e-12:
        u = np.array([0.0, 0.0, 1.0]) if u_prior is None else np.asarray(u_prior, float)
        u = u / np.linalg.norm(u)
    else:
        u = np.linalg.svd(centred, full_matrices=False)[2][0]
    q = (p - p[0]) @ u
    u, q = _orient(u, q)
    off_line = centred - np.outer(centred @ u, u)
    turns = np.linalg.norm(_log_batch(R @ R[0].T), axis=1)
    return PrismaticFit(
        u=u,
        distance=float(q[-1]),
        span=float(np.max(np.abs(q))),
        position_residual=_rms(np.linalg.norm(off_line, axis=1)),
        rotation_residual=_rms(turns),
        q=q,
    )


def path_residual(
    joint: JointType, u: np.ndarray, p_axis: np.ndarray, poses: Sequence[RigidTransform]
) -> float:
    """RMS distance (m) of the body's positions from the path a given axis takes its first
    one along: the circle about the line (``u``, ``p_axis``) through it (revolute, whatever
    the angle each pose is at), or the line along ``u`` through it (prismatic). What a fitted
    axis's ``position_residual`` is for the fit, for an axis already planned on."""
    _, p = _split(poses)
    u = np.asarray(u, float) / np.linalg.norm(u)
    d = p - p[0]
    if joint == JointType.PRISMATIC:
        return _rms(np.linalg.norm(d - np.outer(d @ u, u), axis=1)[1:])
    r0 = p[0] - np.asarray(p_axis, float)
    centre = np.asarray(p_axis, float) + (r0 @ u) * u
    radius = np.linalg.norm(r0 - (r0 @ u) * u)
    rel = p - centre
    axial = rel @ u
    radial = np.linalg.norm(rel - np.outer(axial, u), axis=1)
    return _rms(np.hypot(axial, radial - radius)[1:])


def direction_angle(u_a: np.ndarray, u_b: np.ndarray) -> float:
    """The angle (rad, in [0, π]) between two directions, signs included."""
    u_a = np.asarray(u_a, float) / np.linalg.norm(u_a)
    u_b = np.asarray(u_b, float) / np.linalg.norm(u_b)
    return float(np.arccos(np.clip(u_a @ u_b, -1.0, 1.0)))


def line_distance(
    u_a: np.ndarray, p_a: np.ndarray, u_b: np.ndarray, p_b: np.ndarray, near: np.ndarray
) -> float:
    """How far line b is from line a where it matters: the distance (m) from the point of
    line a nearest ``near`` (e.g. the grasp) to line b. For parallel lines, their distance."""
    u_a = np.asarray(u_a, float) / np.linalg.norm(u_a)
    u_b = np.asarray(u_b, float) / np.linalg.norm(u_b)
    p_a, p_b, near = (np.asarray(x, float) for x in (p_a, p_b, near))
    foot = p_a + ((near - p_a) @ u_a) * u_a
    return float(np.linalg.norm(np.cross(foot - p_b, u_b)))
