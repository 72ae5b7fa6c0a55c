"""The surface an object stands on, estimated from depth alone (no ground truth).

Why: the anchor's gravity-aligned box needs a bottom. The camera sees an object's top and front
but rarely its underside, and objects do not all stand on the table: ovens, dishwashers and
microwaves stand on counter blocks 15–40 cm high. A box stretched down to the table (z = 0)
puts the bottom edge of the anchor's front face, which is the hinge of a drop-down door
(``far_edge_of_front`` with a horizontal handle), as far below the true hinge as the counter is
high. The visible support around the object gives the bottom instead.

How: back-project the whole depth image, keep the points that are not the object's parts
(their masks grown by a few pixels) and whose surface faces up (the depth image's own normals:
a counter's front face seen head-on must not vote for a tilted plane through it on a noisy
frame), within ``margin`` of the anchor's footprint (its minimum-area rectangle) and no higher
than ``above_tolerance`` over the anchor's bottom nearby (the lowest of its nearest points in
xy, plus the rise of a support sloping by ``max_tilt_deg`` to them), and fit planes to them by
RANSAC (Fischler & Bolles, "Random sample consensus", CACM 24(6), 1981), sampling only near-
horizontal hypotheses (normal within ``max_tilt_deg`` of +z) and refitting each winner by
least squares on a wider band (``refit_band``) within its inliers' footprint. Planes are
peeled off one after another (sequential RANSAC); of those with at least ``min_inliers``
inliers the highest is the one the object stands on (the table beyond a counter's edge is
lower). The RANSAC is numpy with a fixed seed, so the result is deterministic.

When no such plane is found (the support is out of view or occluded), the estimate is None and
the caller falls back; see ``relational.build_relational_graph``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from scipy.spatial import cKDTree

from relafford_drake.errors import PerceptionError
from relafford_drake.perception.parts import min_area_rectangle
from relafford_drake.perception.pointcloud import depth_to_points, normals, organised_points

_UP = np.array([0.0, 0.0, 1.0])
# How many of the anchor's points nearest a candidate (in xy) give the anchor's bottom there.
BOTTOM_NEIGHBOURS = 10


@dataclass(frozen=True)
class SupportParams:
    """Settings of the support-plane fit (metres, degrees)."""

    # How far beyond the anchor's footprint the support is looked for.
    margin: float = 0.10
    # Candidate points may lie at most this far above the anchor's lowest point (its feet touch
    # the support, so the support is at or below them).
    above_tolerance: float = 0.01
    # The largest angle between a support plane's normal and +z.
    max_tilt_deg: float = 15.0
    # A plane tilted less than this is taken as level (boxes keep the gravity prior).
    level_below_deg: float = 1.0
    # RANSAC inlier distance.
    inlier_threshold: float = 0.004
    # Half-width of the band the winning plane is refitted on (least squares).
    refit_band: float = 0.012
    # Candidate pixels face up within this angle (their normals from the depth image).
    candidate_normal_deg: float = 45.0
    # The parts' masks are grown by this many pixels before their pixels are left out.
    exclude_grow_px: int = 8
    # RANSAC hypotheses per plane.
    iterations: int = 256
    # At most this many candidate points are used (a fixed-seed random subset beyond it).
    max_points: int = 6000
    # A plane needs this many inliers (of the at most ``max_points`` used) to count.
    min_inliers: int = 150
    # At most this many planes are peeled off.
    max_planes: int = 3
    seed: int = 0


@dataclass(frozen=True)
class SupportPlane:
    """A plane ``normal_W · p + offset = 0`` (``normal_W`` unit, pointing up) in world."""

    normal_W: np.ndarray
    offset: float
    # The plane's height under the anchor's footprint centre (m).
    height: float
    # Angle between ``normal_W`` and +z (degrees).
    tilt_deg: float
    # Inliers of the refitted plane, and candidate points that were searched.
    inliers: int
    candidates: int

    def height_at(self, xy) -> float:
        """The plane's z at world ``xy``."""
        return _plane_z(self.normal_W, self.offset, xy)


def _plane_z(n: np.ndarray, d: float, xy) -> float:
    return float(-(d + n[0] * xy[0] + n[1] * xy[1]) / n[2])


