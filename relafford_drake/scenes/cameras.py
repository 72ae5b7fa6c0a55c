"""Camera mounts → Drake ``CameraConfig``s, and the intrinsics/extrinsics the pipeline gets.

The pipeline knows each camera's calibration (intrinsics and the static camera's pose in the
world, the wrist camera's pose on the hand), as a calibrated real robot does.
"""

from __future__ import annotations

from pydrake.common.schema import Transform
from pydrake.systems.sensors import CameraConfig

from relafford_drake.scenes.scenario import CameraMount
from relafford_drake.sensors import CameraCalibration, look_at

__all__ = ["CameraCalibration", "camera_config", "look_at"]


def camera_config(
    name: str, mount: CameraMount, renderer_name: str, parent_frame: str = "world"
) -> tuple[CameraConfig, CameraCalibration]:
    """A ``CameraConfig`` (RGB + depth + label) for ``mount`` and the matching calibration;
    ``parent_frame`` is the scoped name of the frame a hand camera is mounted on."""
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
