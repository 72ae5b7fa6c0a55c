"""The rigid tasks' cubes and goal markers found from RGB-D alone (perception/cube_detection.py):
synthetic frames ray-cast in numpy (no renderer), with the depth camera's noise model."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.sensors import ImageDepth32F, ImageRgba8U
from synthetic_rgbd import look_at

from relafford_drake.errors import PerceptionError
from relafford_drake.perception.cube_detection import (
    ColourShapeSegmenter,
    CubeNotFoundError,
    GoalNotFoundError,
    detect_cube,
    detect_goal_disc,
    detect_goal_sphere,
)
from relafford_drake.perception.cubes import wrap_quarter
from relafford_drake.scenes.depth_sensor import DepthNoise, corrupt_depth
from relafford_drake.sensors import CameraCalibration

H = 0.02
# The scene's colours (scenes/cubes.py, scenes/station.py), 0-255; the disc's near-white as
# the renderer shows it (a grey: value ≈ 144).
RED, GREEN, BLUE = (217, 31, 26), (26, 179, 51), (38, 89, 242)
PALE, TABLE = (145, 145, 150), (140, 107, 77)


def camera(width=640, height=480, fov_y_deg=50.0) -> CameraCalibration:
    """The rigid tasks' static camera (scenarios.yaml: cube_base)."""
    f = 0.5 * height / math.tan(math.radians(fov_y_deg) / 2.0)
    X_WC = look_at([1.05, -0.45, 0.6], [0.5, 0.0, 0.1])
    return CameraCalibration(
        width=width, height=height, fx=f, fy=f, cx=width / 2.0, cy=height / 2.0, X_PC=X_WC
    )


def render(objects, calib, noise_seed=None):
    """Colour (H, W, 4) uint8 and depth (H, W) float32 of ``objects`` on the table (z = 0).

    An object is ``("box", centre, half_sizes, yaw, rgb)``, ``("sphere", centre, radius,
    rgb)`` or ``("disc", centre, radius, rgb[, inner radius])`` (a flat disc 2 mm thick, or
    a ring); faces are shaded by
    how they face up (a lit top, darker sides), as a renderer's light does. With
    ``noise_seed``, the depth camera's noise and dropouts (scenes/depth_sensor.py)."""
    v, u = np.mgrid[0 : calib.height, 0 : calib.width]
    d_C = np.stack([(u - calib.cx) / calib.fx, (v - calib.cy) / calib.fy, np.ones(u.shape)], -1)
    d = d_C.reshape(-1, 3) @ calib.X_PC.rotation().matrix().T  # unit camera z: t is the depth
    o = calib.X_PC.translation()
    n_px = len(d)
    depth = np.full(n_px, np.inf)
    rgb = np.zeros((n_px, 3))
    rgb[:] = (200, 225, 250)  # sky

    def hit(t, normal_z, colour):
        nonlocal depth
        ok = np.isfinite(t) & (t > 0) & (t < depth)
        depth[ok] = t[ok]
        shade = 0.55 + 0.45 * np.clip(normal_z[ok] if np.ndim(normal_z) else normal_z, 0, 1)
        rgb[ok] = np.asarray(colour, float) * (shade[:, None] if np.ndim(shade) else shade)

    with np.errstate(divide="ignore", invalid="ignore"):
        t_table = np.where(d[:, 2] < 0, -o[2] / d[:, 2], np.inf)
        p = o + t_table[:, None] * d
        t_table[(np.abs(p[:, 0] - 0.6) > 0.6) | (np.abs(p[:, 1]) > 0.8)] = np.inf
        hit(t_table, 1.0, TABLE)
        for obj in objects:
            kind = obj[0]
            if kind == "box":
                _, c, half, yaw, colour = obj
                R = RollPitchYaw(0, 0, yaw).ToRotationMatrix().matrix()
                o_B, d_B = (o - np.asarray(c)) @ R, d @ R
                t1, t2 = (-np.asarray(half) - o_B) / d_B, (np.asarray(half) - o_B) / d_B
                tmin = np.minimum(t1, t2)
                t_near, t_far = tmin.max(axis=1), np.maximum(t1, t2).min(axis=1)
                t = np.where(t_near <= t_far, t_near, np.inf)
                axis = tmin.argmax(axis=1)
                hit(t, np.where(axis == 2, 1.0, 0.3 + 0.3 * (axis == 0)), colour)
            elif kind == "sphere":
                _, c, r, colour = obj
                oc = o - np.asarray(c)
                b = d @ oc
                a = (d * d).sum(1)
                disc = b * b - a * (oc @ oc - r * r)
                t = np.where(disc >= 0, (-b - np.sqrt(np.maximum(disc, 0))) / a, np.inf)
                n = (o + t[:, None] * d - np.asarray(c)) / r
                hit(t, n[:, 2], colour)
            else:  # a disc lying on the table (a ring, with an inner radius)
                _, c, r, colour, *inner = obj
                t = (0.002 - o[2]) / d[:, 2]
                p = o + t[:, None] * d
                rho = np.hypot(p[:, 0] - c[0], p[:, 1] - c[1])
                t[(rho > r) | (rho < (inner[0] if inner else 0.0))] = np.inf
                hit(t, 1.0, colour)
    shape = (calib.height, calib.width)
    color = np.full((*shape, 4), 255, np.uint8)
    color[..., :3] = np.clip(rgb, 0, 255).reshape(*shape, 3).astype(np.uint8)
    depth = depth.reshape(shape).astype(np.float32)
    if noise_seed is not None:
        rng = np.random.default_rng(noise_seed)
        depth = corrupt_depth(depth, color, DepthNoise(enabled=True), rng)
    return color, depth


