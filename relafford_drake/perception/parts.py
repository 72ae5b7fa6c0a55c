"""f_geo: metric SE(3) poses and boxes of parts from their masked point clouds.

Objects stand on a surface, so boxes are aligned with its normal, "up": the footprint is the
minimum-area rectangle of the points projected on the plane normal to up (rotating calipers over
the 2-D convex hull), the height their extent along up. Up is gravity (+z) by default, a prior;
perception passes the support plane's normal instead when the plane it found under the object is
measurably tilted (an object on a wedge or a sloping counter). A part's long axis is the
principal direction of its points. The anchor frame A is its box frame with +x the outward normal
of the side face the primary sits on and +z up, so axes expressed in A survive the anchor's
motion.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from scipy.spatial import ConvexHull, QhullError

from relafford_drake.errors import PerceptionError
from relafford_drake.graph import OrientedBox, PartObservation


def min_area_rectangle(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Centre, extents (along the rectangle's axes) and yaw of the min-area enclosing rectangle."""
    if len(xy) < 3:
        raise PerceptionError("too few points for a footprint")
    try:
        hull = xy[ConvexHull(xy).vertices]
    except QhullError as e:
        raise PerceptionError(f"degenerate footprint: {e}") from e
    best = None
    for i in range(len(hull)):
        edge = hull[(i + 1) % len(hull)] - hull[i]
        yaw = np.arctan2(edge[1], edge[0])
        c, s = np.cos(yaw), np.sin(yaw)
        R = np.array([[c, s], [-s, c]])  # world → rectangle axes
        local = hull @ R.T
        lo, hi = local.min(axis=0), local.max(axis=0)
        area = float(np.prod(hi - lo))
        if best is None or area < best[0]:
            centre = R.T @ ((lo + hi) / 2.0)
            best = (area, centre, hi - lo, yaw)
    _, centre, extents, yaw = best
    return centre, extents, yaw


_UP = np.array([0.0, 0.0, 1.0])


def up_frame(up_W: np.ndarray | None) -> RotationMatrix:
    """R_WU: a frame whose z is ``up_W`` (None: +z), its x the world x projected off up."""
    if up_W is None:
        return RotationMatrix()
    z = np.asarray(up_W, float) / np.linalg.norm(up_W)
    x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    if np.linalg.norm(x) < 1e-6:
        x = np.array([0.0, 1.0, 0.0]) - z[1] * z
    x /= np.linalg.norm(x)
    return RotationMatrix(np.column_stack([x, np.cross(z, x), z]))


def support_aligned_box(
    points_W: np.ndarray,
    up_W: np.ndarray | None = None,
    floor: float | None = None,
    yaw_points_W: np.ndarray | None = None,
) -> OrientedBox:
    """The oriented box of ``points_W`` whose z is ``up_W`` (None: gravity, +z), turned about
    it to the minimum-area footprint (of ``yaw_points_W`` when given: a part seen only in
    slivers takes its turn from the whole object). ``floor`` (the support's height along up,
    i.e. ``up · p`` of its points) extends the box down to the surface it stands on (None:
    the box ends at the lowest point)."""
    R_WU = up_frame(up_W)
    p_U = points_W @ R_WU.matrix()
    if yaw_points_W is None:
        centre_xy, ext_xy, yaw = min_area_rectangle(p_U[:, :2])
    else:
        _, _, yaw = min_area_rectangle((yaw_points_W @ R_WU.matrix())[:, :2])
        c, s = np.cos(yaw), np.sin(yaw)
        local = p_U[:, :2] @ np.array([[c, -s], [s, c]])  # into the rectangle's axes
        lo, hi = local.min(axis=0), local.max(axis=0)
        ext_xy = hi - lo
        centre_xy = np.array([[c, -s], [s, c]]) @ ((lo + hi) / 2.0)
    z_lo = p_U[:, 2].min() if floor is None else min(floor, p_U[:, 2].min())
    z_hi = p_U[:, 2].max()
    R_WB = R_WU @ RotationMatrix.MakeZRotation(yaw)
    centre_W = R_WU @ np.array([centre_xy[0], centre_xy[1], (z_lo + z_hi) / 2.0])
    return OrientedBox(
        X_WB=RigidTransform(R_WB, centre_W), extents=np.array([ext_xy[0], ext_xy[1], z_hi - z_lo])
    )