def support_candidates(
    scene_points_W: np.ndarray, anchor_points_W: np.ndarray, params: SupportParams
) -> np.ndarray:
    """The scene points that could be the anchor's support: within ``params.margin`` of its
    footprint rectangle (in xy) and not above its bottom nearby: the lowest of the
    ``BOTTOM_NEIGHBOURS`` anchor points nearest in xy, plus the tolerance and the rise of a
    support tilted by ``params.max_tilt_deg`` over the distance to them."""
    if len(anchor_points_W) < 3 or len(scene_points_W) == 0:
        return np.zeros((0, 3))
    centre, extents, yaw = min_area_rectangle(anchor_points_W[:, :2])
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, s], [-s, c]])  # world → rectangle axes
    local = (scene_points_W[:, :2] - centre) @ R.T
    near = np.all(np.abs(local) <= extents / 2.0 + params.margin, axis=1)
    # Not above the anchor's bottom where it is: the lowest of the anchor points nearest in
    # xy, plus what a support tilted by max_tilt_deg rises over the distance to them (on a
    # sloping counter the far side of the footprint is higher than the lowest point).
    slope = np.tan(np.radians(params.max_tilt_deg))
    span = float(np.linalg.norm(extents)) / 2.0 + params.margin
    pts = scene_points_W[near]
    pts = pts[pts[:, 2] <= anchor_points_W[:, 2].min() + params.above_tolerance + 2 * span * slope]
    if len(pts) == 0:
        return pts
    k = min(BOTTOM_NEIGHBOURS, len(anchor_points_W))
    dist, idx = cKDTree(anchor_points_W[:, :2]).query(pts[:, :2], k=k)
    dist, idx = dist.reshape(len(pts), k), idx.reshape(len(pts), k)
    bottom = anchor_points_W[idx, 2].min(axis=1)
    low = pts[:, 2] <= bottom + params.above_tolerance + dist.min(axis=1) * slope
    return pts[low]


