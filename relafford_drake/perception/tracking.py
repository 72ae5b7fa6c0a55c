"""Model-based part tracking by ICP registration against the first observation's points.

The first frame's points of a part are its template (in world). Each new frame, the template
is registered onto the part's current points with Open3D's point-to-plane ICP, initialised at
the previous estimate, with a Tukey robust kernel. The template is the ICP *source*: every
template point looks for its nearest current point, so surfaces the template never saw (the
keyboard a laptop's lid reveals, the inside of a cabinet once its door opens) are simply
never matched, where registering the current points onto the template would let them pull
the fit (a revealed keyboard a few millimetres below the base's rim tilted the laptop's base
22°). Template points the camera no longer sees (the arm in front) find far or no
correspondences and the robust kernel drops them. The rigid motion T that carries the
template onto the current points moves the part's first pose: X_WP(t) = T · X_WP(0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform

from relafford_drake.graph import SharedWhenCopied
from relafford_drake.perception.pointcloud import to_open3d, voxel_downsample


@dataclass(frozen=True)
class Registration:
    """T_WtemplateWnow-style motion: ``T`` maps template points onto current points."""

    T: RigidTransform
    rmse: float
    fitness: float


class TemplateTracker(SharedWhenCopied):
    """ICP of a fixed template (downsampled) onto each frame's current points.

    Holds only numpy arrays (the template points), so it can live in a Drake context's
    abstract state and be copied with it.
    """

    def __init__(
        self,
        template_W: np.ndarray,
        voxel: float = 0.008,
        max_distance: float = 0.03,
        robust_scale: float = 0.01,
        coarse_factor: float = 3.0,
        max_points: int = 2000,
    ):
        # A large part (a cabinet's body) is downsampled more coarsely, to at most
        # ``max_points``: the ICP's cost grows with its points, its accuracy hardly at all.
        points = np.asarray(voxel_downsample(template_W, voxel))
        while len(points) > max_points:
            voxel *= 1.25
            points = np.asarray(voxel_downsample(template_W, voxel))
        self._voxel = voxel
        self._max_distance = max_distance
        self._robust_scale = robust_scale
        self._coarse_factor = coarse_factor
        self._points = points.copy()

    @property
    def voxel(self) -> float:
        """The voxel (m) the template and each frame's points are downsampled to."""
        return self._voxel

    @property
    def points(self) -> np.ndarray:
        """The template (downsampled), in world, at the first frame's pose."""
        return self._points

    @property
    def centre(self) -> np.ndarray:
        """The template's centroid, in world, at the first frame's pose."""
        return self._points.mean(axis=0)

    def register(self, current_W: np.ndarray, T_init: RigidTransform) -> Registration:
        """The motion T (template → now) that best explains ``current_W``, from ``T_init``.

        Coarse to fine: a first pass with a wide correspondence radius (``coarse_factor`` ×)
        captures fast motions (an object knocked several centimetres between frames), the
        second, tight and robust, refines.
        """
        import open3d as o3d

        reg = o3d.pipelines.registration
        source = to_open3d(self._points)
        target = to_open3d(voxel_downsample(current_W, self._voxel))
        target.estimate_normals(
            o3d.geometry.KDTreeSearchParamHybrid(radius=3 * self._voxel, max_nn=30)
        )
        transform = T_init.GetAsMatrix4()  # maps the template onto the current points
        result = None
        for scale in (self._coarse_factor, 1.0):
            result = reg.registration_icp(
                source,
                target,
                self._max_distance * scale,
                transform,
                reg.TransformationEstimationPointToPlane(
                    reg.TukeyLoss(k=self._robust_scale * scale)
                ),
                reg.ICPConvergenceCriteria(
                    relative_fitness=1e-7,
                    relative_rmse=1e-7,
                    max_iteration=40 if scale == 1.0 else 20,
                ),
            )
            transform = result.transformation
        return Registration(
            T=RigidTransform(np.asarray(result.transformation)),
            rmse=float(result.inlier_rmse),
            fitness=float(result.fitness),
        )


def plausible_step(
    T_prev: RigidTransform,
    T_new: RigidTransform,
    centre_W: np.ndarray,
    max_translation: float,
    max_rotation_deg: float,
) -> bool:
    """Whether the motion from ``T_prev`` to ``T_new`` (both template → now) moves the
    template's ``centre_W`` by at most ``max_translation`` (m) and turns it by at most
    ``max_rotation_deg``: a real part does not jump between two frames."""
    step = np.linalg.norm((T_new @ centre_W) - (T_prev @ centre_W))
    turn = (T_new.rotation() @ T_prev.rotation().inverse()).ToAngleAxis().angle()
    return bool(step <= max_translation and np.degrees(turn) <= max_rotation_deg)


