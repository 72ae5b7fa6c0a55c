"""Poses of the rigid tasks' objects from their masked points: cubes, a goal sphere, a goal disc.

Model-based registration of known shapes, with their symmetries handled:

- A cube of known half-size h seen from above: its top face is the highest slab of its points;
  the face's minimum-area rectangle (OpenCV) gives the centre and the yaw, and the centre lies
  h below the face. A cube's yaw is only defined modulo 90°, so it is returned in [−45°, 45°).
  Where the top face is hidden (under the fingers) all points' footprint is used instead.
- A sphere of known radius: a least-squares fit of its centre to the visible cap.
- A disc of known radius lying on the table: a least-squares circle fit to its outline (the
  convex hull of its points), robust to the part of the rim a cube occludes.

Pure functions of world-frame points; the camera and the segmenter are the caller's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

from relafford_drake.errors import PerceptionError

# The highest slab of a cube's points taken as its top face (m).
TOP_SLAB = 0.006


@dataclass(frozen=True)
class CubeEstimate:
    """A perceived cube: pose (yaw in [−45°, 45°)), the footprint's side lengths and the
    number of points it came from."""

    X_WC: RigidTransform
    sides: tuple[float, float]
    points: int

    @property
    def yaw(self) -> float:
        return float(RollPitchYaw(self.X_WC.rotation()).yaw_angle())


def wrap_quarter(yaw: float) -> float:
    """``yaw`` modulo the cube's 90° symmetry, in [−π/4, π/4)."""
    return float((yaw + math.pi / 4) % (math.pi / 2) - math.pi / 4)


def estimate_cube(points_W: np.ndarray, half_size: float, min_points: int = 30) -> CubeEstimate:
    """The pose of a cube of ``half_size`` resting face-down, from its visible points (N, 3).

    Raises PerceptionError with fewer than ``min_points`` points."""
    import cv2

    P = np.asarray(points_W, float).reshape(-1, 3)
    if len(P) < min_points:
        raise PerceptionError(f"the cube shows {len(P)} points (fewer than {min_points})")
    z_top = float(np.percentile(P[:, 2], 98))
    top = P[P[:, 2] > z_top - TOP_SLAB]
    use = top if len(top) >= max(10, min_points // 3) else P
    (cx, cy), (w, h), angle = cv2.minAreaRect(use[:, :2].astype(np.float32))
    side = 2.0 * half_size
    if use is top and min(w, h) < 0.6 * side:
        # A sliver of the top face (hidden under the hand): the whole footprint is better.
        (cx, cy), (w, h), angle = cv2.minAreaRect(P[:, :2].astype(np.float32))
    yaw = wrap_quarter(math.radians(angle))
    centre = np.array([cx, cy, z_top - half_size])
    return CubeEstimate(RigidTransform(RollPitchYaw(0.0, 0.0, yaw), centre), (w, h), len(P))


def estimate_sphere(
    points_W: np.ndarray, radius: float, camera_W: np.ndarray, min_points: int = 10
) -> np.ndarray:
    """Centre of a sphere of ``radius`` from the points of its visible cap (seen from
    ``camera_W``); raises PerceptionError with too few points."""
    from scipy.optimize import least_squares

    P = np.asarray(points_W, float).reshape(-1, 3)
    if len(P) < min_points:
        raise PerceptionError(f"the goal marker shows {len(P)} points (fewer than {min_points})")
    c = P.mean(axis=0)
    ray = c - np.asarray(camera_W, float)
    c0 = c + 0.5 * radius * ray / max(np.linalg.norm(ray), 1e-9)
    fit = least_squares(lambda x: np.linalg.norm(P - x, axis=1) - radius, c0, loss="soft_l1")
    return fit.x


def estimate_disc(points_W: np.ndarray, radius: float, min_points: int = 30) -> np.ndarray:
    """Centre (x, y, z) of a flat disc of ``radius`` from its points, fitted to the outline so
    that a part hidden behind something shifts it little; raises PerceptionError with too few
    points."""
    import cv2
    from scipy.optimize import least_squares

    P = np.asarray(points_W, float).reshape(-1, 3)
    if len(P) < min_points:
        raise PerceptionError(f"the goal disc shows {len(P)} points (fewer than {min_points})")
    hull = cv2.convexHull(P[:, :2].astype(np.float32)).reshape(-1, 2).astype(float)
    c0 = P[:, :2].mean(axis=0)
    fit = least_squares(
        lambda c: np.linalg.norm(hull - c, axis=1) - radius, c0, loss="soft_l1", f_scale=0.005
    )
    return np.array([fit.x[0], fit.x[1], float(np.median(P[:, 2]))])
