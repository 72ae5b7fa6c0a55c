"""PerceptionSystem on a synthetic RGB-D frame: fix the images and the topology, force the
update, evaluate ``perception`` (nothing rendered)."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from synthetic_rgbd import (
    FRONT_X,
    HANDLE_HI,
    HANDLE_LO,
    HINGE_Y,
    PART_LABELS,
    calibration,
    drake_images,
    microwave_scene,
    render,
)

from relafford_drake.graph import AxisRule, JointType, PerceptionState
from relafford_drake.knowledge import resolve_topology
from relafford_drake.perception.segmentation import LabelImageSegmenter
from relafford_drake.systems.perception_system import PerceptionSystem

try:  # the pipeline's settings move out of scenes/ in the station refactor
    from relafford_drake.config import PerceptionConfig
except ImportError:
    from relafford_drake.scenes.scenario import PerceptionConfig

FRONT_NORMAL_W = np.array([-1.0, 0.0, 0.0])  # the microwave's front faces the robot


def make_perception(calib, segmenter, **settings) -> PerceptionSystem:
    """``PerceptionSystem(calibration, segmenter, config=PerceptionConfig(...))``, or the
    keyword settings of the constructor before the refactor."""
    if "config" in inspect.signature(PerceptionSystem.__init__).parameters:
        return PerceptionSystem(calib, segmenter, config=PerceptionConfig(**settings))
    return PerceptionSystem(calib, segmenter, **settings)


def fixed_context(system: PerceptionSystem, calib, topology, boxes):
    context = system.CreateDefaultContext()
    color, depth, label = drake_images(*render(boxes, calib))
    system.GetInputPort("color_image").FixValue(context, color)
    system.GetInputPort("depth_image_32f").FixValue(context, depth)
    system.GetInputPort("label_image").FixValue(context, label)
    system.GetInputPort("topology").FixValue(context, topology)
    return context


def force_update(system: PerceptionSystem, context) -> PerceptionState:
    system.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
    return system.GetOutputPort("perception").Eval(context)


@pytest.fixture(scope="module")
def calib():
    return calibration()


@pytest.fixture(scope="module")
def segmenter():
    return LabelImageSegmenter(PART_LABELS)


def test_perception_finds_the_handle_the_front_and_the_far_hinge(calib, segmenter):
    topology = resolve_topology("open the microwave door")[0]
    assert (topology.primary, topology.anchor) == ("door handle", "microwave body")
    assert topology.axis_rule == AxisRule.FAR_EDGE_OF_FRONT
    system = make_perception(calib, segmenter)
    context = fixed_context(system, calib, topology, microwave_scene())
    assert system.GetOutputPort("perception").Eval(context).graph is None  # before any update

    state = force_update(system, context)
    assert state.failure is None and state.attempts == 1
    graph = state.graph
    assert graph is not None and graph.topology == topology
    # The primary is the handle bar, not the body: the centroid of its visible pixels, which
    # sits 1.4 cm off the bar's centre here (perspective: the bar's upper end is nearer the
    # camera, so denser in pixels; and its top and side faces are seen, its back is not).
    handle_centre = 0.5 * (HANDLE_LO + HANDLE_HI)
    assert np.linalg.norm(graph.X_WP.translation() - handle_centre) < 0.015
    assert np.linalg.norm(graph.X_WP.translation()[:2] - handle_centre[:2]) < 0.01
    # Suction approach: z of G points into the front face, onto the bar's outer face.
    z_G = graph.X_WG.rotation().matrix()[:, 2]
    assert z_G @ -FRONT_NORMAL_W > 0.99
    assert abs(graph.X_WG.translation()[0] - HANDLE_LO[0]) < 3e-3
    assert np.linalg.norm(graph.X_WG.translation()[1:] - handle_centre[1:]) < 0.01
    # The hinge: vertical, on the front face's +y edge (far from the handle), signed so that +q
    # swings the handle out of the front face.
    axis = graph.axis
    assert axis.joint == JointType.REVOLUTE
    u_W = graph.X_WA.rotation() @ axis.u_A
    p_W = graph.X_WA @ axis.p_A
    assert abs(abs(u_W[2]) - 1.0) < 1e-6
    assert np.hypot(p_W[0] - FRONT_X, p_W[1] - HINGE_Y) < 0.01
    c = graph.X_WP.translation()
    assert np.cross(u_W, c - p_W) @ FRONT_NORMAL_W > 0.0
    # Found once, the graph is kept: a later update neither redoes nor counts an attempt.
    again = force_update(system, context)
    assert again.attempts == 1 and again.graph.X_WP.IsExactlyEqualTo(graph.X_WP)


def test_a_part_missing_from_the_images_fails_after_max_attempts(calib, segmenter):
    topology = resolve_topology("spin the dial on the safe")[0]
    assert segmenter.resolve(topology.primary) is None  # "knob": no part of this scene
    system = make_perception(calib, segmenter, max_attempts=3)
    context = fixed_context(system, calib, topology, microwave_scene())
    for attempt in (1, 2):
        state = force_update(system, context)
        assert (state.graph, state.failure, state.attempts) == (None, None, attempt)
    state = force_update(system, context)
    assert state.graph is None and state.attempts == 3
    assert state.failure.startswith("perception_failed"), state.failure
    assert topology.primary in state.failure
    # Given up: further updates change nothing.
    assert force_update(system, context).attempts == 3


def test_the_robots_own_pixels_are_taken_out_of_the_depth_before_segmenting():
    # The station's static frame with the arm at home in view: with the arm's model and the
    # measured joints, the pixels on the robot read no return, and the object's keep theirs
    # (the label image scores it here; the system never reads it for this).
    from relafford_drake.scenes.robots import home_positions, make_robot_plant
    from relafford_drake.scenes.scenario import load_scenario
    from relafford_drake.scenes.station import make_station

    station = make_station(load_scenario("microwave_noisy_geometric", seed=0))
    context = station.diagram.CreateDefaultContext()

    def image(kind):
        return station.diagram.GetOutputPort(f"static_camera.{kind}").Eval(context)

    robot, handles = make_robot_plant(station.robot_spec)
    calib = station.calibrations["static_camera"]
    system = PerceptionSystem(
        calib, LabelImageSegmenter(station.part_labels), robot=robot,
        ee_frame=handles.ee_frame(robot),
    )  # fmt: skip
    ctx = system.CreateDefaultContext()
    for kind in ("color_image", "depth_image_32f", "label_image"):
        system.GetInputPort(kind).FixValue(ctx, image(kind))
    q = home_positions(station.robot_spec)
    system.GetInputPort("robot_state").FixValue(ctx, np.concatenate([q, np.zeros(len(q))]))
    depth = np.array(image("depth_image_32f").data)[..., 0]
    label = np.array(image("label_image").data)[..., 0]
    plant = station.plant
    arm = (
        np.isin(
            label,
            [int(plant.get_body(b).index()) for b in plant.GetBodyIndices(station.robot.instance)],
        )
        & np.isfinite(depth)
        & (depth > 0)
    )
    obj = np.isin(label, [v for ids in station.part_labels.values() for v in ids])
    filtered = np.asarray(system.frame(ctx)[1]).reshape(depth.shape)
    assert arm.sum() > 1000  # the arm is in view
    assert (filtered[arm] == 0).mean() > 0.9
    assert (filtered[obj] == depth[obj]).mean() > 0.99
