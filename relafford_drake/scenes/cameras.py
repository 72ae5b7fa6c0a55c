"""Camera mounts → Drake ``CameraConfig``s, and the intrinsics/extrinsics the pipeline gets.

The pipeline knows each camera's calibration (intrinsics and the static camera's pose in the
world, the wrist camera's pose on the hand), as a calibrated real robot does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.sensors import CameraConfig

from relafford_drake.scenes.scenario import CameraMount


def look_at(position, target, up=(0.0, 0.0, 1.0)) -> RigidTransform:
    """Pose X_PC of a camera at ``position`` looking at ``target``.

    Drake's camera frame C has +z along the optical axis, +x right, +y down in the image.
    """
    p = np.asarray(position, float)
    z = np.asarray(target, float) - p
    z /= np.linalg.norm(z)
    up = np.asarray(up, float)
    if abs(z @ up) > 0.99:
        up = np.array([1.0, 0.0, 0.0])
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return RigidTransform(RotationMatrix(np.column_stack([x, y, z])), p)


@dataclass(frozen=True)
class CameraCalibration:
    """Pinhole intrinsics and the camera's pose in its parent frame (world or hand)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    X_PC: RigidTransform

    def intrinsics(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])


def camera_config(
    name: str, mount: CameraMount, renderer_name: str, parent_frame: str = "world"
) -> tuple[CameraConfig, CameraCalibration]:
    """A ``CameraConfig`` (RGB + depth + label) for ``mount`` and the matching calibration."""
    X_PC = look_at(
        mount.position, mount.target, up=(0, 0, 1) if parent_frame == "world" else (1, 0, 0)
    )
    config = CameraConfig()
    config.name = name
    config.width = mount.width
    config.height = mount.height
    config.focal = CameraConfig.FovDegrees(y=mount.fov_y_deg)
    config.fps = mount.fps
    config.rgb = True
    config.depth = True
    config.label = True
    config.renderer_name = renderer_name
    config.z_near = 0.05
    config.z_far = 4.0
    config.clipping_near = 0.05
    config.clipping_far = 5.0
    config.X_PB = Transform(X_PC)
    config.X_PB.base_frame = parent_frame
    color, _ = config.MakeCameras()
    intr = color.core().intrinsics()
    calib = CameraCalibration(
        width=intr.width(),
        height=intr.height(),
        fx=intr.focal_x(),
        fy=intr.focal_y(),
        cx=intr.center_x(),
        cy=intr.center_y(),
        X_PC=X_PC,
    )
    return config, calib
