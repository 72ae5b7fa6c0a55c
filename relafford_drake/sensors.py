"""Sensor-side types the pipeline may know: a calibrated camera's intrinsics and mounting.

A calibrated real robot knows each camera's pinhole intrinsics and its pose in the frame it is
mounted on (the world for a fixed camera, the hand for a wrist camera). The pipeline reads
nothing else about its sensors; the station (``scenes/``) builds the cameras from these.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix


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
    """Pinhole intrinsics and the camera's pose ``X_PC`` in its parent frame (world or hand)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    X_PC: RigidTransform

    def intrinsics(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])
