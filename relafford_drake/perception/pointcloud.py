"""Depth images to world-frame point clouds."""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform


def depth_to_points(
    depth: np.ndarray, K: np.ndarray, X_WC: RigidTransform, mask: np.ndarray | None = None
) -> np.ndarray:
    """Back-project the (masked) pixels of a metric depth image into world points (N, 3).

    Pixels with non-finite or non-positive depth (nothing hit, out of range) are dropped.
    Drake's camera frame: +x right, +y down, +z along the optical axis.
    """
    depth = np.asarray(depth, float).reshape(depth.shape[0], depth.shape[1])
    valid = np.isfinite(depth) & (depth > 0.0)
    if mask is not None:
        valid &= mask
    v, u = np.nonzero(valid)
    z = depth[v, u]
    x = (u - K[0, 2]) * z / K[0, 0]
    y = (v - K[1, 2]) * z / K[1, 1]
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