def cube(x, y, yaw_deg, colour=RED, half=H):
    return ("box", (x, y, half), (half, half, half), math.radians(yaw_deg), colour)


def frame(objects, noise_seed=0):
    calib = camera()
    color, depth = render(objects, calib, noise_seed)
    return color, depth, calib.intrinsics(), calib.X_PC


# -- cubes ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "x, y, yaw_deg", [(0.5, 0.03, 27.0), (0.38, -0.08, 70.0), (0.55, 0.09, 3.0)]
)
def test_the_detector_finds_a_cubes_centre_and_yaw_on_noisy_depth(x, y, yaw_deg):
    color, depth, K, X_WC = frame([cube(x, y, yaw_deg)])
    found = detect_cube(color, depth, K, X_WC, "red", H)
    np.testing.assert_allclose(found.X_WC.translation(), [x, y, H], atol=0.003)
    assert abs(wrap_quarter(found.estimate.yaw - math.radians(yaw_deg))) < math.radians(3.0)
    assert found.inliers > 0.9
    # Its mask is the cube's pixels: the red ones (none of the table's).
    assert 200 < found.mask.sum() < 3000


def test_the_detector_ignores_a_cube_of_another_colour_and_a_red_box_of_another_size():
    green = cube(0.45, -0.05, 10.0, GREEN)
    color, depth, K, X_WC = frame([green])
    with pytest.raises(CubeNotFoundError, match="no red cube"):
        detect_cube(color, depth, K, X_WC, "red", H)
    # Beside it a red cube, and a red box twice its size: each colour finds its own cube.
    big = ("box", (0.62, 0.12, 0.045), (0.04, 0.035, 0.045), 0.4, RED)
    color, depth, K, X_WC = frame([green, cube(0.5, 0.06, 35.0), big])
    red = detect_cube(color, depth, K, X_WC, "red", H)
    np.testing.assert_allclose(red.X_WC.translation(), [0.5, 0.06, H], atol=0.003)
    found = detect_cube(color, depth, K, X_WC, "green", H)
    np.testing.assert_allclose(found.X_WC.translation(), [0.45, -0.05, H], atol=0.003)


def test_a_cube_out_of_view_is_a_named_error_and_an_empty_mask():
    color, depth, K, X_WC = frame([cube(0.45, 1.5, 0.0)])  # beside the table, out of view
    with pytest.raises(CubeNotFoundError, match="no red cube .* in view: 0 red blob"):
        detect_cube(color, depth, K, X_WC, "red", H)
    segmenter = ColourShapeSegmenter()
    assert not segmenter.mask("red cube", color, depth=depth, K=K, X_WC=X_WC).any()
    # Bad input is a named error, not a traceback.
    with pytest.raises(PerceptionError, match="needs the colour and depth images"):
        detect_cube(color, None, K, X_WC, "red", H)
    with pytest.raises(PerceptionError, match="differ in size"):
        detect_cube(color, depth[:100], K, X_WC, "red", H)
    with pytest.raises(PerceptionError, match="unknown colour 'purple'"):
        detect_cube(color, depth, K, X_WC, "purple", H)