def _refit(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares plane (unit normal pointing up, offset) through ``points``."""
    centroid = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centroid, full_matrices=False)
    n = vt[2] if vt[2][2] >= 0.0 else -vt[2]
    return n, float(-(n @ centroid))


def ransac_horizontal_plane(
    points: np.ndarray, params: SupportParams, rng: np.random.Generator
) -> tuple[np.ndarray, float, np.ndarray] | None:
    """One near-horizontal plane by RANSAC (Fischler & Bolles 1981): (normal, offset, inlier
    mask), or None when no hypothesis within ``params.max_tilt_deg`` of level has
    ``params.min_inliers`` inliers."""
    n_pts = len(points)
    if n_pts < max(3, params.min_inliers):
        return None
    cos_tilt = np.cos(np.radians(params.max_tilt_deg))
    idx = rng.integers(0, n_pts, size=(params.iterations, 3))
    a, b, c = points[idx[:, 0]], points[idx[:, 1]], points[idx[:, 2]]
    normals = np.cross(b - a, c - a)
    norms = np.linalg.norm(normals, axis=1)
    ok = norms > 1e-9
    normals[ok] /= norms[ok, None]
    normals *= np.where(normals[:, 2] < 0.0, -1.0, 1.0)[:, None]
    ok &= normals[:, 2] >= cos_tilt
    if not ok.any():
        return None
    normals, a = normals[ok], a[ok]
    offsets = -np.einsum("ij,ij->i", normals, a)
    counts = (np.abs(points @ normals.T + offsets) <= params.inlier_threshold).sum(axis=0)
    best = int(np.argmax(counts))  # ties: the first hypothesis drawn, so deterministic
    if counts[best] < params.min_inliers:
        return None
    inliers = np.abs(points @ normals[best] + offsets[best]) <= params.inlier_threshold
    n, d = _refit(points[inliers])
    # Refit on a wider band, twice: with depth noise of a few millimetres the RANSAC band
    # keeps only the points that agree with the hypothesis' own tilt, and a fit on them
    # inherits it (1–5° on noisy frames); the wider band holds the whole noisy surface.
    # The band is kept to the inliers' own footprint: beyond it lie other surfaces (a counter's
    # edge, the table below) that a wide band would bridge into a tilted plane.
    lo, hi = points[inliers, :2].min(axis=0), points[inliers, :2].max(axis=0)
    within = np.all((points[:, :2] >= lo) & (points[:, :2] <= hi), axis=1)
    for _ in range(2):
        if n[2] < cos_tilt:
            return None
        band = within & (np.abs(points @ n + d) <= params.refit_band)
        if band.sum() < 3:
            break
        n, d = _refit(points[band])
    if n[2] < cos_tilt:
        return None
    inliers = np.abs(points @ n + d) <= params.inlier_threshold
    if inliers.sum() < params.min_inliers:
        return None
    return n, d, inliers


def estimate_support_plane(
    scene_points_W: np.ndarray,
    anchor_points_W: np.ndarray,
    params: SupportParams | None = None,
) -> SupportPlane | None:
    """The near-horizontal plane the anchor stands on, or None when none is seen.

    ``scene_points_W`` are the depth image's world points without the object's parts (its
    anchor and primary); ``anchor_points_W`` the anchor's. Of the planes found the highest
    under the footprint centre wins.
    """
    params = params or SupportParams()
    try:
        candidates = support_candidates(
            np.asarray(scene_points_W, float), np.asarray(anchor_points_W, float), params
        )
    except PerceptionError:  # a degenerate anchor footprint: nothing to search around
        return None
    rng = np.random.default_rng(params.seed)
    if len(candidates) > params.max_points:
        candidates = candidates[np.sort(rng.choice(len(candidates), params.max_points, False))]
    n_candidates = len(candidates)
    centre_xy, _, _ = min_area_rectangle(np.asarray(anchor_points_W, float)[:, :2])
    remaining = candidates
    best: SupportPlane | None = None
    for _ in range(params.max_planes):
        found = ransac_horizontal_plane(remaining, params, rng)
        if found is None:
            break
        n, d, inliers = found
        plane = SupportPlane(
            normal_W=n,
            offset=d,
            height=_plane_z(n, d, centre_xy),
            tilt_deg=float(np.degrees(np.arccos(np.clip(n @ _UP, -1.0, 1.0)))),
            inliers=int(inliers.sum()),
            candidates=n_candidates,
        )
        if best is None or plane.height > best.height:
            best = plane
        remaining = remaining[~inliers]
    return best


def facing_up(depth: np.ndarray, K: np.ndarray, X_WC: RigidTransform, params) -> np.ndarray:
    """Pixels whose surface faces up (normal within ``params.candidate_normal_deg`` of +z),
    from the depth image's own normals (5×5 median, differences over 4 px): a support's
    inliers cannot lie on a steep face, and a counter's front face, seen head-on, otherwise
    outnumbers its noisy top in a tilted hypothesis."""
    import cv2

    depth = np.asarray(depth, np.float32).reshape(depth.shape[0], depth.shape[1])
    valid = np.isfinite(depth) & (depth > 0)
    smooth = cv2.medianBlur(np.where(valid, depth, 0).astype(np.float32), 5)
    P = organised_points(np.where(valid & (smooth > 0), smooth, np.nan), K, X_WC)
    n = normals(P, X_WC.translation(), 4)
    up = np.nan_to_num(n[..., 2], nan=0.0)
    return up >= np.cos(np.radians(params.candidate_normal_deg))


def estimate_support_from_depth(
    depth: np.ndarray,
    K: np.ndarray,
    X_WC: RigidTransform,
    anchor_points_W: np.ndarray,
    exclude_mask: np.ndarray | None = None,
    params: SupportParams | None = None,
) -> SupportPlane | None:
    """:func:`estimate_support_plane` on the whole depth image, less ``exclude_mask`` (the
    object's part pixels)."""
    params = params or SupportParams()
    keep = None
    if exclude_mask is not None:
        # The parts' masks grown by a few pixels: a segmenter's masks stop short of a part's
        # edges, and the unmasked rim of an object's top would be a "support" on itself.
        import cv2

        k = 2 * params.exclude_grow_px + 1
        grown = cv2.dilate(np.asarray(exclude_mask, np.uint8), np.ones((k, k), np.uint8))
        keep = grown == 0
    flat = facing_up(depth, K, X_WC, params)
    keep = flat if keep is None else keep & flat
    scene = depth_to_points(depth, K, X_WC, keep)
    return estimate_support_plane(scene, anchor_points_W, params)
