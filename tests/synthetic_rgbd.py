"""Synthetic RGB-D frames of axis-aligned boxes, ray-cast analytically in numpy (nothing rendered).

Shared by the PerceptionSystem and PoseTracker tests. A scene is a list of :class:`Box` es, each
with the render label of the part it belongs to; :func:`render` casts one ray per pixel of a
pinhole camera (Drake's camera frame: +x right, +y down, +z along the optical axis) and returns
the metric depth (``inf`` where nothing is hit, as Drake reports beyond range) and the label
image. The default scene is a microwave-like body standing on the floor with its front facing
the robot at the world origin (−x) and a vertical handle bar 2 cm in front of that face, near
its −y edge, so the door hinges on the +y edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.sensors import ImageDepth32F, ImageLabel16I, ImageRgba8U

try:  # the refactor moves CameraCalibration and look_at out of scenes/
    from relafford_drake.sensors import CameraCalibration, look_at
except ImportError:  # before it
    from relafford_drake.scenes.cameras import CameraCalibration, look_at

BODY_LABEL = 1
HANDLE_LABEL = 2
FLOOR_LABEL = 3  # a surface no part query names
EMPTY_LABEL = 32766  # Drake's RenderLabel::kEmpty: nothing hit
PART_LABELS = {"microwave body": (BODY_LABEL,), "door handle": (HANDLE_LABEL,)}

# The microwave body: front face at x = 0.60 facing the robot, 36 × 48 × 28 cm.
BODY_LO, BODY_HI = np.array([0.60, -0.24, 0.0]), np.array([0.96, 0.24, 0.28])
# A 2 × 3 × 16 cm vertical bar standing 2 cm off the front face, near the −y edge.
HANDLE_LO, HANDLE_HI = np.array([0.56, -0.195, 0.06]), np.array([0.58, -0.165, 0.22])
FRONT_X = BODY_LO[0]
HINGE_Y = BODY_HI[1]  # the far edge of the front face from the handle


@dataclass(frozen=True)
class Box:
    """An axis-aligned box [lo, hi] in world carrying one render label."""

    lo: np.ndarray
    hi: np.ndarray
    label: int

    def moved(self, p) -> Box:
        return Box(self.lo + np.asarray(p, float), self.hi + np.asarray(p, float), self.label)

    @property
    def centre(self) -> np.ndarray:
        return 0.5 * (self.lo + self.hi)


def calibration(width: int = 320, height: int = 240, fov_y_deg: float = 50.0) -> CameraCalibration:
    """A camera above and to the right of the robot, looking at the microwave's front."""
    f = 0.5 * height / math.tan(math.radians(fov_y_deg) / 2.0)
    X_WC = look_at([0.05, -0.6, 0.9], [0.75, 0.0, 0.14])
    return CameraCalibration(
        width=width, height=height, fx=f, fy=f, cx=width / 2.0, cy=height / 2.0, X_PC=X_WC
    )


def microwave_scene(offset=(0.0, 0.0, 0.0), with_body: bool = True) -> list[Box]:
    """The floor, the body (unless ``with_body`` is false) and the handle, moved by ``offset``."""
    floor = Box(np.array([-2.0, -2.0, -0.05]), np.array([3.0, 2.0, 0.0]), FLOOR_LABEL)
    body = Box(BODY_LO, BODY_HI, BODY_LABEL).moved(offset)
    handle = Box(HANDLE_LO, HANDLE_HI, HANDLE_LABEL).moved(offset)
    return [floor, body, handle] if with_body else [floor, handle]


def render(boxes: list[Box], calib: CameraCalibration) -> tuple[np.ndarray, np.ndarray]:
    """Depth (H, W) float32 metres along the optical axis and labels (H, W) int16."""
    v, u = np.mgrid[0 : calib.height, 0 : calib.width]
    d_C = np.stack(
        [(u - calib.cx) / calib.fx, (v - calib.cy) / calib.fy, np.ones(u.shape)], axis=-1
    ).reshape(-1, 3)
    d_W = d_C @ calib.X_PC.rotation().matrix().T  # camera z component 1: ray t is the depth
    o_W = calib.X_PC.translation()
    depth = np.full(len(d_W), np.inf)
    label = np.full(len(d_W), EMPTY_LABEL, np.int16)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d_W
        for box in boxes:
            t1, t2 = (box.lo - o_W) * inv, (box.hi - o_W) * inv
            t_near = np.nanmax(np.minimum(t1, t2), axis=1)
            t_far = np.nanmin(np.maximum(t1, t2), axis=1)
            hit = (t_near <= t_far) & (t_near > 0.0) & (t_near < depth)
            depth[hit] = t_near[hit]
            label[hit] = box.label
    shape = (calib.height, calib.width)
    return depth.reshape(shape).astype(np.float32), label.reshape(shape)


def drake_images(depth: np.ndarray, label: np.ndarray):
    """The (color, depth, label) Drake images of one frame (a grey colour image)."""
    h, w = depth.shape
    color = ImageRgba8U(w, h)
    color.mutable_data[:] = 128
    depth_image = ImageDepth32F(w, h)
    depth_image.mutable_data[:, :, 0] = depth
    label_image = ImageLabel16I(w, h)
    label_image.mutable_data[:, :, 0] = label
    return color, depth_image, label_image