def principal_axis(points_W: np.ndarray) -> np.ndarray:
    """Unit direction of largest spread; sign: up when steeper than 45°, else along the
    larger of its world x, y components (a deterministic, documented convention)."""
    centred = points_W - points_W.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    a = vt[0]
    k = 2 if abs(a[2]) >= np.sqrt(0.5) else int(np.argmax(np.abs(a[:2])))
    return a if a[k] >= 0 else -a


# A footprint no longer than this (m) has no turn of its own that noise cannot swing: an
# upright bar handle's 2 × 5 cm turned by 4–13° on noisy depth.
SMALL_FOOTPRINT = 0.06


# The fewest points a part is made from (fewer are noise, or a sliver of it).
MIN_PART_POINTS = 20


def observe_part(
    name: str,
    points_W: np.ndarray,
    min_points: int = MIN_PART_POINTS,
    up_W: np.ndarray | None = None,
    mounted_on_W: np.ndarray | None = None,
) -> PartObservation:
    """A part's pose (centroid, axes of its box about ``up_W``), box and long axis from its
    points. A part whose footprint is small (``SMALL_FOOTPRINT``: a bar handle standing
    upright, a knob) takes its turn about up from the footprint of ``mounted_on_W`` when given
    (the points of what it is mounted on), as a handle is set square to its door."""
    if len(points_W) < min_points:
        raise PerceptionError(
            f"part {name!r} not found in the image ({len(points_W)} points; need {min_points})"
        )
    box = support_aligned_box(points_W, up_W)
    if (
        mounted_on_W is not None
        and len(mounted_on_W) >= min_points
        and max(box.extents[:2]) <= SMALL_FOOTPRINT
    ):
        box = support_aligned_box(points_W, up_W, yaw_points_W=mounted_on_W)
    X_WB = RigidTransform(box.X_WB.rotation(), points_W.mean(axis=0))
    return PartObservation(
        name=name, X_WB=X_WB, box=box, points_W=points_W, long_axis_W=principal_axis(points_W)
    )


def anchor_frame_facing(anchor_box: OrientedBox, primary_centre_W: np.ndarray) -> OrientedBox:
    """Re-express the anchor box so +x is the outward normal of the side face nearest the
    primary (in half-extent units) and +z is the box's up (its z)."""
    R = anchor_box.X_WB.rotation().matrix()
    half = anchor_box.extents / 2.0
    c_B = anchor_box.X_WB.inverse() @ primary_centre_W
    scores = [c_B[0] / half[0], c_B[1] / half[1], -c_B[0] / half[0], -c_B[1] / half[1]]
    k = int(np.argmax(scores))
    x = [R[:, 0], R[:, 1], -R[:, 0], -R[:, 1]][k]
    z = R[:, 2]
    y = np.cross(z, x)
    extents = anchor_box.extents[[0, 1, 2]] if k in (0, 2) else anchor_box.extents[[1, 0, 2]]
    X_WA = RigidTransform(RotationMatrix(np.column_stack([x, y, z])), anchor_box.X_WB.translation())
    return OrientedBox(X_WB=X_WA, extents=extents.copy())


