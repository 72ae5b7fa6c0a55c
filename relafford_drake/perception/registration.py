"""Part models and their registration: the paper's model-free (and model-based) 6D poses.

A part's *model* is a surface point cloud with normals in its own frame M:

- **model-free** (:func:`fuse_views`): the part's masked depth from one or more RGB-D
  reference views (the static camera's first frame, wrist views from the pre-grasp), fused in
  an Open3D TSDF voxel-block grid and read back as the zero level set's points and normals.
  Fusing views averages the depth noise and fills what one view does not see. Its frame M is
  the pose perception first gave the part (``X_WM``), so a registration's answer is the part's
  motion since then;
- **model-based** (:func:`mesh_model`): points sampled on a known mesh (a user's
  PartNet-Mobility link, a CAD part), in the mesh's frame, so a registration's answer is the
  part's absolute pose.

:func:`register_model` finds the pose X_WM that puts the model on a frame's part points:

1. a global estimate when there is no initial guess (or the guess fails): FPFH features and
   RANSAC on them (Open3D, seeded), and the model's principal axes aligned with the points'
   in all 24 ways (FPFH sees little on a flat face), each centred on the side of the model
   that faces the camera, pulled in by a coarse ICP and ranked; the best are also tried
   turned by the model's near-symmetries;
2. then point-to-plane ICP, coarse to fine with a Tukey robust kernel. A mesh is the target
   of the frame's points (every observed point must lie on its surface, while surfaces the
   camera does not see cost nothing); a fused, partial model is the source (surfaces the
   frame shows and the model never saw pull nothing). With the frame's depth, a both-ways
   pass also pulls the model's predicted-visible points onto the frame's;
3. the result: pose, fitness (the share of the frame's points within the inlier distance of
   the model), inlier RMSE, free-space violation (the model surface that would stand in
   front of what the camera measured) and a failure flag with its reason (too few points,
   fitness, RMSE or violation out of bounds). A failed registration never hands a pose on as
   good.

:func:`model_symmetries` lists the rotations that map a model onto itself (a bar's 180° turns,
a cylinder's), so pose errors can be scored modulo what no sensor can tell apart.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from relafford_drake.errors import PerceptionError
from relafford_drake.perception.pointcloud import to_open3d, voxel_downsample


@dataclass(frozen=True)
class MaskedView:
    """One reference view of a part: metric depth (H×W, m; 0 or non-finite where unknown),
    the part's mask in it, the intrinsics K and the camera's pose X_WC."""

    depth: np.ndarray
    mask: np.ndarray
    K: np.ndarray
    X_WC: RigidTransform


@dataclass(frozen=True)
class PartModel:
    """A part's surface: ``points`` and unit ``normals`` (N×3) in the model frame M;
    ``source`` says how it was made (``tsdf``, ``mesh``), ``views`` from how many views."""

    points: np.ndarray
    normals: np.ndarray
    source: str
    views: int = 1

    def in_world(self, X_WM: RigidTransform) -> np.ndarray:
        return self.points @ X_WM.rotation().matrix().T + X_WM.translation()


@dataclass(frozen=True)
class PoseEstimate:
    """X_WM of a model on a frame, with the registration's quality: ``fitness`` (share of the
    frame's points within the inlier distance of the model), ``rmse`` (m, of those inliers),
    ``ok`` and, when not ok, ``failure`` (why). ``method``: ``icp`` (from the initial guess)
    or ``global`` (FPFH/RANSAC or principal axes, then ICP); ``violation``: the share of the
    model's camera-facing points in front of what the camera saw (0 without a view)."""

    X_WM: RigidTransform
    fitness: float
    rmse: float
    ok: bool
    failure: str | None
    method: str
    violation: float = 0.0


