"""The support plane under the anchor, on synthetic depth (``synthetic_rgbd``, nothing rendered).

An oven-like body stands on a raised block (a counter) on the table, a horizontal handle bar on
its front near the top, so ``far_edge_of_front`` puts a drop-down door's hinge on the bottom
edge of the body's front face. The anchor box must end at the block's top, not at the table.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from synthetic_rgbd import (
    BODY_LABEL,
    FLOOR_LABEL,
    HANDLE_LABEL,
    Box,
    CameraCalibration,
    look_at,
    render,
)

from relafford_drake.graph import AxisRule
from relafford_drake.knowledge import resolve_topology
from relafford_drake.perception.pointcloud import depth_to_points
from relafford_drake.perception.relational import build_relational_graph
from relafford_drake.perception.segmentation import LabelImageSegmenter
from relafford_drake.perception.support import (
    SupportParams,
    estimate_support_from_depth,
    estimate_support_plane,
)

BLOCK_LABEL = 4
BLOCK_TOP = 0.20
# The body: front face at x = 0.62 facing the robot, 36 × 50 × 32 cm, on the block.
BODY_LO, BODY_HI = np.array([0.62, -0.25, BLOCK_TOP]), np.array([0.98, 0.25, BLOCK_TOP + 0.32])
# The block reaches 5 cm beyond the body's front and back and 30 cm beyond its sides, as the
# station's counter does; the table in front of it is inside the support search margin.
BLOCK_LO = np.array([BODY_LO[0] - 0.05, BODY_LO[1] - 0.30, 0.0])
BLOCK_HI = np.array([BODY_HI[0] + 0.05, BODY_HI[1] + 0.30, BLOCK_TOP])
# A horizontal 30 cm bar 3 cm in front of the face, 4 cm under the top.
HANDLE_LO = np.array([0.58, -0.15, BODY_HI[2] - 0.05])
HANDLE_HI = np.array([0.60, 0.15, BODY_HI[2] - 0.03])
PART_LABELS = {"oven body": (BODY_LABEL,), "door handle": (HANDLE_LABEL,)}


def oven_scene(table: bool = True, block: bool = True) -> list[Box]:
    boxes = []
    if table:
        boxes.append(Box(np.array([-2.0, -2.0, -0.05]), np.array([3.0, 2.0, 0.0]), FLOOR_LABEL))
    if block:
        boxes.append(Box(BLOCK_LO, BLOCK_HI, BLOCK_LABEL))
    return boxes + [Box(BODY_LO, BODY_HI, BODY_LABEL), Box(HANDLE_LO, HANDLE_HI, HANDLE_LABEL)]


def oven_camera() -> CameraCalibration:
    """A camera above and to the right of the robot, looking down at the oven's front."""
    width, height = 320, 240
    f = 0.5 * height / math.tan(math.radians(50.0) / 2.0)
    return CameraCalibration(
        width=width,
        height=height,
        fx=f,
        fy=f,
        cx=width / 2.0,
        cy=height / 2.0,
        X_PC=look_at([0.05, -0.6, 1.1], [0.78, 0.0, 0.30]),
    )


@pytest.fixture(scope="module")
def calib() -> CameraCalibration:
    return oven_camera()


@pytest.fixture(scope="module")
def topology():
    topology = resolve_topology("open the oven door")[0]
    assert (topology.primary, topology.anchor) == ("door handle", "oven body")
    assert topology.axis_rule == AxisRule.FAR_EDGE_OF_FRONT
    return topology


def graph_of(boxes, calib, topology, noise: float = 0.0):
    depth, label = render(boxes, calib)
    if noise:
        depth = depth + np.random.default_rng(1).normal(0.0, noise, depth.shape)
    segmenter = LabelImageSegmenter(PART_LABELS)
    return build_relational_graph(
        topology, segmenter, None, depth, label, calib.intrinsics(), calib.X_PC
    )


def box_bottom(graph) -> float:
    return float(graph.X_WA.translation()[2] - 0.5 * graph.anchor.box.extents[2])


def distance_to_line(point, p, u) -> float:
    u = u / np.linalg.norm(u)
    return float(np.linalg.norm(np.cross(np.asarray(point) - p, u)))


@pytest.mark.parametrize("noise", [0.0, 0.001])
def test_support_plane_is_the_raised_blocks_top(calib, noise):
    depth, label = render(oven_scene(), calib)
    if noise:
        depth = depth + np.random.default_rng(1).normal(0.0, noise, depth.shape)
    K = calib.intrinsics()
    body = np.isin(label, [BODY_LABEL, HANDLE_LABEL])
    anchor_pts = depth_to_points(depth, K, calib.X_PC, label == BODY_LABEL)
    plane = estimate_support_from_depth(depth, K, calib.X_PC, anchor_pts, exclude_mask=body)
    assert plane is not None
    assert abs(plane.height - BLOCK_TOP) < 0.005
    assert plane.tilt_deg < 2.0 and plane.normal_W[2] > 0.0
    # The table in front of the block is in the searched region too; the block is higher.
    assert plane.inliers < plane.candidates
    # Seeded: the same frame gives the same plane.
    again = estimate_support_from_depth(depth, K, calib.X_PC, anchor_pts, exclude_mask=body)
    assert again.height == plane.height and np.array_equal(again.normal_W, plane.normal_W)


