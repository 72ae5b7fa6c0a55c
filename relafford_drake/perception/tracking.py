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
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.tree import BodyIndex
from scipy.spatial import cKDTree

from relafford_drake.graph import SharedWhenCopied
from relafford_drake.kinematics.se3 import so3_exp
from relafford_drake.perception.pointcloud import to_open3d, voxel_downsample


@dataclass(frozen=True)
class Registration:
    """T_WtemplateWnow-style motion: ``T`` maps template points onto current points."""

    T: RigidTransform
    rmse: float
    fitness: float
    # The fraction of the template that was fitted (the rest not ``expected`` in view).
    fitted: float = 1.0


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
        self._weak = weak_motions(points, 3 * voxel)

    @property
    def degenerate(self) -> bool:
        """Whether the template leaves some rigid motion free (``weak_motions``): a plane, a
        strip, a cylinder."""
        return bool(len(self._weak[2]))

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

    def _without_weak_turns(self, T_init: RigidTransform, T: RigidTransform) -> RigidTransform:
        """The step from ``T_init`` to ``T`` less the turn in its part along the template's
        weak motions (solution remapping, after Zhang, Kaess & Singh): a thin strip (a
        closed laptop's base, seen as its front edge) turned about its own length moves its
        points by no more than its thickness, and ICP rolled it 25-90 deg a frame on noise.
        A weak slide is still taken: the ends of a long strip fix it, a little."""
        centre, radius, weak = self._weak
        xi = self._step_twist(T_init, T)
        xi[:3] -= (weak.T @ (weak @ xi))[:3]
        R0 = T_init.rotation()
        R = RotationMatrix(so3_exp(R0 @ (xi[:3] / radius))) @ R0
        p_centre = (T_init @ centre) + R0 @ xi[3:]
        return RigidTransform(R, p_centre - R @ centre)

    def _step_twist(self, T_init: RigidTransform, T: RigidTransform) -> np.ndarray:
        """The step from ``T_init`` to ``T`` as a twist (turn · radius, translation of the
        template's centre), in the template's frame at ``T_init``."""
        centre, radius, _ = self._weak
        R0 = T_init.rotation()
        w = (T.rotation() @ R0.inverse()).ToAngleAxis()
        omega = R0.inverse() @ (w.axis() * w.angle())
        v = R0.inverse() @ ((T @ centre) - (T_init @ centre))
        return np.concatenate([omega * radius, v])

    def _slides(self, T_init: RigidTransform, T: RigidTransform, still: float = 0.005) -> bool:
        """Whether the step from ``T_init`` to ``T`` is a slide along what the template does
        not constrain (degeneracy, after Zhang, Kaess & Singh, "On degeneracy of
        optimization-based state estimation problems", ICRA 2016): more than ``still`` (m;
        a turn counts as the arc it sweeps at the template's radius) along its weak motions
        while less than that along the others. A box's top face alone fixes no horizontal
        direction, nor a turn about up, and on a noisy frame point-to-plane ICP slid a
        microwave's track 3 cm that way while the arm approached. Such a step is not taken
        (the part stays); a real knock moves the part along what its surfaces fix too. A
        knock purely along a weak motion is missed."""
        weak = self._weak[2]
        xi = self._step_twist(T_init, T)
        along = weak.T @ (weak @ xi)
        return bool(np.linalg.norm(along) > still and np.linalg.norm(xi - along) < still)

    def register(
        self, current_W: np.ndarray, T_init: RigidTransform, expected=None
    ) -> Registration:
        """The motion T (template → now) that best explains ``current_W``, from ``T_init``.

        Coarse to fine: a first pass with a wide correspondence radius (``coarse_factor`` ×)
        captures fast motions (an object knocked several centimetres between frames), the
        second, tight and robust, refines. ``expected`` (points → bool mask), where given,
        says which template points, moved by ``T_init``, the frame can show at all: the others
        (under the robot's hand, whose points the frame's were cleared of) are left out of
        the fit, where they would match the edge of the hole the hand left and drag the
        pose towards it.
        """
        import open3d as o3d

        reg = o3d.pipelines.registration
        points = self._points
        fitted = 1.0
        if expected is not None:
            moved = points @ T_init.rotation().matrix().T + T_init.translation()
            keep = np.asarray(expected(moved), bool)
            fitted = float(keep.mean())
            if keep.sum() >= 10:
                points = points[keep]
        source = to_open3d(points)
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
        T = RigidTransform(np.asarray(result.transformation))
        if len(self._weak[2]):
            T = T_init if self._slides(T_init, T) else self._without_weak_turns(T_init, T)
        return Registration(
            T=T, rmse=float(result.inlier_rmse), fitness=float(result.fitness), fitted=fitted
        )


