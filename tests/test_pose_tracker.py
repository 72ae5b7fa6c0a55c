"""PoseTracker on synthetic RGB-D frames: fix the perceived graph, the images, the hand pose and
the vacuum, force the update, evaluate ``tracked_poses`` (nothing rendered)."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from synthetic_rgbd import (
    BODY_HI,
    BODY_LABEL,
    BODY_LO,
    PART_LABELS,
    calibration,
    drake_images,
    microwave_scene,
    render,
)

from relafford_drake.graph import PerceptionState, TrackerState
from relafford_drake.knowledge import resolve_topology
from relafford_drake.perception.relational import build_relational_graph
from relafford_drake.perception.segmentation import LabelImageSegmenter
from relafford_drake.systems.pose_tracker import PoseTracker

try:  # the pipeline's settings move out of scenes/ in the station refactor
    from relafford_drake.config import TrackerConfig
except ImportError:
    from relafford_drake.scenes.scenario import TrackerConfig

TAKES_CONFIG = "config" in inspect.signature(PoseTracker.__init__).parameters
SHIFT = np.array([0.0, 0.03, 0.0])  # the object knocked 3 cm sideways


def make_tracker(calib, segmenter, **settings) -> PoseTracker:
    """``PoseTracker(calibration, segmenter, config=TrackerConfig(...))``, or the keyword
    settings of the constructor before the refactor."""
    if TAKES_CONFIG:
        return PoseTracker(calib, segmenter, config=TrackerConfig(**settings))
    return PoseTracker(calib, segmenter, **settings)


@pytest.fixture(scope="module")
def calib():
    return calibration()


@pytest.fixture(scope="module")
def segmenter():
    return LabelImageSegmenter(PART_LABELS)


def perceive(calib, segmenter, boxes) -> PerceptionState:
    """The relational graph of one synthetic frame, as the PerceptionSystem publishes it."""
    depth, label = render(boxes, calib)
    topology = resolve_topology("open the microwave door")[0]
    graph = build_relational_graph(
        topology, segmenter, None, depth, label, calib.intrinsics(), calib.X_PC
    )
    return PerceptionState(graph=graph, attempts=1)


def new_context(tracker: PoseTracker, perception: PerceptionState):
    context = tracker.CreateDefaultContext()
    tracker.GetInputPort("perception").FixValue(context, perception)
    tracker.GetInputPort("X_WE_measured").FixValue(context, RigidTransform())
    tracker.GetInputPort("vacuum").FixValue(context, [0.0])
    return context


def step(tracker, context, calib, t, boxes, vacuum=0.0, X_WE=None) -> TrackerState:
    """One tracker update at time ``t`` on the frame of ``boxes``."""
    context.SetTime(t)
    _, depth, label = drake_images(*render(boxes, calib))
    tracker.GetInputPort("depth_image_32f").FixValue(context, depth)
    tracker.GetInputPort("label_image").FixValue(context, label)
    tracker.GetInputPort("vacuum").FixValue(context, [vacuum])
    if X_WE is not None:
        tracker.GetInputPort("X_WE_measured").FixValue(context, X_WE)
    tracker.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
    return tracker.GetOutputPort("tracked_poses").Eval(context)


def motion(X_WA: RigidTransform, X_WA0: RigidTransform) -> tuple[np.ndarray, float]:
    """Translation and rotation angle (rad) of ``X_WA`` relative to ``X_WA0``, in world."""
    d = X_WA.translation() - X_WA0.translation()
    angle = (X_WA0.rotation().inverse() @ X_WA.rotation()).ToAngleAxis().angle()
    return d, abs(angle)


@pytest.fixture(scope="module")
def perception(calib, segmenter):
    return perceive(calib, segmenter, microwave_scene())


def test_first_frame_registers_and_a_knocked_anchor_is_followed(calib, segmenter, perception):
    graph = perception.graph
    tracker = make_tracker(calib, segmenter)
    context = new_context(tracker, perception)
    assert tracker.GetOutputPort("tracked_poses").Eval(context).poses is None

    s0 = step(tracker, context, calib, 0.0, microwave_scene())
    assert s0.poses.anchor_visible and s0.poses.primary_visible and not s0.lost
    d, angle = motion(s0.poses.X_WA, graph.X_WA)
    assert np.linalg.norm(d) < 2e-3 and angle < np.radians(0.5)
    assert s0.poses.anchor_rmse < 5e-3

    s1 = step(tracker, context, calib, 0.1, microwave_scene(offset=SHIFT))
    assert s1.poses.anchor_visible and not s1.lost and s1.poses.time == pytest.approx(0.1)
    d, angle = motion(s1.poses.X_WA, graph.X_WA)
    assert np.linalg.norm(d - SHIFT) < 5e-3, d
    assert angle < np.radians(1.0)
    # The handle went with it: its pose is either registered to the knock or, when its ICP
    # is rejected, held where it was and reported unseen, never a diverged fit.
    d_P, _ = motion(s1.poses.X_WP, graph.X_WP)
    if s1.poses.primary_visible:
        assert np.linalg.norm(d_P - SHIFT) < 0.01, d_P
    else:
        assert s1.poses.X_WP.IsNearlyEqualTo(s0.poses.X_WP, 1e-9)


@pytest.mark.xfail(
    strict=True,
    reason="the handle's ICP (8 mm voxels, normals over 24 mm, on a 2 x 3 x 16 cm bar) is "
    "rejected (fitness 0) for any sideways motion of 5 mm or more; pushed back it registers",
)
@pytest.mark.parametrize("shift", [0.01, 0.03])
def test_a_knocked_handle_is_registered_where_it_went(calib, segmenter, perception, shift):
    tracker = make_tracker(calib, segmenter)
    context = new_context(tracker, perception)
    step(tracker, context, calib, 0.0, microwave_scene())
    moved = np.array([0.0, shift, 0.0])
    s1 = step(tracker, context, calib, 0.1, microwave_scene(offset=moved))
    d_P, _ = motion(s1.poses.X_WP, perception.graph.X_WP)
    assert s1.poses.primary_visible
    assert np.linalg.norm(d_P - moved) < 5e-3, d_P


def test_anchor_without_points_is_lost_after_lost_after(calib, segmenter, perception):
    tracker = make_tracker(calib, segmenter, lost_after=0.5)
    context = new_context(tracker, perception)
    s0 = step(tracker, context, calib, 0.0, microwave_scene())
    assert s0.poses.anchor_visible
    hidden = microwave_scene(with_body=False)
    s = step(tracker, context, calib, 0.1, hidden)
    assert not s.poses.anchor_visible and not s.lost
    # Unseen, the anchor stays where it was last registered.
    assert s.poses.X_WA.IsNearlyEqualTo(s0.poses.X_WA, 1e-9)
    assert not step(tracker, context, calib, 0.4, hidden).lost  # unseen 0.3 s < 0.5 s
    assert step(tracker, context, calib, 0.7, hidden).lost  # unseen 0.6 s
    # Seen again, it is found again.
    back = step(tracker, context, calib, 0.8, microwave_scene())
    assert back.poses.anchor_visible and not back.lost and back.anchor_lost_since is None


def test_an_implausible_jump_is_not_taken_as_a_pose(calib, segmenter, perception):
    # The 3 cm knock is followed with the default gate (the first test); with the gate at
    # 2 cm a frame the same registration counts as a jump: not taken, the anchor unseen and
    # held where it was, lost only after ``lost_after``.
    tracker = make_tracker(calib, segmenter, max_jump=0.02, lost_after=0.5)
    context = new_context(tracker, perception)
    s0 = step(tracker, context, calib, 0.0, microwave_scene())
    assert s0.poses.anchor_visible
    s1 = step(tracker, context, calib, 0.1, microwave_scene(offset=SHIFT))
    assert not s1.poses.anchor_visible and not s1.lost
    assert s1.poses.X_WA.IsNearlyEqualTo(s0.poses.X_WA, 1e-9)
    assert step(tracker, context, calib, 0.7, microwave_scene(offset=SHIFT)).lost


def test_plausible_step_bounds_the_centre_s_motion_and_the_turn():
    from pydrake.math import RollPitchYaw

    from relafford_drake.perception.tracking import plausible_step

    c = np.array([0.7, 0.0, 0.2])
    still = RigidTransform()
    assert plausible_step(still, RigidTransform([0.05, 0, 0]), c, 0.12, 30.0)
    assert not plausible_step(still, RigidTransform([0.15, 0, 0]), c, 0.12, 30.0)
    # A turn about the centre moves it nowhere, but is bounded by the angle.
    about = lambda yaw: (  # noqa: E731
        RigidTransform(c) @ RigidTransform(RollPitchYaw(0, 0, yaw), [0, 0, 0]) @ RigidTransform(-c)
    )
    assert plausible_step(still, about(np.radians(20)), c, 0.12, 30.0)
    assert not plausible_step(still, about(np.radians(40)), c, 0.12, 30.0)
    # Relative to the last pose, not the first.
    assert plausible_step(RigidTransform([0.2, 0, 0]), RigidTransform([0.25, 0, 0]), c, 0.12, 30)


def test_held_primary_follows_the_hand_by_the_grasp_offset(calib, segmenter, perception):
    tracker = make_tracker(calib, segmenter)
    context = new_context(tracker, perception)
    X_WE0 = perception.graph.X_WG
    s0 = step(tracker, context, calib, 0.0, microwave_scene(), X_WE=X_WE0)
    X_WP0 = s0.poses.X_WP
    # Sealed: the offset hand → part is captured from the last tracked part pose.
    s1 = step(tracker, context, calib, 0.1, microwave_scene(), vacuum=1.0, X_WE=X_WE0)
    assert s1.X_EP.IsNearlyEqualTo(X_WE0.inverse() @ X_WP0, 1e-9)
    assert s1.poses.X_WP.IsNearlyEqualTo(X_WP0, 1e-9)
    assert not s1.poses.primary_visible
    # The hand moves (the camera's view of the handle does not matter while it is held).
    X_WE1 = X_WE0 @ RigidTransform(RotationMatrix.MakeXRotation(0.4), [0.02, -0.03, 0.05])
    s2 = step(tracker, context, calib, 0.2, microwave_scene(), vacuum=1.0, X_WE=X_WE1)
    assert s2.poses.X_WP.IsNearlyEqualTo(X_WE1 @ X_WE0.inverse() @ X_WP0, 1e-9)
    assert s2.X_EP.IsNearlyEqualTo(s1.X_EP, 1e-12)
    # The anchor is still registered from the images meanwhile.
    assert s2.poses.anchor_visible
    # Released: the offset is dropped.
    assert step(tracker, context, calib, 0.3, microwave_scene(), X_WE=X_WE1).X_EP is None


def test_two_contexts_of_one_tracker_track_independently(calib, segmenter, perception):
    # Another microwave (in another episode), on a 12 cm stand and further to the side.
    other_place = np.array([-0.05, 0.12, 0.12])
    perception_b = perceive(calib, segmenter, microwave_scene(offset=other_place))
    tracker = make_tracker(calib, segmenter)
    a, b = new_context(tracker, perception), new_context(tracker, perception_b)
    shift_a = np.array([0.02, 0.0, 0.0])  # pushed back
    # Interleaved updates, each context on its own object.
    step(tracker, a, calib, 0.0, microwave_scene())
    step(tracker, b, calib, 0.0, microwave_scene(offset=other_place))
    sb = step(tracker, b, calib, 0.1, microwave_scene(offset=other_place + SHIFT))
    sa = step(tracker, a, calib, 0.1, microwave_scene(offset=shift_a))
    d_a, _ = motion(sa.poses.X_WA, perception.graph.X_WA)
    d_b, _ = motion(sb.poses.X_WA, perception_b.graph.X_WA)
    assert sa.poses.anchor_visible and sb.poses.anchor_visible
    assert np.linalg.norm(d_a - shift_a) < 5e-3, d_a
    assert np.linalg.norm(d_b - SHIFT) < 5e-3, d_b
    # And context a's next update still starts from a's own estimate.
    sa2 = step(tracker, a, calib, 0.2, microwave_scene(offset=shift_a))
    assert np.linalg.norm(motion(sa2.poses.X_WA, perception.graph.X_WA)[0] - shift_a) < 5e-3


@pytest.mark.skipif(not TAKES_CONFIG, reason="PoseTracker takes no TrackerConfig yet")
def test_anchor_free_ablation_keeps_the_first_anchor_pose(calib, segmenter, perception):
    tracker = make_tracker(calib, segmenter, track_anchor=False)
    context = new_context(tracker, perception)
    s0 = step(tracker, context, calib, 0.0, microwave_scene())
    s1 = step(tracker, context, calib, 0.1, microwave_scene(offset=SHIFT))
    d, angle = motion(s0.poses.X_WA, perception.graph.X_WA)
    assert np.linalg.norm(d) < 2e-3 and angle < np.radians(0.5)
    assert s1.poses.X_WA.IsNearlyEqualTo(s0.poses.X_WA, 1e-9)  # the 3 cm knock is ignored


def test_revealed_surfaces_do_not_drag_the_registration():
    """A laptop's base seen first around its closed lid: a 4 cm rim strip of its top and its
    1.5 cm front face. Opening the lid reveals the keyboard, 5 mm below the rim, behind the
    strip. The registration must stay put: with the current points as the ICP source the
    keyboard points pulled the base's pose over by 20°; with the template as source they
    are never matched."""
    from relafford_drake.perception.tracking import TemplateTracker

    rng = np.random.default_rng(0)
    n = 3000
    rim = np.column_stack([rng.uniform(0.0, 0.04, n), rng.uniform(-0.17, 0.17, n), np.zeros(n)])
    front = np.column_stack([np.zeros(n), rng.uniform(-0.17, 0.17, n), rng.uniform(-0.015, 0.0, n)])
    template = np.vstack([rim, front])
    keyboard = np.column_stack(
        [rng.uniform(0.045, 0.20, 4 * n), rng.uniform(-0.15, 0.15, 4 * n), np.full(4 * n, -0.005)]
    )
    tracker = TemplateTracker(template)
    reg = tracker.register(np.vstack([template, keyboard]), RigidTransform())
    angle = np.degrees(reg.T.rotation().ToAngleAxis().angle())
    assert angle < 0.5 and np.linalg.norm(reg.T.translation()) < 0.005
    # ... and a real motion of the base is still found.
    moved = RigidTransform(RotationMatrix.MakeZRotation(0.05), [0.02, -0.01, 0.0])
    reg = tracker.register(moved.multiply(np.vstack([template, keyboard]).T).T, RigidTransform())
    assert np.linalg.norm(reg.T.translation() - moved.translation()) < 0.005


class _FirstFrameOnly:
    """A segmenter that segments the first frame only (as the geometric one does): the
    tracker must not ask it again."""

    segments_every_frame = False

    def mask(self, *args, **kwargs):
        raise AssertionError("the tracker asked a first-frame-only segmenter for a mask")


def test_without_per_frame_masks_the_anchor_is_cropped_by_its_prediction(calib, perception):
    tracker = make_tracker(calib, _FirstFrameOnly())
    context = new_context(tracker, perception)
    far_hand = RigidTransform([0.0, -1.0, 2.0])  # the hand well away from the object
    s0 = step(tracker, context, calib, 0.0, microwave_scene(), X_WE=far_hand)
    s1 = step(tracker, context, calib, 0.1, microwave_scene(offset=SHIFT), X_WE=far_hand)
    assert s1.poses.anchor_visible and not s1.lost
    d, angle = motion(s1.poses.X_WA, perception.graph.X_WA)
    assert np.linalg.norm(d - SHIFT) < 5e-3, d
    # Never held, the handle goes with the body (by the same rigid motion).
    T_A = s1.poses.X_WA @ perception.graph.X_WA.inverse()
    assert s1.poses.X_WP.IsNearlyEqualTo(T_A @ perception.graph.X_WP, 1e-9)
    assert s0.poses.anchor_visible


def test_points_near_the_hand_are_not_the_part():
    from relafford_drake.perception.tracking import hand_exclusion

    X_WE = RigidTransform([0.5, 0.0, 0.5])  # approach axis +z: the arm is behind, at -z
    inside = hand_exclusion(X_WE, radius=0.05, reach=0.3)
    pts = np.array(
        [[0.5, 0.0, 0.5], [0.5, 0.0, 0.3], [0.5, 0.04, 0.25], [0.5, 0.0, 0.6], [0.5, 0.1, 0.4]]
    )
    assert inside(pts).tolist() == [True, True, True, False, False]


def test_depth_to_points_in_a_window_is_the_masked_whole_image():
    """The tracker back-projects only the predicted template's image box: the same points,
    in the same order, as masking the whole image to that box."""
    from pydrake.math import RollPitchYaw

    from relafford_drake.perception.pointcloud import depth_to_points

    rng = np.random.default_rng(0)
    depth = rng.uniform(0.3, 2.0, (48, 64)).astype(np.float32)
    depth[rng.random(depth.shape) < 0.1] = 0.0
    depth[3, 4] = np.inf
    K = np.array([[50.0, 0, 32], [0, 50.0, 24], [0, 0, 1]])
    X_WC = RigidTransform(RollPitchYaw(0.1, 0.2, 0.3), [1.0, 2.0, 3.0])
    box = np.zeros(depth.shape, bool)
    box[5:30, 10:40] = True
    mask = rng.random(depth.shape) < 0.5
    whole = depth_to_points(depth, K, X_WC, mask & box)
    assert len(whole) > 100
    assert np.array_equal(whole, depth_to_points(depth, K, X_WC, mask, window=(5, 30, 10, 40)))


def _held_run(calib, segmenter, perception, handle_goes_with_hand: bool):
    """Seal at the handle, then pull the hand 6 cm towards the robot over three frames; the
    handle goes with it, or stays (the cup holds something else)."""
    tracker = make_tracker(calib, segmenter)
    context = new_context(tracker, perception)
    graph = perception.graph
    X_WE0 = RigidTransform(graph.X_WG.rotation(), graph.X_WG.translation())
    step(tracker, context, calib, 0.0, microwave_scene(), vacuum=0.0, X_WE=X_WE0)
    states = []
    for k, dx in enumerate((0.0, 0.03, 0.06, 0.06)):
        floor, body, handle = microwave_scene()
        if handle_goes_with_hand:
            handle = handle.moved([-dx, 0.0, 0.0])
        X_WE = RigidTransform([-dx, 0.0, 0.0]) @ X_WE0
        states.append(
            step(tracker, context, calib, 0.1 * (k + 1), [floor, body, handle], 1.0, X_WE)
        )
    return graph, states


def test_a_held_part_that_moves_with_the_hand_is_believed(calib, segmenter, perception):
    graph, states = _held_run(calib, segmenter, perception, handle_goes_with_hand=True)
    assert states[0].held_follows is None  # the hand has not moved yet
    assert states[-1].held_follows is True
    d, _ = motion(states[-1].poses.X_WP, graph.X_WP)
    assert np.allclose(d, [-0.06, 0.0, 0.0], atol=1e-6)


def test_a_held_part_that_stays_where_it_was_is_seen_to_stay(calib, segmenter, perception):
    """A vacuum reading says the cup sealed on something; the frame says on what."""
    graph, states = _held_run(calib, segmenter, perception, handle_goes_with_hand=False)
    assert states[-1].held_follows is False
    d, _ = motion(states[-1].poses.X_WP, graph.X_WP)
    assert np.linalg.norm(d) < 1e-6  # reported where it stayed, not in the hand


def test_a_mask_that_merged_a_static_surface_is_judged_around_the_seal(
    calib, segmenter, perception
):
    """The primary's mask also holds a stretch of the body's front far from the handle (a
    sash merged with its frame's coplanar front): that stays put as the handle leaves with the
    hand, and must not outvote the points around the seal."""
    import dataclasses

    body = _body_template(calib)
    far = body[(body[:, 0] < BODY_LO[0] + 1e-3) & (body[:, 1] > 0.05)]  # > 20 cm from the cup
    graph = perception.graph
    primary = dataclasses.replace(graph.primary, points_W=np.vstack([graph.primary.points_W, far]))
    assert len(far) > 3 * len(graph.primary.points_W)
    merged = PerceptionState(graph=dataclasses.replace(graph, primary=primary), attempts=1)
    _, states = _held_run(calib, segmenter, merged, handle_goes_with_hand=True)
    assert states[-1].held_follows is True
    _, states = _held_run(calib, segmenter, merged, handle_goes_with_hand=False)
    assert states[-1].held_follows is False


def _body_template(calib):
    from relafford_drake.perception.pointcloud import depth_to_points

    depth, label = render(microwave_scene(), calib)
    return depth_to_points(depth, calib.intrinsics(), calib.X_PC, mask=label == BODY_LABEL)


def _slab_before_the_body(calib):
    """A slab halfway between the camera and the body, across the whole body's image, and
    points → whether they are inside it (the robot's self-filter, standing in for the arm)."""
    from synthetic_rgbd import Box

    c, o = 0.5 * (BODY_LO + BODY_HI), calib.X_PC.translation()
    mid = o + 0.5 * (c - o)
    slab = Box(mid - [0.15, 0.4, 0.4], mid + [0.15, 0.4, 0.4], 9)

    def inside_slab(p):
        return np.all((p >= slab.lo - 1e-3) & (p <= slab.hi + 1e-3), axis=1)

    return slab, inside_slab


def _nothing(p):
    return np.zeros(len(p), bool)


def test_an_anchor_behind_the_arm_is_hidden_in_place_and_one_that_left_is_gone(calib):

    from relafford_drake.perception.tracking import hidden_in_place

    template, K, X_WC = _body_template(calib), calib.intrinsics(), calib.X_PC
    slab, inside_slab = _slab_before_the_body(calib)

    def frame(boxes):
        return render(boxes, calib)[0]

    same = RigidTransform()
    # Seen where it was.
    assert hidden_in_place(frame(microwave_scene()), K, X_WC, template, same, occluders=_nothing)
    # Behind a surface known to be the robot (its joints): hidden, not lost.
    behind = frame([*microwave_scene(), slab])
    assert hidden_in_place(behind, K, X_WC, template, same, occluders=inside_slab)
    # The same surface unexplained (the part itself, moved towards the camera): gone.
    assert not hidden_in_place(behind, K, X_WC, template, same, occluders=_nothing)
    # Free space where it was (the body left): gone.
    gone = frame(microwave_scene(with_body=False))
    assert not hidden_in_place(gone, K, X_WC, template, same, occluders=inside_slab)


def test_an_anchor_hidden_by_the_hand_is_not_lost(calib, segmenter, perception):
    # The anchor is never registered (it needs more points than there are); with the hand
    # (its capsule, from the robot's own joints) over the whole body it is hidden where it
    # was, not lost; the same frames with the hand elsewhere, the surface in front is not
    # explained, and it is lost.
    from synthetic_rgbd import Box

    tracker = make_tracker(calib, segmenter, lost_after=0.5, min_anchor_points=10**7)
    context = new_context(tracker, perception)
    o = calib.X_PC.translation()
    c = 0.5 * (BODY_LO + BODY_HI)
    z = (c - o) / np.linalg.norm(c - o)
    near = o + 0.15 * (c - o)
    slab = Box(near - [0.03, 0.06, 0.06], near + [0.03, 0.06, 0.06], 9)
    # The end effector just past the slab, its approach axis (z) away from the camera: the
    # capsule behind it covers the slab.
    X_WE = RigidTransform(RotationMatrix.MakeFromOneVector(z, 2), near + 0.05 * z)
    scene = [*microwave_scene(), slab]
    for t in (0.0, 0.3, 0.6, 0.9):
        s = step(tracker, context, calib, t, scene, X_WE=X_WE)
        assert not s.poses.anchor_visible and not s.lost
    far = RigidTransform(RotationMatrix.MakeFromOneVector(z, 2), c + 0.5 * z)
    for t in (1.2, 1.5, 1.8):
        s = step(tracker, context, calib, t, scene, X_WE=far)
    assert s.lost


def _closed_laptop(offset=(0.0, 0.0, 0.0)):
    """The floor and a closed laptop: its base (the anchor, labelled as the body) under a lid
    (the primary, labelled as the handle) that covers all but a 1 cm strip of it."""
    from synthetic_rgbd import FLOOR_LABEL, Box

    floor = Box(np.array([-2.0, -2.0, -0.05]), np.array([3.0, 2.0, 0.0]), FLOOR_LABEL)
    base = Box(np.array([0.60, -0.17, 0.0]), np.array([0.90, 0.17, 0.010]), BODY_LABEL)
    lid = Box(np.array([0.603, -0.167, 0.010]), np.array([0.90, 0.167, 0.020]), 2)
    return [floor, base.moved(offset), lid.moved(offset)]


def _closed_laptop_graph(calib):
    """The relational graph of ``_closed_laptop``'s frame, from the label image."""
    depth, label = render(_closed_laptop(), calib)
    topology = resolve_topology("open the microwave door")[0]
    return build_relational_graph(
        topology,
        LabelImageSegmenter(PART_LABELS),
        None,
        depth,
        label,
        calib.intrinsics(),
        calib.X_PC,
    )


def test_a_part_never_held_is_registered_with_its_anchor_as_one_body(calib):
    """A closed laptop: the lid (primary) covers its base (anchor) but for a 1 cm strip of the
    base's front and side faces. Alone, that strip leaves the turn about its length to the
    noise (on a real laptop ICP rolled it 25-90 deg per frame while the hand came); cropped by
    prediction and never held, the lid moves with its base, and the two registered as one
    body keep still on 20 noisy frames of a still object."""
    depth, label = render(_closed_laptop(), calib)
    graph = _closed_laptop_graph(calib)
    assert len(graph.anchor.points_W) < len(graph.primary.points_W) / 5  # a strip
    tracker = make_tracker(calib, _FirstFrameOnly())
    context = new_context(tracker, PerceptionState(graph=graph, attempts=1))
    tracker.GetInputPort("X_WE_measured").FixValue(context, RigidTransform([0.0, -1.0, 2.0]))
    rng = np.random.default_rng(0)
    worst = 0.0
    for k in range(20):
        context.SetTime(0.1 * k)
        noisy = depth + rng.normal(0.0, 0.003, depth.shape).astype(np.float32)
        _, depth_image, label_image = drake_images(noisy, label)
        tracker.GetInputPort("depth_image_32f").FixValue(context, depth_image)
        tracker.GetInputPort("label_image").FixValue(context, label_image)
        tracker.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
        poses = tracker.GetOutputPort("tracked_poses").Eval(context).poses
        d, angle = motion(poses.X_WA, graph.X_WA)
        worst = max(worst, np.degrees(angle))
        assert np.linalg.norm(d) < 0.005, (k, d)
    assert worst < 1.0, worst  # the strip alone: 2.2 deg


def test_what_the_robot_hides_is_left_out_of_the_registration(calib):
    """Template points the robot keeps the camera from seeing (on it, or behind it on their
    pixel) are left out of the fit; a point behind a nearer surface that is not the robot
    counts as seen (that surface may be the part, moved towards the camera). Left in, the
    hidden half of a template matched what lay under the hand and pulled the pose there."""

    from relafford_drake.perception.tracking import TemplateTracker, hidden_by

    template, K, X_WC = _body_template(calib), calib.intrinsics(), calib.X_PC
    slab, inside_slab = _slab_before_the_body(calib)
    behind = render([*microwave_scene(), slab], calib)[0]
    assert hidden_by(behind, K, X_WC, inside_slab)(template).all()
    assert not hidden_by(behind, K, X_WC, _nothing)(template).any()
    in_view = render(microwave_scene(), calib)[0]
    assert not hidden_by(in_view, K, X_WC, inside_slab)(template).any()
    assert hidden_by(in_view, K, X_WC, lambda p: p[:, 1] > 0.0)(template).any()

    # Two patches of one plane; the frame shows the first where it was and, where the
    # second was, a surface 2 cm above it (what the hand holds down, say).
    rng = np.random.default_rng(0)
    a = np.column_stack([rng.uniform(0.0, 0.1, 2000), rng.uniform(0.0, 0.1, 2000), np.zeros(2000)])
    b = a + [0.2, 0.0, 0.0]
    tracker = TemplateTracker(np.vstack([a, b]))
    frame = np.vstack([a, b + [0.0, 0.0, 0.02]])
    pulled = tracker.register(frame, RigidTransform())
    assert abs(pulled.T.translation()[2]) > 0.003  # half way up, and tilted
    kept = tracker.register(frame, RigidTransform(), expected=lambda p: p[:, 0] < 0.15)
    assert np.linalg.norm(kept.T.translation()) < 1e-3


@pytest.mark.parametrize("hidden_fraction", [0.3, 0.7])
def test_before_the_hold_an_object_the_robot_mostly_hides_keeps_its_pose(calib, hidden_fraction):
    """Never held, a closed laptop is registered whole, and only while the robot leaves at
    least half of it in view (``min_seen_before_hold``): with 70% of it behind the arm, a
    frame that shows it 3 cm away keeps the last pose (unseen, not lost); with 30%, the knock
    is followed."""
    graph = _closed_laptop_graph(calib)
    tracker = make_tracker(calib, _FirstFrameOnly())
    context = new_context(tracker, PerceptionState(graph=graph, attempts=1))
    far_hand = RigidTransform([0.0, -1.0, 2.0])
    s0 = step(tracker, context, calib, 0.0, _closed_laptop(), X_WE=far_hand)
    y_cut = 0.17 - hidden_fraction * 0.34
    # The robot's self-filter (from its joints) says the points beyond y_cut are on the arm.
    tracker._exclusion = lambda context, X_WE: lambda p: p[:, 1] > y_cut
    s1 = step(tracker, context, calib, 0.1, _closed_laptop(offset=SHIFT), X_WE=far_hand)
    assert not s1.lost
    if hidden_fraction > 0.5:
        assert not s1.poses.anchor_visible
        assert s1.poses.X_WA.IsNearlyEqualTo(s0.poses.X_WA, 1e-9)
    else:
        assert s1.poses.anchor_visible
        d, _ = motion(s1.poses.X_WA, graph.X_WA)
        assert np.linalg.norm(d - SHIFT) < 5e-3, d


def test_a_thin_strip_is_not_rolled_about_its_length():
    """A strip 30 x 1 x 0.5 cm (a closed laptop's base as the camera sees it): a turn about
    its length moves its points by no more than its thickness, so ICP's turn that way is not
    taken (a weak turn, remapped out); a slide across it is."""
    from pydrake.math import RollPitchYaw

    from relafford_drake.perception.tracking import TemplateTracker

    rng = np.random.default_rng(0)
    n = 3000
    front = np.column_stack([np.zeros(n), rng.uniform(-0.15, 0.15, n), rng.uniform(0, 0.01, n)])
    top = np.column_stack([rng.uniform(0, 0.005, n), rng.uniform(-0.15, 0.15, n), np.full(n, 0.01)])
    tracker = TemplateTracker(np.vstack([front, top]))
    assert any(np.linalg.norm(w[:3]) > 0.7 for w in tracker._weak[2])  # the roll is weak
    rolled = RigidTransform(RollPitchYaw(0.0, 0.5, 0.0), [0.0, 0.0, 0.0])
    step = RigidTransform([0.01, 0.0, 0.0]) @ rolled  # a 1 cm slide and a 29 deg roll
    T = tracker._without_weak_turns(RigidTransform(), step)
    c = tracker.centre
    assert np.degrees(T.rotation().ToAngleAxis().angle()) < 1.0
    moved = (T @ c) - c
    assert abs(moved[0] - ((step @ c) - c)[0]) < 1e-3