def predicted_part_points(
    depth: np.ndarray,
    K: np.ndarray,
    X_WC: RigidTransform,
    template_W: np.ndarray,
    T: RigidTransform,
    margin: float = 0.04,
    exclude=None,
    voxel: float = 0.004,
) -> np.ndarray:
    """The frame's points (downsampled to ``voxel``) within ``margin`` of the template moved
    by ``T`` (its predicted place), for tracking without a per-frame segmentation, as
    model-based trackers do: the first frame's mask made the template, the prediction crops
    each later frame. Only the
    pixels inside the predicted template's image box are back-projected. ``exclude``
    (points → bool mask) drops points known not to be the part (the robot's own hand, from
    its forward kinematics)."""
    from scipy.spatial import cKDTree

    from relafford_drake.perception.pointcloud import depth_to_points

    depth = np.asarray(depth).reshape(depth.shape[0], depth.shape[1])
    if len(template_W) == 0:
        return np.zeros((0, 3))
    moved = np.asarray(template_W) @ T.rotation().matrix().T + T.translation()
    X_CW = X_WC.inverse()
    p_C = moved @ X_CW.rotation().matrix().T + X_CW.translation()
    p_C = p_C[p_C[:, 2] > 0.05]
    if len(p_C) == 0:
        return np.zeros((0, 3))
    u = K[0, 0] * p_C[:, 0] / p_C[:, 2] + K[0, 2]
    v = K[1, 1] * p_C[:, 1] / p_C[:, 2] + K[1, 2]
    pad = K[0, 0] * margin / p_C[:, 2].min() + 2
    h, w = depth.shape
    u0, u1 = int(max(0, u.min() - pad)), int(min(w, u.max() + pad + 1))
    v0, v1 = int(max(0, v.min() - pad)), int(min(h, v.max() + pad + 1))
    if u0 >= u1 or v0 >= v1:
        return np.zeros((0, 3))
    pts = voxel_downsample(depth_to_points(depth, K, X_WC, window=(v0, v1, u0, u1)), voxel)
    if exclude is not None and len(pts):
        pts = pts[~exclude(pts)]
    if len(pts) == 0:
        return pts
    d, _ = cKDTree(moved).query(pts, distance_upper_bound=margin)
    return pts[np.isfinite(d)]


def hand_exclusion(X_WE: RigidTransform, radius: float = 0.09, reach: float = 0.35):
    """Points → mask of those inside a capsule around the hand: from the end-effector frame's
    origin back along its approach axis (−z_E) by ``reach`` (the hand, the wrist and the
    forearm behind it), ``radius`` wide. The robot knows this from its own joint states."""
    a = X_WE.translation()
    axis = -X_WE.rotation().matrix()[:, 2]

    def inside(points: np.ndarray) -> np.ndarray:
        rel = points - a
        t = np.clip(rel @ axis, 0.0, reach)
        return np.linalg.norm(rel - t[:, None] * axis, axis=1) < radius

    return inside


def motion_evidence(
    depth: np.ndarray,
    K: np.ndarray,
    X_WC: RigidTransform,
    points_W: np.ndarray,
    T: RigidTransform,
    tolerance: float = 0.01,
    exclude=None,
) -> tuple[float, int]:
    """How well this depth frame supports the hypothesis that ``points_W`` (a part's points
    in an earlier frame) moved rigidly by ``T``: the fraction of the testable points it
    supports, and how many were testable. Segmentation by motion as a per-point test
    (DESIGN.md, probing): each moved point is projected into the frame; the frame supports
    it where it measures the point's depth (within ``tolerance``), contradicts it where it
    sees further (the place the point should occupy is free space); a point with something
    in front of it (the hand, another part), off the image, without a depth return or
    inside ``exclude`` (points → bool, e.g. the robot's hand from its forward kinematics)
    is unknown and not counted."""
    depth = np.asarray(depth).reshape(depth.shape[0], depth.shape[1])
    if len(points_W) == 0:
        return 0.0, 0
    moved = np.asarray(points_W) @ T.rotation().matrix().T + T.translation()
    if exclude is not None:
        moved = moved[~exclude(moved)]
    X_CW = X_WC.inverse()
    p_C = moved @ X_CW.rotation().matrix().T + X_CW.translation()
    p_C = p_C[p_C[:, 2] > 0.05]
    if len(p_C) == 0:
        return 0.0, 0
    u = np.round(K[0, 0] * p_C[:, 0] / p_C[:, 2] + K[0, 2]).astype(int)
    v = np.round(K[1, 1] * p_C[:, 1] / p_C[:, 2] + K[1, 2]).astype(int)
    h, w = depth.shape
    inside = (u >= 0) & (u < w) & (v >= 0) & (v < h)
    z = p_C[inside, 2]
    d = depth[v[inside], u[inside]]
    valid = np.isfinite(d) & (d > 0.0)
    z, d = z[valid], d[valid]
    agree = np.abs(d - z) <= tolerance
    free = d > z + tolerance
    n = int(agree.sum() + free.sum())
    return (float(agree.sum()) / n if n else 0.0), n


def held_part_follows(
    depth: np.ndarray,
    K: np.ndarray,
    X_WC: RigidTransform,
    points_W: np.ndarray,
    T_hand: RigidTransform,
    min_points: int = 30,
    stayed_above: float = 0.6,
    left_below: float = 0.3,
    tolerance: float = 0.01,
    exclude=None,
) -> bool | None:
    """Whether the part the robot believes it holds moved with its hand: ``points_W`` are
    the part's points when the cup sealed, ``T_hand`` the hand's motion since (X_WE(now) ·
    X_WE(seal)⁻¹, from the robot's own joints; the caller waits until it is large enough
    to tell the two places apart). The test is on where the part was, which the hand has
    left (where the hand took it, the hand itself hides most of it): False when the frame
    still sees the part there (more than ``stayed_above`` of its testable points: the cup
    holds something else, the body, another door, the table), True when it sees it gone
    (under ``left_below``) and, where the hand's place is testable, there rather than
    nowhere; None when the frame cannot tell (too few testable points, or in between)."""
    stayed, n_stayed = motion_evidence(
        depth, K, X_WC, points_W, RigidTransform(), tolerance, exclude
    )
    if n_stayed < min_points:
        return None
    if stayed > stayed_above:
        return False
    if stayed >= left_below:
        return None
    moved, n_moved = motion_evidence(depth, K, X_WC, points_W, T_hand, tolerance, exclude)
    if n_moved >= min_points and moved < stayed:
        return None  # gone from its place, but not where the hand is either
    return True
