"""Depth images to world-frame point clouds."""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform


def depth_to_points(
    depth: np.ndarray,
    K: np.ndarray,
    X_WC: RigidTransform,
    mask: np.ndarray | None = None,
    window: tuple[int, int, int, int] | None = None,
) -> np.ndarray:
    """Back-project the (masked) pixels of a metric depth image into world points (N, 3).

    Pixels with non-finite or non-positive depth (nothing hit, out of range) are dropped.
    ``window`` = (v0, v1, u0, u1) back-projects only the pixels in rows v0:v1 and columns
    u0:u1 (``mask``, if given, is the whole image's), in the same order as the whole image's
    pixels would be. Drake's camera frame: +x right, +y down, +z along the optical axis.
    """
    depth = np.asarray(depth).reshape(depth.shape[0], depth.shape[1])
    v0, u0 = 0, 0
    if window is not None:
        v0, v1, u0, u1 = window
        depth = depth[v0:v1, u0:u1]
        mask = None if mask is None else mask[v0:v1, u0:u1]
    if mask is None:
        depth = np.asarray(depth, float)
        v, u = np.nonzero(np.isfinite(depth) & (depth > 0.0))
        z = depth[v, u]
    else:
        # Only the masked pixels are converted and checked (a part is a few per cent of the
        # image); np.nonzero's row-major order is kept, so the points are the same.
        v, u = np.nonzero(mask)
        z = np.asarray(depth[v, u], float)
        keep = np.isfinite(z) & (z > 0.0)
        v, u, z = v[keep], u[keep], z[keep]
    x = (u + u0 - K[0, 2]) * z / K[0, 0]
    y = (v + v0 - K[1, 2]) * z / K[1, 1]
    p_C = np.column_stack([x, y, z])
    return p_C @ X_WC.rotation().matrix().T + X_WC.translation()


def to_open3d(points: np.ndarray):
    """An ``open3d.geometry.PointCloud`` of (N, 3) points."""
    import open3d as o3d

    cloud = o3d.geometry.PointCloud()
    cloud.points = o3d.utility.Vector3dVector(np.asarray(points, float))
    return cloud


def voxel_downsample(points: np.ndarray, voxel: float) -> np.ndarray:
    """Open3D voxel-grid downsampling (one averaged point per occupied voxel of ``voxel`` m)."""
    if len(points) == 0 or voxel <= 0:
        return points
    return np.asarray(to_open3d(points).voxel_down_sample(voxel).points)


def largest_cluster(points: np.ndarray, eps: float = 0.015, voxel: float = 0.005) -> np.ndarray:
    """The points of the largest Euclidean cluster (Open3D's DBSCAN, ``eps`` apart, on a
    ``voxel`` grid; each point goes with its voxel). A mask that spills over its part's edge
    brings pixels of the surface behind it, centimetres away in depth (a handle's mask grown
    by a few pixels takes in the door around it): those form clusters of their own."""
    import open3d as o3d

    points = np.asarray(points, float)
    if len(points) < 10:
        return points
    keys = np.floor(points / voxel).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    centres = np.zeros((len(first), 3))
    np.add.at(centres, inverse, points)
    centres /= np.bincount(inverse, minlength=len(first))[:, None]
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        labels = np.asarray(to_open3d(centres).cluster_dbscan(eps=eps, min_points=1))
    if labels.max() <= 0:
        return points
    counts = np.bincount(inverse, minlength=len(first))
    weight = np.bincount(labels[labels >= 0], weights=counts[labels >= 0])
    keep = labels[inverse] == int(np.argmax(weight))
    return points[keep]


def organised_points(depth: np.ndarray, K: np.ndarray, X_WC: RigidTransform) -> np.ndarray:
    """(H, W, 3) world points of every pixel (NaN where the depth is invalid)."""
    h, w = depth.shape
    d = np.where(np.isfinite(depth) & (depth > 0), depth, np.nan).astype(float)
    u, v = np.meshgrid(np.arange(w), np.arange(h))
    p_C = np.stack([(u - K[0, 2]) * d / K[0, 0], (v - K[1, 2]) * d / K[1, 1], d], axis=-1)
    return p_C @ X_WC.rotation().matrix().T + X_WC.translation()


def shifted(a: np.ndarray, dy: int, dx: int) -> np.ndarray:
    """``a`` (an image, H × W [× k]) moved by (dy, dx) pixels: ``out[y, x] = a[y + dy, x + dx]``,
    NaN where that falls outside."""
    out = np.full_like(a, np.nan)
    h, w = a.shape[:2]
    ys, yd = (slice(dy, h), slice(0, h - dy)) if dy >= 0 else (slice(0, h + dy), slice(-dy, h))
    xs, xd = (slice(dx, w), slice(0, w - dx)) if dx >= 0 else (slice(0, w + dx), slice(-dx, w))
    out[yd, xd] = a[ys, xs]
    return out


def normals(P: np.ndarray, camera_W: np.ndarray, stencil: int) -> np.ndarray:
    """Unit normals (H, W, 3) of the organised points, facing the camera (NaN at borders)."""
    dx = shifted(P, 0, stencil) - shifted(P, 0, -stencil)
    dy = shifted(P, stencil, 0) - shifted(P, -stencil, 0)
    n = np.cross(dx, dy)
    n /= np.linalg.norm(n, axis=-1, keepdims=True) + 1e-12
    flip = np.einsum("hwk,hwk->hw", n, camera_W - P) < 0
    n[flip] *= -1
    return n