def test_anchor_box_ends_at_the_block_not_the_table(calib, topology):
    graph = graph_of(oven_scene(), calib, topology)
    assert abs(box_bottom(graph) - BLOCK_TOP) < 0.005
    top = graph.X_WA.translation()[2] + 0.5 * graph.anchor.box.extents[2]
    assert abs(top - BODY_HI[2]) < 0.005


@pytest.mark.parametrize("noise", [0.0, 0.001])
def test_drop_down_door_hinge_is_the_bottom_front_edge(calib, topology, noise):
    graph = graph_of(oven_scene(), calib, topology, noise)
    u_W = graph.X_WA.rotation() @ graph.axis.u_A
    p_W = graph.X_WA @ graph.axis.p_A
    assert abs(u_W[1]) > 1.0 - 1e-3  # horizontal, along the bar
    hinge = np.array([BODY_LO[0], 0.0, BLOCK_TOP])  # on the bottom edge of the front face
    assert distance_to_line(hinge, p_W, u_W) < 0.01


def test_no_support_in_view_falls_back_to_the_lowest_anchor_point(calib, topology):
    # Nothing but the object: no table, no block (a support out of view).
    boxes = oven_scene(table=False, block=False)
    depth, label = render(boxes, calib)
    anchor_pts = depth_to_points(depth, calib.intrinsics(), calib.X_PC, label == BODY_LABEL)
    assert (
        estimate_support_from_depth(
            depth,
            calib.intrinsics(),
            calib.X_PC,
            anchor_pts,
            exclude_mask=np.isin(label, [BODY_LABEL, HANDLE_LABEL]),
        )
        is None
    )
    graph = graph_of(boxes, calib, topology)
    assert abs(box_bottom(graph) - graph.anchor.points_W[:, 2].min()) < 1e-9
    assert abs(box_bottom(graph) - BLOCK_TOP) < 0.01  # the body's bottom edge is in view


def test_steep_planes_and_too_few_points_are_no_support():
    rng = np.random.default_rng(0)
    anchor = rng.uniform([0.0, 0.0, 0.5], [0.3, 0.3, 0.8], (500, 3))  # a body above z = 0.5
    # A 30° ramp under the anchor: well inside the margin, but not level.
    xy = rng.uniform(-0.05, 0.35, (3000, 2))
    ramp = np.column_stack([xy, 0.3 + np.tan(np.radians(30.0)) * xy[:, 0]])
    assert estimate_support_plane(ramp, anchor) is None
    # A level plane with fewer points than ``min_inliers``.
    few = np.column_stack([xy[:100], np.full(100, 0.45)])
    assert estimate_support_plane(few, anchor, SupportParams(min_inliers=150)) is None
    # A level one 5° off, within the tilt limit, is found.
    tilted = np.column_stack([xy, 0.4 + np.tan(np.radians(5.0)) * xy[:, 0]])
    plane = estimate_support_plane(tilted, anchor)
    assert plane is not None and abs(plane.tilt_deg - 5.0) < 0.1


def test_the_highest_level_plane_under_the_anchor_wins_over_the_largest():
    rng = np.random.default_rng(0)
    anchor = rng.uniform([0.0, 0.0, 0.5], [0.3, 0.3, 0.8], (500, 3))
    # The table (z = 0), seen over a wide ring, and a counter top (z = 0.3) only in front.
    table = np.column_stack([rng.uniform(-0.1, 0.4, (4000, 2)), np.zeros(4000)])
    counter = np.column_stack(
        [rng.uniform([-0.08, -0.05], [0.0, 0.35], (600, 2)), np.full(600, 0.3)]
    )
    plane = estimate_support_plane(np.vstack([table, counter]), anchor)
    assert plane is not None and abs(plane.height - 0.3) < 1e-6
    # Points above the anchor's lowest point (plus the tolerance) are not its support.
    shelf = np.column_stack([rng.uniform(-0.1, 0.4, (4000, 2)), np.full(4000, 0.6)])
    plane = estimate_support_plane(np.vstack([table, shelf]), anchor)
    assert plane is not None and abs(plane.height) < 1e-6


def test_on_a_structured_light_sensor_the_support_stays_level(calib):
    """Noise growing with distance and dropouts (the station's depth model): the block's top
    is found level, not a plane tilted through the block's front face."""
    from relafford_drake.scenes.depth_sensor import DepthNoise, corrupt_depth

    depth, label = render(oven_scene(), calib)
    K = calib.intrinsics()
    body = np.isin(label, [BODY_LABEL, HANDLE_LABEL])
    for seed in range(3):
        noisy = corrupt_depth(depth, None, DepthNoise(enabled=True), np.random.default_rng(seed))
        anchor_pts = depth_to_points(noisy, K, calib.X_PC, label == BODY_LABEL)
        plane = estimate_support_from_depth(noisy, K, calib.X_PC, anchor_pts, exclude_mask=body)
        assert plane is not None
        assert abs(plane.height - BLOCK_TOP) < 0.01
        assert plane.tilt_deg < 1.0, plane.tilt_deg