def fuse_views(
    views: Sequence[MaskedView],
    X_WM: RigidTransform,
    voxel: float = 0.004,
    trunc_voxels: float = 4.0,
    depth_max: float = 3.0,
    min_points: int = 30,
) -> PartModel:
    """The part's model-free model: its masked depth in each of ``views`` fused in a TSDF
    (``voxel`` m, truncation ``trunc_voxels`` voxels), its surface points and normals
    expressed in M (``X_WM``: where perception put the part). Raises ``PerceptionError`` when
    the views hold fewer than ``min_points`` surface points of the part."""
    import open3d as o3d

    if not views:
        raise PerceptionError("no reference views to build a part model from")
    core = o3d.core
    device = core.Device("CPU:0")
    grid = o3d.t.geometry.VoxelBlockGrid(
        attr_names=("tsdf", "weight", "color"),
        attr_dtypes=(core.float32, core.float32, core.float32),
        attr_channels=((1), (1), (3)),
        voxel_size=voxel,
        block_resolution=8,
        block_count=40000,
        device=device,
    )
    integrated = 0
    for view in views:
        depth = np.asarray(view.depth, np.float32).reshape(view.mask.shape)
        keep = np.asarray(view.mask, bool) & np.isfinite(depth) & (depth < depth_max)
        depth = np.ascontiguousarray(np.where(keep, depth, 0.0).astype(np.float32))
        if not (depth > 0).any():
            continue
        d = o3d.t.geometry.Image(core.Tensor(depth))
        # The grid's colour channel is unused (depth-only fusion); Open3D's point extraction
        # needs one.
        c = o3d.t.geometry.Image(core.Tensor(np.zeros(depth.shape + (3,), np.float32)))
        K = core.Tensor(np.asarray(view.K, np.float64))
        extrinsic = core.Tensor(view.X_WC.inverse().GetAsMatrix4())
        try:
            blocks = grid.compute_unique_block_coordinates(
                d, K, extrinsic, 1.0, depth_max, trunc_voxel_multiplier=trunc_voxels
            )
            grid.integrate(blocks, d, c, K, K, extrinsic, 1.0, depth_max, trunc_voxels)
        except RuntimeError:  # Open3D: the view's few pixels touch no voxel block
            continue
        integrated += 1
    if not integrated:
        raise PerceptionError("the reference views hold no depth of the part")
    cloud = grid.extract_point_cloud(weight_threshold=0.5)
    points_W = cloud.point.positions.numpy().astype(float)
    if len(points_W) < min_points:
        raise PerceptionError(
            f"the reference views hold {len(points_W)} surface points of the part; need "
            f"{min_points}"
        )
    normals_W = cloud.point.normals.numpy().astype(float)
    normals_W /= np.maximum(np.linalg.norm(normals_W, axis=1, keepdims=True), 1e-12)
    X_MW = X_WM.inverse()
    R_MW = X_MW.rotation().matrix()
    return PartModel(
        points=points_W @ R_MW.T + X_MW.translation(),
        normals=normals_W @ R_MW.T,
        source="tsdf",
        views=integrated,
    )


def mesh_model(
    vertices: np.ndarray,
    faces: np.ndarray,
    spacing: float = 0.003,
    seed: int = 0,
    max_points: int = 200_000,
):
    """The part's model-based model: points sampled on its mesh (area-weighted, seeded, about
    ``spacing`` apart, at least 1,000) with their faces' normals, in the mesh's frame."""
    import trimesh

    mesh = trimesh.Trimesh(np.asarray(vertices, float), np.asarray(faces, int), process=True)
    if mesh.area <= 0:
        raise PerceptionError("the part's mesh has no area")
    n = int(np.clip(mesh.area / spacing**2, 1000, max_points))
    points, face = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return PartModel(
        points=np.asarray(points, float),
        normals=np.asarray(mesh.face_normals[face], float),
        source="mesh",
    )


def _principal_frame(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    R = vt.T.copy()
    if np.linalg.det(R) < 0:
        R[:, 2] *= -1
    return centre, R


def _axis_rotations() -> tuple[np.ndarray, ...]:
    """The 24 proper rotations that permute and flip three axes."""
    out = []
    for perm in ((0, 1, 2), (1, 2, 0), (2, 0, 1), (1, 0, 2), (0, 2, 1), (2, 1, 0)):
        for signs in np.ndindex(2, 2, 2):
            P = np.zeros((3, 3))
            for i, (j, s) in enumerate(zip(perm, signs, strict=True)):
                P[i, j] = -1.0 if s else 1.0
            if np.linalg.det(P) > 0:
                out.append(P)
    return tuple(out)


# The 24 rotations that map a box's axes onto each other (identity first).
AXIS_ROTATIONS = _axis_rotations()


def least_turn_deg(R_a: np.ndarray, R_b: np.ndarray, rotations: Sequence[np.ndarray]) -> float:
    """The angle (deg) of the turn from ``R_a`` to ``R_b``, the least over ``R_b`` composed
    with each of ``rotations`` (a part's symmetries, or a box's axis relabellings; none: the
    plain angle)."""
    R = np.asarray(R_a).T @ np.asarray(R_b)
    best = 180.0
    for G in list(rotations) or [np.eye(3)]:
        c = (np.trace(R @ G) - 1.0) / 2.0
        best = min(best, float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))))
    return best


