"""What a real depth camera does to a perfect depth image, and a camera calibrated imperfectly.

Drake's ``RgbdSensor`` renders exact depth. A structured-light or active-stereo camera (a
RealSense D4xx, a Kinect) does not:

- its axial noise grows with the square of the distance (the disparity is quantised and
  depth goes as 1/disparity): σ(z) = σ_ref · (z / z_ref)², about 1 mm at 0.5 m;
- it returns no depth (0) at depth edges, where the projector's pattern is seen by one of the
  two views only, and on dark, light-absorbing surfaces, where the pattern is too faint;
- a few isolated pixels drop out anywhere.

:func:`corrupt_depth` applies that model to one frame; :class:`DepthSensorModel` is the
LeafSystem the station puts between each renderer and the exported ``depth_image_32f`` port,
so that the pipeline only ever sees the corrupted image. The noise is a function of the
scenario's seed, the camera and the frame's time: the same seed gives the same images.

:func:`perturb_calibration` is the other half of a real sensor: the calibration the robot's
software is given is off from the camera's true mount by a seeded error (up to 1 cm and 1° is
typical of a hand-eye calibration). The true camera is unchanged; only what the pipeline
believes about it.

This is the simulated sensor, not the pipeline: nothing here may be read by perception.
"""

from dataclasses import dataclass

import cv2
import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageRgba8U

from relafford_drake.sensors import CameraCalibration


@dataclass
class DepthNoise:
    """A structured-light depth camera's noise and dropouts (see the module's docstring)."""

    # On by default: the robot's depth camera as it is. Off (the renderer's exact depth) is
    # an evaluation condition.
    enabled: bool = True
    # Axial standard deviation (m) at ``reference_distance`` (m); it grows as distance².
    sigma_at_reference: float = 0.001
    reference_distance: float = 0.5
    # A pixel whose 3×3 neighbourhood spans more than ``edge_jump`` (m) of depth is on an edge;
    # each such pixel reads 0 with probability ``edge_dropout``.
    edge_jump: float = 0.02
    edge_dropout: float = 0.5
    # A pixel whose RGB luminance (0–255) is below ``dark_below`` reads 0 with probability
    # ``dark_dropout``.
    dark_below: float = 40.0
    dark_dropout: float = 0.3
    # Any pixel reads 0 with this probability.
    random_dropout: float = 0.002


@dataclass
class CalibrationError:
    """The calibration the pipeline is given is off from each camera's true mount by a seeded
    translation of ``translation_m`` (m, in a random direction) and a rotation of
    ``rotation_deg`` (about a random axis); 0 and 0 give the exact calibration."""

    translation_m: float = 0.0
    rotation_deg: float = 0.0


def depth_sigma(z: np.ndarray, params: DepthNoise) -> np.ndarray:
    """Axial noise σ (m) at depth ``z`` (m)."""
    return params.sigma_at_reference * (np.asarray(z, float) / params.reference_distance) ** 2


def depth_edges(depth: np.ndarray, jump: float) -> np.ndarray:
    """Pixels whose 3×3 neighbourhood spans more than ``jump`` of depth (invalid pixels count
    as far): OpenCV's morphological gradient (dilate − erode)."""
    d = np.where(np.isfinite(depth) & (depth > 0), depth, 10.0).astype(np.float32)
    kernel = np.ones((3, 3), np.uint8)
    return cv2.morphologyEx(d, cv2.MORPH_GRADIENT, kernel) > jump


def corrupt_depth(
    depth: np.ndarray, rgb: np.ndarray | None, params: DepthNoise, rng: np.random.Generator
) -> np.ndarray:
    """A copy of the metric (H, W) ``depth`` image as the modelled sensor would return it:
    noise on every valid pixel, 0 where a pixel drops out; pixels with no return (inf or 0)
    stay as they are. ``rgb`` (H, W, 3 or 4, uint8) decides the dark pixels; None skips that."""
    depth = np.asarray(depth, np.float32).reshape(depth.shape[0], depth.shape[1])
    valid = np.isfinite(depth) & (depth > 0)
    out = depth.copy()
    noise = rng.standard_normal(depth.shape, dtype=np.float32)
    out[valid] += noise[valid] * depth_sigma(depth[valid], params).astype(np.float32)
    # One uniform draw per pixel decides every dropout: a pixel drops when the draw is below
    # the sum of the probabilities that apply to it.
    p_drop = np.full(depth.shape, params.random_dropout, np.float32)
    if params.edge_dropout > 0:
        p_drop[depth_edges(depth, params.edge_jump)] += params.edge_dropout
    if rgb is not None and params.dark_dropout > 0:
        rgb = np.asarray(rgb)
        gray = cv2.cvtColor(np.ascontiguousarray(rgb[..., :3], np.uint8), cv2.COLOR_RGB2GRAY)
        p_drop[gray < params.dark_below] += params.dark_dropout
    drop = rng.random(depth.shape, dtype=np.float32) < p_drop
    out[drop & valid] = 0.0
    return out


def perturb_calibration(
    calibration: CameraCalibration, error: CalibrationError, rng: np.random.Generator
) -> CameraCalibration:
    """``calibration`` with its mount pose X_PC moved by ``error`` (a seeded direction and
    axis; the sizes are exact); unchanged for a zero error."""
    if error.translation_m == 0 and error.rotation_deg == 0:
        return calibration
    direction = rng.standard_normal(3)
    direction /= np.linalg.norm(direction)
    axis = rng.standard_normal(3)
    axis /= np.linalg.norm(axis)
    dR = RotationMatrix(AngleAxis(np.radians(error.rotation_deg), axis))
    X = calibration.X_PC
    X_err = RigidTransform(dR @ X.rotation(), X.translation() + error.translation_m * direction)
    return CameraCalibration(
        width=calibration.width,
        height=calibration.height,
        fx=calibration.fx,
        fy=calibration.fy,
        cx=calibration.cx,
        cy=calibration.cy,
        X_PC=X_err,
    )


class DepthSensorModel(LeafSystem):
    """The rendered depth image as the modelled sensor returns it (:func:`corrupt_depth`).

    The noise of a frame is drawn from (``seed``, ``camera_index``, the frame's time in
    0.1 ms), so two evaluations of the same frame agree and the same seed repeats the episode.

    .. pydrake_system::

        name: DepthSensorModel
        input_ports:
        - depth_image_32f
        - color_image
        output_ports:
        - depth_image_32f
    """

    def __init__(self, params: DepthNoise, seed: int, camera_index: int, width: int, height: int):
        super().__init__()
        self._params = params
        self._seed = (int(seed), int(camera_index))
        self._depth = self.DeclareAbstractInputPort(
            "depth_image_32f", AbstractValue.Make(ImageDepth32F(width, height))
        )
        self._color = self.DeclareAbstractInputPort(
            "color_image", AbstractValue.Make(ImageRgba8U(width, height))
        )
        self.DeclareAbstractOutputPort(
            "depth_image_32f",
            lambda: AbstractValue.Make(ImageDepth32F(width, height)),
            self._calc,
            prerequisites_of_calc={self.time_ticket(), self.all_input_ports_ticket()},
        )

    def _calc(self, context, output) -> None:
        depth = self._depth.Eval(context)
        rgb = np.asarray(self._color.Eval(context).data)
        rng = np.random.default_rng([*self._seed, int(round(context.get_time() * 1e4))])
        noisy = corrupt_depth(np.asarray(depth.data)[..., 0], rgb, self._params, rng)
        image = ImageDepth32F(depth.width(), depth.height())
        image.mutable_data[..., 0] = noisy
        output.set_value(image)
