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
   (the four proper sign choices, which a box-like part needs since FPFH sees little on a
   flat face);
2. then point-to-plane ICP, coarse to fine with a Tukey robust kernel. The frame's points are
   the ICP source and the model, with its normals, the target: every observed point must lie
   on the model's surface, while model surfaces the camera does not see (a part's back) cost
   nothing;
3. the result: pose, fitness (the share of the frame's points within the inlier distance of
   the model), inlier RMSE and a failure flag with its reason (too few points, fitness or
   RMSE out of bounds). A failed registration never hands a pose on as good.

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
    or ``global`` (FPFH/RANSAC or principal axes, then ICP)."""

    X_WM: RigidTransform
    fitness: float
    rmse: float
    ok: bool
    failure: str | None
    method: str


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
    for view in views:
        depth = np.asarray(view.depth, np.float32).reshape(view.mask.shape)
        depth = np.where(np.asarray(view.mask, bool) & np.isfinite(depth), depth, 0.0)
        depth = np.ascontiguousarray(depth.astype(np.float32))
        if not (depth > 0).any():
            continue
        d = o3d.t.geometry.Image(core.Tensor(depth))
        # The grid's colour channel is unused (depth-only fusion); Open3D's point extraction
        # needs one.
        c = o3d.t.geometry.Image(core.Tensor(np.zeros(depth.shape + (3,), np.float32)))
        K = core.Tensor(np.asarray(view.K, np.float64))
        extrinsic = core.Tensor(view.X_WC.inverse().GetAsMatrix4())
        blocks = grid.compute_unique_block_coordinates(
            d, K, extrinsic, 1.0, depth_max, trunc_voxel_multiplier=trunc_voxels
        )
        grid.integrate(blocks, d, c, K, K, extrinsic, 1.0, depth_max, trunc_voxels)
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
        views=len(views),
    )


def mesh_model(vertices: np.ndarray, faces: np.ndarray, n: int = 4000, seed: int = 0):
    """The part's model-based model: ``n`` points sampled on its mesh (area-weighted, seeded)
    with their faces' normals, in the mesh's frame."""
    import trimesh

    mesh = trimesh.Trimesh(np.asarray(vertices, float), np.asarray(faces, int), process=True)
    if mesh.area <= 0:
        raise PerceptionError("the part's mesh has no area")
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


_FLIPS = [np.diag(s) for s in ((1, 1, 1), (-1, -1, 1), (-1, 1, -1), (1, -1, -1))]


def _pca_candidates(model_points: np.ndarray, scene: np.ndarray) -> list[np.ndarray]:
    """Scene → model transforms that align the two point sets' principal axes."""
    c_m, R_m = _principal_frame(model_points)
    c_s, R_s = _principal_frame(scene)
    out = []
    for F in _FLIPS:
        R = R_m @ F @ R_s.T  # scene axes onto model axes
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = c_m - R @ c_s
        out.append(T)
    return out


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
) -> PoseEstimate:
    """X_WM that puts ``model`` on ``points_W`` (a frame's points of the part), by ICP from
    ``X_init``, or by a global estimate and ICP when ``X_init`` is None or its ICP fails.
    The estimate is ``ok`` when the fitness within ``inlier_distance`` (default: 2 voxels) is
    at least ``min_fitness`` and the inliers' RMSE at most ``max_rmse``."""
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

    def icp(T0: np.ndarray) -> tuple[np.ndarray, float, float]:
        T = T0
        # Coarse to fine: a wide radius pulls a rough (global, or a knocked part's) guess in,
        # the tight, robust pass refines.
        for distance, kernel in ((2.0 * max_distance, 3.0 * voxel), (0.5 * max_distance, voxel)):
            result = reg.registration_icp(
                source,
                target,
                distance,
                T,
                reg.TransformationEstimationPointToPlane(reg.TukeyLoss(k=kernel)),
                reg.ICPConvergenceCriteria(
                    relative_fitness=1e-7, relative_rmse=1e-7, max_iteration=30
                ),
            )
            T = result.transformation
        score = reg.evaluate_registration(source, target, inlier, T)
        return np.asarray(T), float(score.fitness), float(score.inlier_rmse)

    def good(fit: float, rmse: float) -> bool:
        return fit >= min_fitness and rmse <= max_rmse

    best = None
    method = "icp"
    if X_init is not None:
        best = icp(X_init.inverse().GetAsMatrix4())
    if best is None or not good(best[1], best[2]):
        method = "global"
        candidates = _pca_candidates(np.asarray(target.points), scene_pts)
        if len(scene_pts) >= 50:
            source.estimate_normals(
                o3d.geometry.KDTreeSearchParamHybrid(radius=3 * voxel, max_nn=30)
            )
            o3d.utility.random.seed(seed)
            ransac = reg.registration_ransac_based_on_feature_matching(
                source,
                target,
                _fpfh(source, voxel),
                _fpfh(target, voxel),
                False,
                1.5 * voxel,
                reg.TransformationEstimationPointToPoint(False),
                3,
                [
                    reg.CorrespondenceCheckerBasedOnEdgeLength(0.9),
                    reg.CorrespondenceCheckerBasedOnDistance(1.5 * voxel),
                ],
                reg.RANSACConvergenceCriteria(20000, 0.999),
            )
            candidates.append(np.asarray(ransac.transformation))
        for T0 in candidates:
            trial = icp(T0)
            if best is None or (trial[1], -trial[2]) > (best[1], -best[2]):
                best = trial
    T, fit, rmse = best
    X_WM = RigidTransform(np.linalg.inv(T))
    X_WM = RigidTransform(RotationMatrix(X_WM.rotation().ToQuaternion()), X_WM.translation())
    failure = None
    if not good(fit, rmse):
        failure = (
            f"registration fitness {fit:.2f} (need {min_fitness:.2f}), RMSE "
            f"{1e3 * rmse:.1f} mm (at most {1e3 * max_rmse:.1f})"
        )
    return PoseEstimate(X_WM, fit, rmse, failure is None, failure, method)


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
    for perm in ((0, 1, 2), (1, 2, 0), (2, 0, 1), (1, 0, 2), (0, 2, 1), (2, 1, 0)):
        for signs in np.ndindex(2, 2, 2):
            P = np.zeros((3, 3))
            for i, (j, s) in enumerate(zip(perm, signs, strict=True)):
                P[i, j] = -1.0 if s else 1.0
            if np.linalg.det(P) < 0 or np.allclose(P, np.eye(3)):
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
    R_est = X_WM.rotation().matrix()
    R_true = X_WM_true.rotation().matrix()
    best = 180.0
    for G in list(symmetries) or [np.eye(3)]:
        R = R_true.T @ R_est @ G
        cos = (np.trace(R) - 1.0) / 2.0
        best = min(best, float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))))
    return dt, best