def _pca_candidates(model_points: np.ndarray, scene: np.ndarray) -> list[np.ndarray]:
    """Scene → model transforms that align the two point sets' principal axes, in each of
    the 24 ways (a part seen from one side need not spread most along the model's longest
    axis)."""
    c_m, R_m = _principal_frame(model_points)
    c_s, R_s = _principal_frame(scene)
    out = []
    for F in AXIS_ROTATIONS:
        R = R_m @ F @ R_s.T  # scene axes onto model axes
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = c_m - R @ c_s
        out.append(T)
    return out


def _visible_centred(
    T: np.ndarray, points_M: np.ndarray, normals_M: np.ndarray, scene: np.ndarray, view
) -> np.ndarray:
    """Scene → model transform ``T`` with its translation reset so that the centroid of the
    model points facing the camera (with ``view``; all of them without) meets the scene
    points' centroid: a single view sees one side of a part, whose centroid is not the
    model's."""
    T = T.copy()
    c_s = scene.mean(axis=0)
    for _ in range(2):
        X_WM = np.linalg.inv(T)
        pts = points_M
        if view is not None:
            cam = view.X_WC.translation()
            p_W = points_M @ X_WM[:3, :3].T + X_WM[:3, 3]
            n_W = normals_M @ X_WM[:3, :3].T
            facing = np.einsum("ij,ij->i", n_W, cam - p_W) > 0
            if facing.sum() >= 10:
                pts = points_M[facing]
        c_m = pts.mean(axis=0)  # in M: it must land on c_s
        T[:3, 3] = c_m - T[:3, :3] @ c_s
    return T


def _fpfh(cloud, voxel: float):
    import open3d as o3d

    return o3d.pipelines.registration.compute_fpfh_feature(
        cloud, o3d.geometry.KDTreeSearchParamHybrid(radius=5 * voxel, max_nn=100)
    )


