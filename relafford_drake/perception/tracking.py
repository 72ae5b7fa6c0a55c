"""Model-based part tracking by ICP registration against the first observation's points.

The first frame's points of a part are its template (in world). Each new frame, the part's
current points are registered to the template with Open3D's point-to-plane ICP, initialised at
the previous estimate, with a Tukey robust kernel: surfaces the template never saw (the inside
of a cabinet once its door opens) are outliers rather than pulling the fit. The rigid motion T
that carries the template onto the current points moves the part's first pose:
X_WP(t) = T · X_WP(0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform

from relafford_drake.perception.pointcloud import to_open3d, voxel_downsample


@dataclass(frozen=True)
class Registration:
    """T_WtemplateWnow-style motion: ``T`` maps template points onto current points."""

    T: RigidTransform
    rmse: float
    fitness: float


class TemplateTracker:
    """ICP of current points onto a fixed template (downsampled, with normals)."""

    def __init__(
        self,
        template_W: np.ndarray,
        voxel: float = 0.008,
        max_distance: float = 0.03,
        robust_scale: float = 0.01,
    ):
        import open3d as o3d

        self._o3d = o3d
        self._voxel = voxel
        self._max_distance = max_distance
        self._robust_scale = robust_scale
        target = to_open3d(voxel_downsample(template_W, voxel))
        target.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=3 * voxel, max_nn=30))
        self._target = target

    def register(self, current_W: np.ndarray, T_init: RigidTransform) -> Registration:
        """The motion T (template → now) that best explains ``current_W``, from ``T_init``."""
        o3d = self._o3d
        source = to_open3d(voxel_downsample(current_W, self._voxel))
        init = T_init.inverse().GetAsMatrix4()  # maps current points back onto the template
        result = o3d.pipelines.registration.registration_icp(
            source,
            self._target,
            self._max_distance,
            init,
            o3d.pipelines.registration.TransformationEstimationPointToPlane(
                o3d.pipelines.registration.TukeyLoss(k=self._robust_scale)
            ),
            o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=30),
        )
        T_inv = RigidTransform(np.asarray(result.transformation))
        return Registration(
            T=T_inv.inverse(), rmse=float(result.inlier_rmse), fitness=float(result.fitness)
        )
