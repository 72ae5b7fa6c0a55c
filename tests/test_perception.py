"""Perception on synthetic data (nothing rendered)."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from relafford_drake.errors import PerceptionError
from relafford_drake.graph import AxisRule, JointType
from relafford_drake.kinematics.axis_rules import estimate_axes, estimate_axis
from relafford_drake.perception.parts import (
    grasp_pose,
    min_area_rectangle,
    observe_anchor,
    observe_part,
    principal_axis,
    support_aligned_box,
)
from relafford_drake.perception.pointcloud import depth_to_points
from relafford_drake.perception.segmentation import LabelImageSegmenter, instance_masks
from relafford_drake.perception.tracking import TemplateTracker

rng = np.random.default_rng(3)


def box_surface(size, X_WB, n=4000, faces=(0, 1, 2, 3, 4, 5)):
    """Points on the chosen faces (+x,-x,+y,-y,+z,-z) of a box."""
    pts = []
    half = np.asarray(size) / 2
    for f in faces:
        k, s = f // 2, 1 - 2 * (f % 2)
        p = rng.uniform(-half, half, (n // len(faces), 3))
        p[:, k] = s * half[k]
        pts.append(p)
    P = np.vstack(pts)
    return P @ X_WB.rotation().matrix().T + X_WB.translation()


def test_depth_back_projection_of_a_plane():
    K = np.array([[500.0, 0, 32], [0, 500.0, 24], [0, 0, 1]])
    depth = np.full((48, 64), 2.0, np.float32)
    depth[0, 0] = np.inf  # nothing hit: dropped
    pts = depth_to_points(depth, K, RigidTransform([0, 0, 1.0]))
    assert len(pts) == 48 * 64 - 1
    assert np.allclose(pts[:, 2], 3.0)
    # Pixel (u, v) = (cx, cy) lies on the optical axis.
    mask = np.zeros_like(depth, bool)
    mask[24, 32] = True
    assert np.allclose(depth_to_points(depth, K, RigidTransform(), mask), [[0, 0, 2.0]])


def test_min_area_rectangle_recovers_rotated_footprint():
    yaw = 0.4
    box = box_surface((0.4, 0.2, 0.3), RigidTransform(RollPitchYaw(0, 0, yaw), [1, 2, 0.15]))
    centre, ext, found = min_area_rectangle(box[:, :2])
    assert np.allclose(centre, [1, 2], atol=2e-3)
    assert np.allclose(sorted(ext), [0.2, 0.4], atol=4e-3)
    assert abs(np.sin(2 * (found - yaw))) < 0.02  # axes agree up to a quarter turn


def test_segmenter_matches_names_and_words():
    seg = LabelImageSegmenter({"door handle": (5,), "microwave body": (3, 4)})
    label = np.array([[3, 4], [5, 9]])
    assert seg.mask("microwave body", None, label).tolist() == [[True, True], [False, False]]
    assert seg.resolve("handle") == "door handle"
    assert not seg.mask("wheel", None, label).any()


def test_observe_part_needs_points():
    with pytest.raises(PerceptionError, match="not found"):
        observe_part("door handle", np.zeros((3, 3)))


def microwave_like(hinge_side: float):
    """Anchor body facing -x (towards a robot at the origin) and a vertical handle bar."""
    X_WO = RigidTransform(RollPitchYaw(0, 0, np.pi + 0.1), [0.8, 0.05, 0.0])
    body = box_surface((0.36, 0.48, 0.28), X_WO @ RigidTransform([0, 0, 0.14]), faces=(0, 2, 3, 4))
    handle_centre = X_WO @ np.array([0.18 + 0.05, -hinge_side * 0.2, 0.14])
    handle = box_surface(
        (0.02, 0.02, 0.16), RigidTransform(X_WO.rotation(), handle_centre), 600, faces=(0, 2, 3)
    )
    hinge_point = X_WO @ np.array([0.18, hinge_side * 0.24, 0.14])
    return X_WO, body, handle, hinge_point


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_far_edge_rule_finds_the_hinge(side):
    X_WO, body, handle, hinge_point = microwave_like(side)
    primary = observe_part("door handle", handle)
    anchor = observe_anchor("microwave body", body, primary)
    axis, others = estimate_axes(AxisRule.FAR_EDGE_OF_FRONT, primary, anchor, JointType.REVOLUTE)
    assert others == ()  # the handle's place decided the side
    u_W = anchor.X_WB.rotation() @ axis.u_A
    p_W = anchor.X_WB @ axis.p_A
    # The hinge line is vertical, on the far edge of the front face, signed so +q opens.
    assert abs(abs(u_W[2]) - 1.0) < 1e-6
    assert np.linalg.norm(np.cross(p_W - hinge_point, u_W)) < 0.01
    front_normal_W = X_WO.rotation().matrix()[:, 0]
    c = primary.X_WB.translation()
    assert np.cross(u_W, c - p_W) @ front_normal_W > 0
    # The grasp approaches along the front normal, onto the handle's outer face.
    X_WG = grasp_pose(primary, anchor.X_WB.rotation().matrix()[:, 0])
    assert X_WG.rotation().matrix()[:, 2] @ front_normal_W < -0.99
    assert abs((X_WG.translation() - handle_centre_of(handle)) @ front_normal_W - 0.01) < 3e-3


def handle_centre_of(points):
    return 0.5 * (points.min(axis=0) + points.max(axis=0))


def test_front_normal_rule_is_prismatic_pull_direction():
    X_WO, body, handle, _ = microwave_like(1.0)
    primary = observe_part("drawer handle", handle)
    anchor = observe_anchor("cabinet body", body, primary)
    axis = estimate_axis(AxisRule.FRONT_NORMAL, primary, anchor, JointType.PRISMATIC)
    u_W = anchor.X_WB.rotation() @ axis.u_A
    assert u_W @ X_WO.rotation().matrix()[:, 0] > 0.999


def test_shared_edge_rule_for_a_lid():
    base_pose = RigidTransform([0.6, 0.0, 0.05])
    base = box_surface((0.3, 0.4, 0.1), base_pose, faces=(0, 1, 2, 3, 4))
    # A lid standing up along the base's -x edge (an open laptop screen).
    lid = box_surface((0.01, 0.4, 0.25), RigidTransform([0.45, 0.0, 0.225]), 1500)
    primary = observe_part("screen", lid)
    anchor = observe_anchor("base", base, primary)
    axis = estimate_axis(AxisRule.SHARED_EDGE, primary, anchor, JointType.REVOLUTE)
    u_W = anchor.X_WB.rotation() @ axis.u_A
    p_W = anchor.X_WB @ axis.p_A
    assert abs(abs(u_W[1]) - 1.0) < 1e-6
    assert abs(p_W[0] - 0.45) < 0.01 and abs(p_W[2] - 0.1) < 0.01


def test_principal_axis_sign_convention():
    bar = np.column_stack([np.zeros(50), np.zeros(50), np.linspace(0, 1, 50)])
    assert principal_axis(bar)[2] > 0.99
    level = np.column_stack([np.zeros(50), -np.linspace(0, 1, 50), np.zeros(50)])
    assert principal_axis(level)[1] > 0.99


def test_gravity_box_extends_to_floor():
    pts = box_surface((0.2, 0.2, 0.2), RigidTransform([0, 0, 0.3]), faces=(4,))
    box = support_aligned_box(pts, floor=0.0)
    assert abs(box.extents[2] - 0.4) < 1e-9


def test_icp_tracker_recovers_a_small_motion():
    body = box_surface((0.36, 0.48, 0.28), RigidTransform([0.8, 0.0, 0.14]), 6000, (0, 2, 4))
    tracker = TemplateTracker(body)
    T_true = RigidTransform(RotationMatrix.MakeZRotation(0.05), [0.03, -0.02, 0.0])
    moved = body @ T_true.rotation().matrix().T + T_true.translation()
    reg = tracker.register(moved, RigidTransform())
    assert np.linalg.norm(reg.T.translation() - T_true.translation()) < 3e-3
    angle = (reg.T.rotation().inverse() @ T_true.rotation()).ToAngleAxis().angle()
    assert abs(angle) < np.radians(0.5)
    assert reg.rmse < 5e-3


def test_icp_tracker_captures_a_fast_knock():
    body = box_surface((0.36, 0.48, 0.28), RigidTransform([0.8, 0.0, 0.14]), 6000, (0, 2, 4))
    tracker = TemplateTracker(body)
    T_true = RigidTransform(RotationMatrix.MakeZRotation(0.12), [0.02, 0.07, 0.0])
    moved = body @ T_true.rotation().matrix().T + T_true.translation()
    reg = tracker.register(moved, RigidTransform())
    assert np.linalg.norm(reg.T.translation() - T_true.translation()) < 5e-3
    angle = (reg.T.rotation().inverse() @ T_true.rotation()).ToAngleAxis().angle()
    assert abs(angle) < np.radians(1.0)


def test_shared_edge_rule_for_a_closed_lid_hinges_at_the_back():
    # A box in front of the robot (at the origin) with its lid lying closed on top.
    base = box_surface((0.3, 0.4, 0.2), RigidTransform([0.6, 0.1, 0.1]), faces=(0, 1, 2, 3, 4))
    lid = box_surface((0.3, 0.4, 0.02), RigidTransform([0.6, 0.1, 0.21]), 1500, faces=(0, 1, 4))
    primary = observe_part("lid", lid)
    anchor = observe_anchor("box body", base, primary)
    axis = estimate_axis(AxisRule.SHARED_EDGE, primary, anchor, JointType.REVOLUTE)
    u_W = anchor.X_WB.rotation() @ axis.u_A
    p_W = anchor.X_WB @ axis.p_A
    assert abs(abs(u_W[1]) - 1.0) < 1e-6  # along the back edge
    assert abs(p_W[0] - 0.75) < 0.01 and abs(p_W[2] - 0.2) < 0.015  # the far top edge
    # Opening lifts the front of the lid.
    c = primary.X_WB.translation()
    assert np.cross(u_W, c - p_W)[2] > 0


def test_grasp_alternatives_lie_on_the_face_and_those_far_from_the_hinge_come_first():
    from pydrake.math import RigidTransform, RotationMatrix

    from relafford_drake.graph import OrientedBox, PartObservation
    from relafford_drake.perception.parts import grasp_alternatives

    # A door's front face at x = 0.5 (seen from −x), 40 cm wide in y, 30 cm high; hinge at
    # y = −0.2 (vertical). G: z into the door (+x), x along the long axis (y).
    ys, zs = np.meshgrid(np.linspace(-0.2, 0.2, 41), np.linspace(0.3, 0.6, 31))
    pts = np.column_stack([np.full(ys.size, 0.5), ys.ravel(), zs.ravel()])
    part = PartObservation("door", RigidTransform(), OrientedBox(RigidTransform(), np.ones(3)), pts)
    R = RotationMatrix(np.column_stack([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]]))
    X_WG = RigidTransform(R, [0.5, 0.0, 0.45])
    alts = grasp_alternatives(part, X_WG, (np.array([0.5, -0.2, 0.0]), np.array([0.0, 0, 1])))
    # A fifth in from each end across (y) and up (z); the free edge's first, the hinge's gone.
    p = np.array([X.translation() for X in alts])
    assert len(alts) == 3 and np.allclose(p[:, 0], 0.5)  # on the face
    assert p[0, 1] == pytest.approx(0.108, abs=0.01) and p[0, 2] == pytest.approx(0.45, abs=0.01)
    assert np.allclose(sorted(p[1:, 2]), [0.365, 0.535], atol=0.01) and np.allclose(p[1:, 1], 0.0)
    assert (p[:, 1] > -0.05).all()  # no grasp next to the hinge
    assert all(np.allclose(X.rotation().matrix(), R.matrix()) for X in alts)
    small = PartObservation(
        "knob",
        part.X_WB,
        part.box,
        pts[(np.abs(pts[:, 1]) < 0.015) & (np.abs(pts[:, 2] - 0.45) < 0.015)],
    )
    assert grasp_alternatives(small, X_WG) == ()


def test_segmenter_instances_and_the_panel_a_handle_is_on():
    from relafford_drake.perception.relational import panel_part_name

    seg = LabelImageSegmenter({"door": (3, 4), "door handle": (5,), "fridge body": (6,)})
    label = np.zeros((4, 6), np.int16)
    label[:, :3], label[:, 3:] = 3, 4
    label[1, 1] = 5
    masks = seg.instances("door", None, label)
    assert len(masks) == 2 and masks[0].sum() == 11 and not masks[0][:, 3:].any()
    assert seg.instances("lid", None, label) == []
    assert panel_part_name("door handle") == "door" and panel_part_name("lid") is None
    assert panel_part_name("handle") is None


def test_a_mask_spilling_onto_the_surface_behind_keeps_the_part():
    from relafford_drake.perception.pointcloud import largest_cluster

    rng = np.random.default_rng(0)
    handle = rng.uniform([0.0, 0.0, 0.0], [0.02, 0.15, 0.02], (1200, 3))
    door_ring = rng.uniform([0.04, -0.02, -0.02], [0.041, 0.17, 0.04], (600, 3))  # 2 cm behind
    kept = largest_cluster(np.vstack([handle, door_ring]))
    assert len(kept) == len(handle) and kept[:, 0].max() <= 0.02
    assert len(largest_cluster(handle)) == len(handle)


def test_a_prompted_mask_network_plugs_in_behind_the_segmenter_interface():
    from relafford_drake.perception.segmentation import PromptedModelSegmenter

    rgb = np.zeros((20, 30, 4), np.uint8)
    calls = []

    def stand_in(image, prompts):  # a fake SAM: fixed boxes per prompt, one low-score miss
        calls.append(list(prompts))
        assert image.shape == (20, 30, 3) and image.dtype == np.uint8
        out = []
        for p in prompts:
            m = np.zeros((20, 30), bool)
            if p == "door":
                m[2:10, 3:8] = True
                second = np.zeros((20, 30), bool)
                second[2:10, 20:25] = True
                out += [(p, m, 0.9), (p, second, 0.8)]
            elif p == "door handle":
                m[5:7, 6:7] = True
                out.append((p, m, 0.3))  # below min_score
        return out

    seg = PromptedModelSegmenter(stand_in)
    prompts = ("door handle", "door")
    assert seg.mask("door", rgb, None, prompts=prompts).sum() == 80
    assert len(instance_masks(seg, "door", rgb, None, prompts=prompts)) == 2
    assert not seg.mask("door handle", rgb, None, prompts=prompts).any()
    assert len(calls) == 1  # one network call per frame and prompt set
    assert not seg.mask("wheel", rgb, None).any()


def test_a_lid_raised_at_its_back_is_grasped_by_its_free_edge():
    """A lid whose outermost slab (seen from above) lies by its hinge: the surface-centre grasp
    is there, a few centimetres from the hinge; a grasp a fifth in from the free edge comes
    first instead (relational.lever_first over parts.free_edge_grasp)."""
    from pydrake.math import RigidTransform

    from relafford_drake.graph import OrientedBox, PartObservation
    from relafford_drake.perception.parts import grasp_alternatives, grasp_pose
    from relafford_drake.perception.relational import lever_first

    # A 30 cm lid from x = 0.70 (free edge) to 1.00 (hinge, along y), rising 3 cm to its back.
    xs, ys = np.meshgrid(np.linspace(0.70, 1.00, 61), np.linspace(-0.15, 0.15, 31))
    zs = 0.50 + 0.1 * (xs - 0.70)
    pts = np.column_stack([xs.ravel(), ys.ravel(), zs.ravel()])
    lid = PartObservation(
        "lid",
        RigidTransform(),
        OrientedBox(RigidTransform(), np.ones(3)),
        pts,
        long_axis_W=np.array([0.0, 1.0, 0.0]),
    )
    hinge = (np.array([1.0, 0.0, 0.53]), np.array([0.0, 1.0, 0.0]))
    X_WG = grasp_pose(lid, np.array([0.0, 0.0, 1.0]))
    assert X_WG.translation()[0] > 0.95  # the top slab: by the hinge
    X, alts = lever_first(X_WG, grasp_alternatives(lid, X_WG, hinge), hinge)
    assert X.translation()[0] == pytest.approx(0.70 + 0.2 * 0.3 * 0.97, abs=0.015)
    assert np.allclose(X.rotation().matrix(), X_WG.rotation().matrix())
    assert any(np.allclose(A.translation(), X_WG.translation()) for A in alts)  # kept, last
    # A flat door keeps its centre grasp (its lever is half the door's width).
    flat = PartObservation(
        "door",
        RigidTransform(),
        lid.box,
        np.column_stack([xs.ravel(), ys.ravel(), 0 * xs.ravel() + 0.5]),
    )
    X_flat = grasp_pose(flat, np.array([0.0, 0.0, 1.0]))
    assert lever_first(X_flat, grasp_alternatives(flat, X_flat, hinge), hinge)[0] is X_flat


def test_a_mask_network_plugs_into_a_whole_episode():
    """``make_episode_diagram(segmenter=PromptedModelSegmenter(network))``: the network gets
    perception's colour frames and the graph's part names; finding nothing, the episode ends
    with perception's named failure, not an error."""
    from relafford_drake.episode import make_episode_diagram, simulate
    from relafford_drake.perception.segmentation import PromptedModelSegmenter
    from relafford_drake.scenes.scenario import load_scenario

    calls = []

    def network(rgb, prompts):
        calls.append((rgb.shape, rgb.dtype, tuple(prompts)))
        return []

    scenario = load_scenario(
        "microwave", seed=0, scenario_text="{max_sim_time: 1.0, perception: {max_attempts: 3}}"
    )
    segmenter = PromptedModelSegmenter(network)
    episode = make_episode_diagram(scenario, segmenter=segmenter)
    result = simulate(episode)
    assert calls and calls[0][:2] == ((480, 640, 3), np.uint8)
    assert {"door handle", "microwave body"} <= set(calls[0][2])
    assert not result.success and result.failure_reason.startswith("perception_failed")