def register_model(
    model: PartModel,
    points_W: np.ndarray,
    X_init: RigidTransform | None = None,
    voxel: float = 0.005,
    max_distance: float = 0.02,
    inlier_distance: float | None = None,
    min_fitness: float = 0.6,
    max_rmse: float = 0.006,
    min_points: int = 30,
    seed: int = 0,
    view: MaskedView | None = None,
    max_violation: float = 0.05,
    free_space_margin: float = 0.015,
    symmetries: Sequence[np.ndarray] = (),
) -> PoseEstimate:
    """X_WM that puts ``model`` on ``points_W`` (a frame's points of the part), by ICP from
    ``X_init``, or by a global estimate and ICP when ``X_init`` is None or its ICP fails.
    The estimate is ``ok`` when the fitness within ``inlier_distance`` (default: 2 voxels) is
    at least ``min_fitness`` and the inliers' RMSE at most ``max_rmse``. With ``view`` (the
    frame's depth and camera; its mask unused) it must also respect free space: at most
    ``max_violation`` of the model's camera-facing points may lie more than
    ``free_space_margin`` in front of the depth the camera measured there (the camera would
    have seen them), which tells a part from its mirror image when both fit the points; the
    global stage ranks its candidates by fitness less that violation. ``symmetries`` (from
    :func:`model_symmetries`) are near-symmetries of the model: the global stage also tries
    its best candidates turned by each, since a part seen from one side often fits both
    ways, and free space tells them apart."""
    import open3d as o3d

    reg = o3d.pipelines.registration
    inlier = 2 * voxel if inlier_distance is None else inlier_distance
    scene_pts = voxel_downsample(np.asarray(points_W, float), voxel)
    if len(scene_pts) < min_points:
        return PoseEstimate(
            X_init or RigidTransform(),
            0.0,
            0.0,
            False,
            f"{len(scene_pts)} points of the part in the frame; need {min_points}",
            "none",
        )
    target = to_open3d(model.points)
    target.normals = o3d.utility.Vector3dVector(model.normals)
    target = target.voxel_down_sample(voxel)
    source = to_open3d(scene_pts)

    partial = model.source != "mesh"
    scene_cloud = None

    def scene_with_normals():
        nonlocal scene_cloud
        if scene_cloud is None:
            scene_cloud = to_open3d(scene_pts)
            scene_cloud.estimate_normals(
                o3d.geometry.KDTreeSearchParamHybrid(radius=3 * voxel, max_nn=30)
            )
        return scene_cloud

    def icp(T0: np.ndarray) -> tuple[np.ndarray, float, float, float]:
        """Coarse to fine ICP from ``T0`` (frame → model): a wide radius pulls a rough (global,
        or a knocked part's) guess in, the tight, robust pass refines. A complete model (a
        mesh) is the target of the frame's points. A partial one (fused views) is the source:
        its points look for the frame's, so surfaces the frame shows and the model never saw
        (a side a knock turned into view) find nothing to pull, while model points the camera
        no longer sees find far or no partners and the robust kernel drops them."""
        if partial:
            src, tgt, T = target, scene_with_normals(), np.linalg.inv(T0)
        else:
            src, tgt, T = source, target, T0
        for distance, kernel in ((2.0 * max_distance, 3.0 * voxel), (0.5 * max_distance, voxel)):
            T = reg.registration_icp(
                src,
                tgt,
                distance,
                T,
                reg.TransformationEstimationPointToPlane(reg.TukeyLoss(k=kernel)),
                reg.ICPConvergenceCriteria(
                    relative_fitness=1e-7, relative_rmse=1e-7, max_iteration=30
                ),
            ).transformation
        T = np.linalg.inv(np.asarray(T)) if partial else np.asarray(T)
        score = reg.evaluate_registration(source, target, inlier, T)
        return T, float(score.fitness), float(score.inlier_rmse), violation(T)

    model_pts = np.asarray(target.points)
    model_normals = np.asarray(target.normals)

    def both_ways(T: np.ndarray, rounds: int = 3) -> np.ndarray:
        """Alternate the frame → model ICP with one of the model's predicted-visible points
        onto the frame's: a partial view leaves a part free to slide along what it shows,
        and the model surface it slides out where the camera saw nothing pulls it back."""
        scene_cloud = scene_with_normals()
        for _ in range(rounds):
            X_WM = np.linalg.inv(T)
            seen = visible_points(model_pts, model_normals, X_WM, view, free_space_margin)
            if len(seen) < min_points:
                break
            D = reg.registration_icp(
                to_open3d(seen),
                scene_cloud,
                max_distance,
                np.eye(4),
                reg.TransformationEstimationPointToPlane(reg.TukeyLoss(k=voxel)),
                reg.ICPConvergenceCriteria(max_iteration=20),
            ).transformation
            T = np.asarray(icp_fine(np.linalg.inv(np.asarray(D) @ X_WM)))
        return T

    def icp_fine(T0: np.ndarray) -> np.ndarray:
        return reg.registration_icp(
            source,
            target,
            0.5 * max_distance,
            T0,
            reg.TransformationEstimationPointToPlane(reg.TukeyLoss(k=voxel)),
            reg.ICPConvergenceCriteria(max_iteration=20),
        ).transformation

    def violation(T: np.ndarray, margin: float = free_space_margin) -> float:
        if view is None:
            return 0.0
        return free_space_violation(model_pts, model_normals, np.linalg.inv(T), view, margin)

    def good(fit: float, rmse: float, viol: float = 0.0) -> bool:
        return fit >= min_fitness and rmse <= max_rmse and viol <= max_violation

    best = None
    method = "icp"
    if X_init is not None:
        best = icp(X_init.inverse().GetAsMatrix4())
    if best is None or not good(*best[1:]):
        method = "global"
        # The global stage works at a coarser voxel for a large part (FPFH's support grows
        # with it), about 40 across the model; each candidate is pulled in by a coarse ICP,
        # ranked by fitness less free-space violation, and the best two refined.
        extent = float(np.linalg.norm(np.ptp(model.points, axis=0)))
        coarse = max(voxel, extent / 40.0)
        source_g = to_open3d(voxel_downsample(scene_pts, coarse))
        target_g = target.voxel_down_sample(coarse)
        g_pts, g_normals = np.asarray(target_g.points), np.asarray(target_g.normals)
        candidates = [
            _visible_centred(T, g_pts, g_normals, np.asarray(source_g.points), view)
            for T in _pca_candidates(g_pts, np.asarray(source_g.points))
        ]
        if len(source_g.points) >= 50:
            search = o3d.geometry.KDTreeSearchParamHybrid(radius=3 * coarse, max_nn=30)
            source_g.estimate_normals(search)
            o3d.utility.random.seed(seed)
            ransac = reg.registration_ransac_based_on_feature_matching(
                source_g,
                target_g,
                _fpfh(source_g, coarse),
                _fpfh(target_g, coarse),
                False,
                1.5 * coarse,
                reg.TransformationEstimationPointToPoint(False),
                3,
                [
                    reg.CorrespondenceCheckerBasedOnEdgeLength(0.9),
                    reg.CorrespondenceCheckerBasedOnDistance(1.5 * coarse),
                ],
                reg.RANSACConvergenceCriteria(100000, 0.999),
            )
            candidates.append(np.asarray(ransac.transformation))

        def coarse_icp(T0: np.ndarray) -> tuple[float, np.ndarray]:
            T = reg.registration_icp(
                source_g,
                target_g,
                4.0 * coarse,
                T0,
                reg.TransformationEstimationPointToPlane(reg.TukeyLoss(k=2.0 * coarse)),
                reg.ICPConvergenceCriteria(max_iteration=30),
            ).transformation
            T = np.asarray(T)
            fit = reg.evaluate_registration(source_g, target_g, 2.0 * coarse, T).fitness
            # A coarse pose is a few centimetres off: free space is judged as coarsely.
            return float(fit) - violation(T, max(free_space_margin, 3.0 * coarse)), T

        ranked = sorted((coarse_icp(T0) for T0 in candidates), key=lambda r: -r[0])
        c = model.points.mean(axis=0)
        turned = []
        for _, T in ranked[:2]:
            for G in list(symmetries)[1:]:
                S = np.eye(4)  # the turn G about the model's centroid, in M
                S[:3, :3] = G
                S[:3, 3] = c - G @ c
                turned.append(coarse_icp(S @ T))
        ranked = sorted(ranked + turned, key=lambda r: -r[0])
        for _, T0 in ranked[:2]:
            trial = icp(T0)
            if view is not None:
                trial = max(trial, icp(both_ways(trial[0])), key=lambda r: r[1] - r[3])
            if best is None or (trial[1] - trial[3], -trial[2]) > (best[1] - best[3], -best[2]):
                best = trial
    T, fit, rmse, viol = best
    X_WM = RigidTransform(np.linalg.inv(T))
    X_WM = RigidTransform(RotationMatrix(X_WM.rotation().ToQuaternion()), X_WM.translation())
    failure = None
    if not good(fit, rmse, viol):
        failure = (
            f"registration fitness {fit:.2f} (need {min_fitness:.2f}), RMSE "
            f"{1e3 * rmse:.1f} mm (at most {1e3 * max_rmse:.1f})"
        )
        if viol > max_violation:
            failure += f", {100 * viol:.0f} % of the model where the camera saw free space"
    return PoseEstimate(X_WM, fit, rmse, failure is None, failure, method, viol)