def weak_motions(points: np.ndarray, radius: float, ratio: float = 0.02):
    """The rigid motions that point-to-plane ICP of ``points`` does not constrain: with the
    surface normals n_i (from ``radius`` neighbourhoods) and the points about their centroid
    c, the eigenvectors of the information matrix Σ J_iᵀ J_i, J_i = [(p_i − c) × n_i / r,
    n_i] (r the points' RMS radius, so that a turn counts as the arc it sweeps), whose
    eigenvalue is under ``ratio`` of the largest. Returns (c, r, rows (k, 6): twists
    (turn · r, translation) in the points' frame). A plane leaves three (two slides, the
    turn about its normal), a box corner none."""
    import open3d as o3d

    points = np.asarray(points, float)
    if len(points) < 10:
        return np.zeros(3), 1.0, np.zeros((0, 6))
    cloud = to_open3d(points)
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=30))
    n = np.asarray(cloud.normals)
    c = points.mean(axis=0)
    r = float(np.sqrt(np.mean(np.sum((points - c) ** 2, axis=1)))) or 1.0
    J = np.hstack([np.cross(points - c, n) / r, n])
    w, V = np.linalg.eigh(J.T @ J / len(J))
    return c, r, V[:, w < ratio * w.max()].T.copy()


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
    (docs/architecture.md, Tracking): each moved point is projected into the frame; the
    frame supports it where it measures the point's depth (within ``tolerance``), contradicts
    it where it sees further (the place the point should occupy is free space); a point with
    something in front of it (the hand, another part), off the image, without a depth return or
    inside ``exclude`` (points → bool, e.g. the robot's hand from its forward kinematics)
    is unknown and not counted."""
    depth = np.asarray(depth).reshape(depth.shape[0], depth.shape[1])
    if len(points_W) == 0:
        return 0.0, 0
    moved = np.asarray(points_W) @ T.rotation().matrix().T + T.translation()
    if exclude is not None:
        moved = moved[~exclude(moved)]
    u, v, z, inside = _pixels(moved, K, X_WC, depth.shape)
    z = z[inside]
    d = depth[v[inside], u[inside]]
    valid = np.isfinite(d) & (d > 0.0)
    z, d = z[valid], d[valid]
    agree = np.abs(d - z) <= tolerance
    free = d > z + tolerance
    n = int(agree.sum() + free.sum())
    return (float(agree.sum()) / n if n else 0.0), n


def _pixels(points_W: np.ndarray, K: np.ndarray, X_WC: RigidTransform, shape):
    """Pixel (u, v) and camera depth z of each point, and whether it lands on the image."""
    X_CW = X_WC.inverse()
    p_C = points_W @ X_CW.rotation().matrix().T + X_CW.translation()
    z = p_C[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.round(K[0, 0] * p_C[:, 0] / z + K[0, 2])
        v = np.round(K[1, 1] * p_C[:, 1] / z + K[1, 2])
    h, w = shape
    ok = (z > 0.05) & (u >= 0) & (u < w) & (v >= 0) & (v < h)
    u = np.where(ok, u, 0).astype(int)
    v = np.where(ok, v, 0).astype(int)
    return u, v, z, ok


def seen_points(u, v, d, K: np.ndarray, X_WC: RigidTransform) -> np.ndarray:
    """The world points the camera measured at pixels (``u``, ``v``) with depths ``d``."""
    ray = np.column_stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones(len(u))])
    return (ray * np.asarray(d)[:, None]) @ X_WC.rotation().matrix().T + X_WC.translation()


def hidden_by(depth: np.ndarray, K: np.ndarray, X_WC: RigidTransform, on_robot, tolerance=0.015):
    """Points → mask of those the robot keeps the camera from seeing: on the robot itself
    (``on_robot``: points → bool, from its joints), or behind a nearer surface on its pixel
    that is on the robot (the arm between the camera and the part). A point behind any other
    nearer surface still counts as seen: that surface may be the part itself, moved towards
    the camera."""
    depth = np.asarray(depth).reshape(depth.shape[0], depth.shape[1])

    def hidden(points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, float)
        out = np.asarray(on_robot(points), bool).copy()
        u, v, z, ok = _pixels(points, K, X_WC, depth.shape)
        d = depth[v, u]
        front = np.flatnonzero(ok & np.isfinite(d) & (d > 0.0) & (d < z - tolerance))
        if len(front):
            out[front] |= np.asarray(on_robot(seen_points(u[front], v[front], d[front], K, X_WC)))
        return out

    return hidden


def hidden_in_place(
    depth: np.ndarray,
    K: np.ndarray,
    X_WC: RigidTransform,
    template_W: np.ndarray,
    T: RigidTransform,
    occluders=None,
    tolerance: float = 0.015,
    min_points: int = 30,
    gone_above: float = 0.25,
) -> bool:
    """Whether a part the tracker cannot register is hidden where it was predicted to be,
    rather than gone from there. Each template point moved by ``T`` is seen at its predicted
    depth (there), behind a surface that ``occluders`` (points → bool mask: the robot from its
    joints, the tracked other part) explains (hidden: the arm over it, a lid swung up in front
    of its body), or not (gone: free space where the part should be, or an unexplained surface
    nearer the camera, which is what the part itself looks like when it moved towards it).
    True when at most ``gone_above`` of the points that the frame can judge are gone, and at
    least ``min_points`` can be judged. The template holds the surface the first frame saw,
    so each point was in view at its place then. Without ``occluders`` every nearer surface
    counts as hiding it."""
    depth = np.asarray(depth).reshape(depth.shape[0], depth.shape[1])
    pts = np.asarray(template_W, float)
    if len(pts) == 0:
        return False
    moved = pts @ T.rotation().matrix().T + T.translation()
    u, v, z, ok = _pixels(moved, K, X_WC, depth.shape)
    d = depth[v, u]
    judged = ok & np.isfinite(d) & (d > 0.0)
    if judged.sum() < min_points:
        return False
    gone = judged & (d > z + tolerance)
    front = judged & (d < z - tolerance)
    if occluders is not None and front.any():
        idx = np.flatnonzero(front)
        gone[idx[~occluders(seen_points(u[idx], v[idx], d[idx], K, X_WC))]] = True
    return float(gone.sum()) <= gone_above * float(judged.sum())


def held_part_follows(
    depth: np.ndarray,
    K: np.ndarray,
    X_WC: RigidTransform,
    points_W: np.ndarray,
    T_hand: RigidTransform,
    min_points: int = 30,
    stayed_above: float = 0.8,
    left_below: float = 0.3,
    tolerance: float = 0.01,
    exclude=None,
) -> bool | None:
    """Whether the part the robot believes it holds moved with its hand: ``points_W`` are
    the part's points when the cup sealed, ``T_hand`` the hand's motion since (X_WE(now) ·
    X_WE(seal)⁻¹, from the robot's own joints; the caller waits until it is large enough).

    The test is on where the part was, which the hand has left (where the hand took it, the
    hand itself hides most of it), at the points where the two hypotheses predict different
    things: a point whose moved place projects to the same pixel at nearly the same depth,
    or whose pixel the moved part would cover at the measured depth, says nothing (a handle
    pulled along the camera's line of sight stays in the same pixels). At a telling point the
    frame sees the part's surface (it stayed), further (free space) or nearer: a surface
    in front, the robot's (then unknown) or the scene's (a door swung over where its handle
    was: not the part either). False when it sees the part there at more than
    ``stayed_above`` of the telling points (the cup holds something else: the body, another
    door, the table), True under ``left_below``; None when it cannot tell (too few telling
    points, or in between). Points inside ``exclude`` (the robot, from its joints) are not
    counted."""
    depth = np.asarray(depth).reshape(depth.shape[0], depth.shape[1])
    pts = np.asarray(points_W, float)
    moved = pts @ T_hand.rotation().matrix().T + T_hand.translation()
    keep = np.ones(len(pts), bool)
    if exclude is not None and len(pts):
        keep = ~exclude(pts)
    pts, moved = pts[keep], moved[keep]
    if len(pts) < min_points:
        return None
    us, vs, zs, oks = _pixels(pts, K, X_WC, depth.shape)
    um, vm, zm, _ = _pixels(moved, K, X_WC, depth.shape)
    d = depth[vs, us]
    # A point is explained by the moved part when the surface its pixel shows now lies on
    # the moved part (within ``tolerance``, in 3D): the points are a subsample of the part's
    # pixels (a voxel grid), and a part slid along its own plane (a sash) still covers most
    # of its old pixels, which a per-pixel image of the moved points, full of gaps between
    # its samples, would take for "stayed".
    seen = np.isfinite(d) & (d > 0.0)
    explained = np.zeros(len(pts), bool)
    if seen.any() and len(moved):
        idx = np.flatnonzero(seen & oks)
        gap, _ = cKDTree(moved).query(
            seen_points(us[idx], vs[idx], d[idx], K, X_WC), distance_upper_bound=tolerance
        )
        explained[idx] = np.isfinite(gap)
    telling = (
        oks
        & seen
        & ~((np.abs(us - um) + np.abs(vs - vm) <= 2) & (np.abs(zs - zm) < 2 * tolerance))
        & ~explained
    )
    agree = telling & (np.abs(d - zs) <= tolerance)
    free = telling & (d > zs + tolerance)
    # Something nearer the camera than where the part was: the robot (unknown), or a moved
    # surface of the scene, which shows the part is not seen there either.
    front = telling & (d < zs - tolerance)
    if exclude is not None and front.any():
        idx = np.flatnonzero(front)
        front[idx[exclude(seen_points(us[idx], vs[idx], d[idx], K, X_WC))]] = False
    n = int(agree.sum() + free.sum() + front.sum())
    if n < min_points:
        return None
    stayed = float(agree.sum()) / n
    if stayed > stayed_above:
        return False
    if stayed < left_below:
        return True
    return None


def link_origins(robot, robot_context, q: np.ndarray) -> np.ndarray:
    """The world origins (k, 3) of the arm's bodies, base to hand (the world body excluded,
    in index order), at joint positions ``q``: the forward kinematics of the controller's own
    model (``robot``, a plant of the arm alone; ``robot_context`` its context, set to ``q``),
    for :func:`arm_exclusion`."""
    robot.SetPositions(robot_context, q)
    return np.array(
        [
            robot.get_body(BodyIndex(i)).body_frame().CalcPoseInWorld(robot_context).translation()
            for i in range(1, robot.num_bodies())
        ]
    )


def arm_exclusion(link_origins_W: np.ndarray, hand, radius: float = 0.08):
    """Points → mask of those on the robot itself: within ``radius`` of the segments joining
    its links' origins in the world (``link_origins_W``, (k, 3), base to hand, from its
    forward kinematics), or inside the ``hand`` mask (``hand_exclusion``). A robot self-filter
    from what the robot knows of its own configuration: the tracker must not take the
    approaching arm for the object (it dragged a microwave's track 3 cm in one approach)."""
    a, b = np.asarray(link_origins_W[:-1]), np.asarray(link_origins_W[1:])

    def inside(points: np.ndarray) -> np.ndarray:
        out = hand(points)
        for p0, p1 in zip(a, b, strict=True):
            d = p1 - p0
            length2 = float(d @ d)
            if length2 < 1e-12:
                continue
            t = np.clip((points - p0) @ d / length2, 0.0, 1.0)
            out |= np.linalg.norm(points - p0 - t[:, None] * d, axis=1) < radius
        return out

    return inside