# -- goal markers --------------------------------------------------------------------------------
def test_the_goal_sphere_and_the_goal_disc_are_found_by_colour_and_shape():
    centre = np.array([0.48, 0.02, 0.21])
    blue_mug = ("box", (0.7, -0.2, 0.05), (0.03, 0.03, 0.05), 0.0, BLUE)  # blue, not a sphere
    color, depth, K, X_WC = frame([("sphere", centre, 0.012, BLUE), blue_mug, cube(0.4, 0, 5)])
    found = detect_goal_sphere(color, depth, K, X_WC, 0.012)
    assert np.linalg.norm(found.centre - centre) < 0.004
    disc = np.array([0.66, 0.03, 0.0])
    color, depth, K, X_WC = frame([("disc", disc, 0.1, PALE), cube(0.6, 0.03, 0.0)])
    found = detect_goal_disc(color, depth, K, X_WC, 0.1)
    assert np.linalg.norm(found.centre[:2] - disc[:2]) < 0.006
    with pytest.raises(GoalNotFoundError, match="no blue goal sphere"):
        detect_goal_sphere(color, depth, K, X_WC, 0.012)
    # The segmenter's "goal" is whichever marker the frame has, or the shape asked for.
    segmenter = ColourShapeSegmenter()
    assert segmenter.detect("goal", color, depth, K, X_WC).kind == "disc"
    with pytest.raises(GoalNotFoundError, match="no blue goal sphere"):
        segmenter.detect("goal", color, depth, K, X_WC, shape="sphere")
    # A pale ring of the disc's radius on the table (the robot's white base where it meets
    # the table) does not fill its circle: it is no disc.
    color, depth, K, X_WC = frame([("disc", disc, 0.1, PALE, 0.09)])
    with pytest.raises(GoalNotFoundError, match="no goal disc"):
        detect_goal_disc(color, depth, K, X_WC, 0.1)


# -- the system: CubePerception with the geometric segmenter ------------------------------------
def test_cube_perception_with_the_geometric_segmenter_never_reads_the_label_image():
    """The label port is left unconnected: evaluating it would raise, so the perceived poses
    come from the colour and depth images and the calibration alone."""
    from relafford_drake.config import CubeTaskConfig
    from relafford_drake.perception.segmentation import make_segmenter
    from relafford_drake.systems.cube_task import CubePerception
    from relafford_drake.systems.topology_source import TopologySource

    calib = camera()
    red, green = cube(0.5, 0.06, 35.0), cube(0.42, -0.05, 80.0, GREEN)
    color, depth = render([red, green], calib, noise_seed=3)
    topology = TopologySource("stack the red cube on the green one").topology
    system = CubePerception(calib, make_segmenter("geometric", {}), CubeTaskConfig(), topology)
    context = system.CreateDefaultContext()
    image = ImageRgba8U(calib.width, calib.height)
    image.mutable_data[:] = color
    d = ImageDepth32F(calib.width, calib.height)
    d.mutable_data[:, :, 0] = depth
    system.GetInputPort("color_image").FixValue(context, image)
    system.GetInputPort("depth_image_32f").FixValue(context, d)
    simulator = Simulator(system, context)
    simulator.AdvanceTo(0.01)  # the first perception update (at t = 0)
    scene = system.GetOutputPort("cube_scene").Eval(context)
    assert scene.frames == 1
    np.testing.assert_allclose(scene.X_WP.translation(), [0.5, 0.06, H], atol=0.003)
    np.testing.assert_allclose(scene.X_WA.translation(), [0.42, -0.05, H], atol=0.003)
    assert abs(wrap_quarter(RollPitchYaw(scene.X_WP.rotation()).yaw_angle() - 0.611)) < 0.05
    assert isinstance(scene.X_WA, RigidTransform)
