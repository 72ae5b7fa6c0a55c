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

from relafford_drake.perception.pointcloud import to_open3d, voxel_downsample


@dataclass(frozen=True)
class Registration:
    """T_WtemplateWnow-style motion: ``T`` maps template points onto current points."""

    T: RigidTransform
    rmse: float
    fitness: float


class TemplateTracker:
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
    ):
        self._voxel = voxel
        self._max_distance = max_distance
        self._robust_scale = robust_scale
        self._coarse_factor = coarse_factor
        self._points = np.asarray(voxel_downsample(template_W, voxel)).copy()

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
