"""Poses of the rigid tasks' objects from their masked points: cubes, a goal sphere, a goal disc.

Model-based registration of known shapes, with their symmetries handled:

- A cube of known half-size h seen from above: its top face is the highest slab of its points;
  the face's minimum-area rectangle (OpenCV) gives the centre and the yaw, and the centre lies
  h below the face. A cube's yaw is only defined modulo 90°, so it is returned in [−45°, 45°).
  Where the top face is hidden (under the fingers) all points' footprint is used instead.
  That first guess is then refined by fitting the known box to every visible point (its
  centre and yaw; the cube stands level), a robust least-squares fit of the points' distances
  to the box's surface: a depth camera's noise (millimetres, per pixel) then averages out over
  all the faces seen, where the slab's highest points alone sit above the face by the noise.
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
# The refinement's robust loss scale (m): about a depth camera's per-pixel noise at a metre.
FIT_SCALE = 0.003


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


def estimate_cube(
    points_W: np.ndarray, half_size: float, min_points: int = 30, refine: bool = True
) -> CubeEstimate:
    """The pose of a cube of ``half_size`` resting face-down, from its visible points (N, 3):
    the top face's rectangle, then (``refine``) the fit of the box to all of them.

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
    if refine:
        centre, yaw = refine_cube(P, half_size, centre, yaw)
    return CubeEstimate(RigidTransform(RollPitchYaw(0.0, 0.0, yaw), centre), (w, h), len(P))


def box_distance(P: np.ndarray, half_size: float, centre: np.ndarray, yaw: float) -> np.ndarray:
    """Signed distance (m, negative inside) of the points ``P`` (N, 3) to the surface of a level
    cube of ``half_size`` at ``centre`` turned by ``yaw`` about z."""
    c, s = math.cos(yaw), math.sin(yaw)
    d = np.asarray(P, float) - centre
    q = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]])
    e = np.abs(q) - half_size
    outside = np.linalg.norm(np.maximum(e, 0.0), axis=1)
    return outside + np.minimum(e.max(axis=1), 0.0)


def refine_cube(
    points_W: np.ndarray, half_size: float, centre: np.ndarray, yaw: float
) -> tuple[np.ndarray, float]:
    """The level cube's (centre, yaw in [−45°, 45°)) that best fits ``points_W`` to its
    surface, from the guess (``centre``, ``yaw``): a soft-L1 least-squares fit of the points'
    signed distances to the box, so that stray points (a pixel of the table mixed in at the
    silhouette) count little. The guess is kept when the fit does not lower the cost."""
    from scipy.optimize import least_squares

    P = np.asarray(points_W, float).reshape(-1, 3)
    x0 = np.r_[np.asarray(centre, float), yaw]

    def cost(x):  # least_squares' soft-L1 cost
        z = (box_distance(P, half_size, x[:3], x[3]) / FIT_SCALE) ** 2
        return float(np.sum(np.sqrt(1.0 + z) - 1.0)) * FIT_SCALE**2

    fit = least_squares(
        lambda x: box_distance(P, half_size, x[:3], x[3]),
        x0,
        loss="soft_l1",
        f_scale=FIT_SCALE,
        x_scale=[0.01, 0.01, 0.01, 0.1],
    )
    if not fit.success or cost(fit.x) > cost(x0):
        return np.asarray(centre, float), wrap_quarter(yaw)
    return fit.x[:3], wrap_quarter(float(fit.x[3]))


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
