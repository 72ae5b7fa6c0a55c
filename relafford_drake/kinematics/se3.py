"""SE(3) exponential and logarithm for twists ξ = (ω, v), on Drake ``RigidTransform``s.

Conventions follow Lynch & Park, *Modern Robotics* §3.3: a twist is a 6-vector (ω, v); a screw
with unit axis u through point p and pitch h has ω = u and v = p × u + h u; exp(ξ̂ q) rotates
by q about the axis and moves points on it by h q along u.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of two 3-vectors: the same products as ``np.cross``, without its axis handling,
    which costs ~10 µs a call at the physics rate (the suction cup's wrench, every step)."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def hat(w: np.ndarray) -> np.ndarray:
    """The skew-symmetric matrix [w]× with [w]× x = w × x."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def vee(W: np.ndarray) -> np.ndarray:
    """Inverse of :func:`hat` (on the skew part of ``W``)."""
    return 0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]])


def so3_exp(w: np.ndarray) -> np.ndarray:
    """Rodrigues' formula: rotation matrix of rotation vector ``w``."""
    theta = float(np.linalg.norm(w))
    K = hat(w)
    if theta < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + np.sin(theta) / theta * K + (1 - np.cos(theta)) / theta**2 * K @ K


def so3_log(R: np.ndarray) -> np.ndarray:
    """Rotation vector of rotation matrix ``R`` (angle in [0, π])."""
    cos_theta = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    theta = float(np.arccos(cos_theta))
    if theta < 1e-9:
        return 0.5 * vee(R - R.T)
    if np.pi - theta < 1e-6:
        # Near π: axis from the symmetric part, sign fixed by the (tiny) skew part.
        B = (R + np.eye(3)) / 2.0
        axis = np.sqrt(np.clip(np.diag(B), 0.0, None))
        i = int(np.argmax(axis))
        axis = B[:, i] / np.sqrt(B[i, i])
        s = 0.5 * vee(R - R.T)
        if s @ axis < 0:
            axis = -axis
        return theta * axis / np.linalg.norm(axis)
    return theta / np.sin(theta) * 0.5 * vee(R - R.T)


def se3_exp(xi: np.ndarray) -> RigidTransform:
    """exp(ξ̂) for the twist ξ = (ω, v) (unit-less: multiply ξ by q first)."""
    w, v = np.asarray(xi[:3], float), np.asarray(xi[3:], float)
    theta = float(np.linalg.norm(w))
    R = so3_exp(w)
    if theta < 1e-12:
        return RigidTransform(RotationMatrix(R), v.copy())
    K = hat(w / theta)
    G = np.eye(3) * theta + (1 - np.cos(theta)) * K + (theta - np.sin(theta)) * K @ K
    return RigidTransform(RotationMatrix(R), G @ (v / theta))


def se3_log(X: RigidTransform) -> np.ndarray:
    """The twist ξ = (ω, v) with exp(ξ̂) = X (rotation angle in [0, π))."""
    R = X.rotation().matrix()
    p = X.translation()
    w = so3_log(R)
    theta = float(np.linalg.norm(w))
    if theta < 1e-12:
        return np.concatenate([w, p])
    K = hat(w / theta)
    G_inv = np.eye(3) / theta - 0.5 * K + (1.0 / theta - 0.5 / np.tan(theta / 2.0)) * K @ K
    return np.concatenate([w, theta * (G_inv @ p)])


def screw_twist(u: np.ndarray, p: np.ndarray, pitch: float = 0.0) -> np.ndarray:
    """Unit twist of a screw with axis direction ``u`` through ``p`` and pitch ``pitch``."""
    u = np.asarray(u, float) / np.linalg.norm(u)
    return np.concatenate([u, np.cross(np.asarray(p, float), u) + pitch * u])


def rotation_about(R_rel: np.ndarray, u: np.ndarray) -> float:
    """Signed angle of the rotation ``R_rel`` about unit axis ``u`` (exact for pure rotations)."""
    # For a rotation about u by q: vee(R - Rᵀ) / 2 = sin q · u and (tr R - 1) / 2 = cos q.
    s = 0.5 * vee(R_rel - R_rel.T) @ u
    c = (np.trace(R_rel) - 1.0) / 2.0
    return float(np.arctan2(s, c))