def observe_anchor(
    name: str,
    points_W: np.ndarray,
    primary: PartObservation,
    floor_z: float | None = 0.0,
    min_points: int = 100,
    up_W: np.ndarray | None = None,
    yaw_points_W: np.ndarray | None = None,
    hidden_W: np.ndarray | None = None,
) -> PartObservation:
    """The anchor part: box about ``up_W`` (None: gravity) down to ``floor_z`` (the surface it
    stands on, as its height along up; the table by default, its lowest point for None),
    turned to the footprint of ``yaw_points_W`` when given, framed to face the primary. The
    box also holds ``hidden_W``, where the anchor must be but is not seen (under a lid)."""
    if len(points_W) < min_points:
        raise PerceptionError(
            f"anchor part {name!r} not found in the image ({len(points_W)} points)"
        )
    box_points = points_W if hidden_W is None else np.vstack([points_W, hidden_W])
    box = anchor_frame_facing(
        support_aligned_box(box_points, up_W, floor_z, yaw_points_W), primary.X_WB.translation()
    )
    return PartObservation(
        name=name, X_WB=box.X_WB, box=box, points_W=points_W, long_axis_W=principal_axis(points_W)
    )


def grasp_pose(primary: PartObservation, approach_W: np.ndarray) -> RigidTransform:
    """Suction grasp on the primary's outermost surface along ``approach_W`` (outward normal).

    Frame G: z into the part (−approach), x along the part's long axis (sign as observed), at
    the centre of the points on the part's front-most surface.
    """
    n = np.asarray(approach_W, float)
    n /= np.linalg.norm(n)
    c = outer_surface_point(primary.points_W, n)
    z = -n
    x = primary.long_axis_W - (primary.long_axis_W @ z) * z
    if np.linalg.norm(x) < 1e-6:
        x = np.cross(z, [0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return RigidTransform(RotationMatrix(np.column_stack([x, y, z])), c)


def outer_surface_point(points: np.ndarray, n: np.ndarray) -> np.ndarray:
    """The centre of ``points``' outermost surface along the unit normal ``n``: the mean of
    those within 4 mm of their 95th-percentile height, moved onto that height."""
    h = points @ n
    front = np.percentile(h, 95.0)
    p = points[h >= front - 0.004].mean(axis=0)
    return p + (front - p @ n) * n


def lever_arm(p: np.ndarray, hinge_W: tuple[np.ndarray, np.ndarray]) -> np.ndarray | float:
    """The distance of a point (3,) or of points (N, 3) from the hinge line ``hinge_W``
    (a point on it and its direction, in W)."""
    a = np.asarray(hinge_W[0], float)
    u = np.asarray(hinge_W[1], float) / np.linalg.norm(hinge_W[1])
    r = np.asarray(p, float) - a
    radial = r - np.multiply.outer(r @ u, u)
    levers = np.linalg.norm(radial, axis=-1)
    return float(levers) if levers.ndim == 0 else levers


def free_edge_grasp(
    pts: np.ndarray, X_WG: RigidTransform, hinge_W: tuple[np.ndarray, np.ndarray]
) -> RigidTransform | None:
    """A grasp a fifth of the way in from the part's free edge (its points furthest from the
    hinge line ``hinge_W``), on the part's local outermost surface along
    the approach of ``X_WG`` and in line with ``X_WG`` along the hinge; None when too few
    points lie there. Unlike the face's own candidates it is not confined to the face's
    outermost slab, which on a lid raised at its back lies by the hinge."""
    n = -X_WG.rotation().matrix()[:, 2]
    a = np.asarray(hinge_W[0], float)
    u_axis = np.asarray(hinge_W[1], float) / np.linalg.norm(hinge_W[1])
    levers = lever_arm(pts, hinge_W)
    along, c_along = (pts - a) @ u_axis, (X_WG.translation() - a) @ u_axis
    line = np.abs(along - c_along) <= 0.03  # in line with the centre grasp along the hinge
    if line.sum() < 10:
        return None
    lo, hi = np.percentile(levers[line], 5.0), np.percentile(levers[line], 97.0)
    target = hi - 0.2 * (hi - lo)
    near = pts[line & (np.abs(levers - target) <= 0.015)]
    if len(near) < 5:
        return None
    return RigidTransform(X_WG.rotation(), outer_surface_point(near, n))


def grasp_alternatives(
    primary: PartObservation,
    X_WG: RigidTransform,
    hinge_W: tuple[np.ndarray, np.ndarray] | None = None,
    min_span: float = 0.04,
) -> tuple[RigidTransform, ...]:
    """Other grasps on the face ``X_WG`` is on: a fifth of the way in from each end of the
    face along G's x (the part's long axis) and along G's y, each at the local front-most
    surface, with G's orientation (none along a direction the face spans less than
    ``min_span`` of). With ``hinge_W`` (a point and the direction of a revolute axis), those
    further from it come first (more leverage; for a lid, the free edge rather than the
    middle, whose short arc turns the hand over its hinge), and the one nearest it is dropped."""
    R = X_WG.rotation().matrix()
    n = -R[:, 2]
    c = X_WG.translation()
    pts = primary.points_W
    height = pts @ n
    face = pts[height >= np.percentile(height, 95.0) - 0.004]
    out = []
    for d in (R[:, 0], R[:, 1]):
        u = (face - c) @ d
        lo, hi = np.percentile(u, 5.0), np.percentile(u, 95.0)
        if hi - lo < min_span:
            continue
        for target in (lo + 0.2 * (hi - lo), hi - 0.2 * (hi - lo)):
            near = pts[np.abs((pts - c) @ d - target) <= 0.01]
            near = near[np.linalg.norm(near - c - ((near - c) @ d)[:, None] * d, axis=1) <= 0.03]
            if len(near) < 5:
                continue
            out.append(RigidTransform(X_WG.rotation(), outer_surface_point(near, n)))
    if hinge_W is not None:
        free = free_edge_grasp(pts, X_WG, hinge_W)
        # Where the face's own candidates reach the free edge already (a flat door), it
        # adds nothing.
        if free is not None and all(
            np.linalg.norm(free.translation() - X.translation()) > 0.02 for X in out
        ):
            out.append(free)
    if hinge_W is not None and out:
        out.sort(key=lambda X: lever_arm(X.translation(), hinge_W), reverse=True)
        if len(out) > 2:
            out = out[:-1]
    return tuple(out)


# A suction cup seals where its lip meets the surface all round: a grasp is sealable when the
# part's points fill the disc under the lip (SEAL_RADIUS) within SEAL_BAND of the grasp's
# plane, in at least SEAL_SECTORS_MIN of SEAL_SECTORS sectors around its centre, and at its
# centre (within SEAL_CENTRE).
SEAL_RADIUS = 0.015
SEAL_BAND = 0.005
SEAL_CENTRE = 0.006
SEAL_SECTORS = 8
SEAL_SECTORS_MIN = 6


def seal_cover(points_W: np.ndarray, X_WG: RigidTransform) -> float:
    """The fraction (0..1) of the cup's footprint at ``X_WG`` that the part's seen points
    fill: the share of SEAL_SECTORS sectors of the lip's disc with a point within SEAL_BAND
    of the grasp's plane; 0 when the centre has none (a hole, a knob's gap, a slot)."""
    X_GW = X_WG.inverse()
    q = np.asarray(points_W, float) @ X_GW.rotation().matrix().T + X_GW.translation()
    r = np.hypot(q[:, 0], q[:, 1])
    on = (np.abs(q[:, 2]) <= SEAL_BAND) & (r <= SEAL_RADIUS)
    if not np.any(on & (r <= SEAL_CENTRE)):
        return 0.0
    ring = on & (r > SEAL_CENTRE)
    sectors = np.floor(
        (np.arctan2(q[ring, 1], q[ring, 0]) + np.pi) / (2 * np.pi) * SEAL_SECTORS
    ).astype(int)
    return len(np.unique(np.clip(sectors, 0, SEAL_SECTORS - 1))) / SEAL_SECTORS


def sealable_first(points_W: np.ndarray, grasps: tuple) -> tuple:
    """``grasps`` with those whose footprint the points fill (:func:`seal_cover`, at least
    SEAL_SECTORS_MIN sectors) first, each group in its given order: a cup placed over a
    hole or across a slot does not seal, however good the pose's lever."""
    full = SEAL_SECTORS_MIN / SEAL_SECTORS
    good = [X for X in grasps if seal_cover(points_W, X) >= full]
    return (*good, *(X for X in grasps if not any(X is g for g in good)))