def _seen_depths(
    points_M: np.ndarray,
    normals_M: np.ndarray,
    X_WM: RigidTransform | np.ndarray,
    view: MaskedView,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The model's points at ``X_WM`` that face the camera and project into its image where
    it measured a depth: their world positions, their depths and the measured ones."""
    T = X_WM if isinstance(X_WM, np.ndarray) else X_WM.GetAsMatrix4()
    p_W = points_M @ T[:3, :3].T + T[:3, 3]
    T_CW = view.X_WC.inverse().GetAsMatrix4()
    p = p_W @ T_CW[:3, :3].T + T_CW[:3, 3]
    n = normals_M @ (T_CW[:3, :3] @ T[:3, :3]).T
    depth = np.asarray(view.depth, float).reshape(np.shape(view.depth)[:2])
    h, w = depth.shape
    keep = (np.einsum("ij,ij->i", n, -p) > 0) & (p[:, 2] > 0.05)
    u = np.full(len(p), -1)
    v = np.full(len(p), -1)
    u[keep] = np.round(view.K[0, 0] * p[keep, 0] / p[keep, 2] + view.K[0, 2]).astype(int)
    v[keep] = np.round(view.K[1, 1] * p[keep, 1] / p[keep, 2] + view.K[1, 2]).astype(int)
    keep &= (u >= 0) & (u < w) & (v >= 0) & (v < h)
    d = np.zeros(len(p))
    d[keep] = depth[v[keep], u[keep]]
    keep &= np.isfinite(d) & (d > 0)
    return p_W[keep], p[keep, 2], d[keep]


def visible_points(
    points_M: np.ndarray,
    normals_M: np.ndarray,
    X_WM: RigidTransform | np.ndarray,
    view: MaskedView,
    margin: float = 0.015,
) -> np.ndarray:
    """The model's points (in world, at ``X_WM``) the camera should see: facing it, in its
    image, and not behind what it measured there by more than ``margin``."""
    p_W, z, d = _seen_depths(points_M, normals_M, X_WM, view)
    return p_W[z <= d + margin]


def free_space_violation(
    points_M: np.ndarray,
    normals_M: np.ndarray,
    X_WM: RigidTransform | np.ndarray,
    view: MaskedView,
    margin: float = 0.015,
) -> float:
    """The share of the model's points that face the camera and project into its image with
    a measured depth, that lie more than ``margin`` in front of that depth: surface the camera
    would have seen, had the part been at ``X_WM``."""
    _, z, d = _seen_depths(points_M, normals_M, X_WM, view)
    return float(np.mean(z < d - margin)) if len(z) else 0.0


def model_symmetries(
    model: PartModel, tolerance: float | None = None, voxel: float = 0.005
) -> list[np.ndarray]:
    """Rotations G (3×3, in M, about the model's centroid) that map the model onto itself
    within ``tolerance`` (mean nearest-point distance; default 1.5 voxels): among the 24
    that permute its principal axes, the identity always first."""
    from scipy.spatial import cKDTree

    tol = 1.5 * voxel if tolerance is None else tolerance
    pts = voxel_downsample(model.points, voxel)
    centre, R = _principal_frame(pts)
    tree = cKDTree(pts)
    out = [np.eye(3)]
    for P in AXIS_ROTATIONS:
        if np.allclose(P, np.eye(3)):
            continue
        G = R @ P @ R.T
        moved = (pts - centre) @ G.T + centre
        if float(np.mean(tree.query(moved)[0])) <= tol:
            out.append(_refined(pts, G, centre, tol))
    return out


def _refined(pts: np.ndarray, G: np.ndarray, centre: np.ndarray, tol: float) -> np.ndarray:
    """``G`` refined by point-to-point ICP of the model onto itself: the principal axes of a
    sampled surface are off by a fraction of a degree, the symmetry itself is exact."""
    import open3d as o3d

    reg = o3d.pipelines.registration
    cloud = to_open3d(pts)
    T0 = np.eye(4)
    T0[:3, :3] = G
    T0[:3, 3] = centre - G @ centre
    T = reg.registration_icp(
        cloud, cloud, 3 * tol, T0, reg.TransformationEstimationPointToPoint()
    ).transformation
    return np.asarray(T)[:3, :3]


def pose_error(
    X_WM: RigidTransform,
    X_WM_true: RigidTransform,
    model: PartModel,
    symmetries: Sequence[np.ndarray] = (),
) -> tuple[float, float]:
    """Translation (m, of the model's centroid) and rotation (deg) error of an estimate, the
    rotation's the least over the model's ``symmetries`` (from :func:`model_symmetries`)."""
    c = model.points.mean(axis=0)
    dt = float(np.linalg.norm((X_WM @ c) - (X_WM_true @ c)))
    turn = least_turn_deg(X_WM_true.rotation().matrix(), X_WM.rotation().matrix(), symmetries)
    return dt, turn