def _turn_deg(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """The smallest turn about z between two boxes' footprints (their 90° relabellings)."""
    a = np.arctan2(R_a[1, 0], R_a[0, 0]) - np.arctan2(R_b[1, 0], R_b[0, 0])
    return float(np.degrees(abs((a + np.pi / 4) % (np.pi / 2) - np.pi / 4)))


def test_a_small_part_takes_its_turn_from_what_it_is_mounted_on():
    from relafford_drake.perception.parts import observe_part

    rng = np.random.default_rng(3)
    yaw = np.radians(20.0)
    R = RotationMatrix.MakeZRotation(yaw).matrix()
    # An upright 2 × 3 × 16 cm bar, seen from the front with 2 mm of noise, and the door face
    # it is mounted on (50 × 40 cm), both turned 20° about the vertical.
    bar = rng.uniform([-0.01, -0.015, 0.0], [-0.01, 0.015, 0.16], (400, 3))
    bar = np.vstack([bar, rng.uniform([-0.01, -0.015, 0.0], [0.01, -0.015, 0.16], (150, 3))])
    door = rng.uniform([0.02, -0.25, -0.1], [0.02, 0.25, 0.3], (3000, 3))
    bar, door = (p @ R.T + rng.normal(0.0, 0.002, p.shape) for p in (bar, door))
    alone = observe_part("door handle", bar)
    mounted = observe_part("door handle", bar, mounted_on_W=np.vstack([door, bar]))
    truth = RotationMatrix.MakeZRotation(yaw).matrix()
    assert _turn_deg(mounted.X_WB.rotation().matrix(), truth) < 1.0
    assert _turn_deg(alone.X_WB.rotation().matrix(), truth) > 3.0
    # A large part keeps its own footprint's turn.
    door_part = observe_part("door", door, mounted_on_W=bar)
    assert _turn_deg(door_part.X_WB.rotation().matrix(), truth) < 1.0
