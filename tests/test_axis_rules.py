"""Axis rules on synthetic part clouds, the cases tests/test_perception.py leaves out: own_axis
(a faucet handle on top, a dial on a front face), a drop-down door's horizontal hinge and the
prismatic pull read off the face a handle is in front of (nothing rendered)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from relafford_drake.graph import AxisRule, JointType
from relafford_drake.kinematics.axis_rules import estimate_axes, estimate_axis, nearest_face
from relafford_drake.kinematics.manifolds import joint_motion_A
from relafford_drake.perception.parts import observe_anchor, observe_part

UP = np.array([0.0, 0.0, 1.0])


def box_points(size, X_WB: RigidTransform, n: int, faces=(0, 1, 2, 3, 4, 5), seed: int = 0):
    """``n`` points on the chosen faces (+x, −x, +y, −y, +z, −z) of a box of ``size``."""
    rng = np.random.default_rng(seed)
    half = np.asarray(size, float) / 2.0
    pts = []
    for f in faces:
        k, s = f // 2, 1.0 - 2.0 * (f % 2)
        p = rng.uniform(-half, half, (n // len(faces), 3))
        p[:, k] = s * half[k]
        pts.append(p)
    P = np.vstack(pts)
    return P @ X_WB.rotation().matrix().T + X_WB.translation()


def in_world(anchor, axis) -> tuple[np.ndarray, np.ndarray]:
    return anchor.X_WB.rotation() @ axis.u_A, anchor.X_WB @ axis.p_A


def distance_to_line(x, p, u) -> float:
    return float(np.linalg.norm(np.cross(np.asarray(x) - p, u / np.linalg.norm(u))))


def moved_by(anchor, axis, q: float, x_W: np.ndarray) -> np.ndarray:
    """Where the joint's motion by ``q`` takes the world point ``x_W``."""
    X_WA = anchor.X_WB
    return X_WA @ joint_motion_A(axis, q) @ X_WA.inverse() @ x_W


@pytest.mark.parametrize("rule", [AxisRule.OWN_AXIS, "own_axis"])
def test_own_axis_of_a_faucet_handle_is_the_vertical_through_its_centre(rule):
    # A faucet column on a 15 cm counter, turned towards the robot, and its cross handle on top.
    X_WO = RigidTransform(RollPitchYaw(0, 0, np.pi + 0.3), [0.55, 0.05, 0.15])
    column = box_points((0.12, 0.16, 0.20), X_WO @ RigidTransform([0, 0, 0.10]), 3000, (0, 2, 3, 4))
    handle_centre = X_WO @ np.array([0.01, -0.02, 0.215])
    handle = box_points((0.08, 0.08, 0.03), RigidTransform(X_WO.rotation(), handle_centre), 800)
    primary = observe_part("handle", handle)
    anchor = observe_anchor("faucet body", column, primary)
    axis = estimate_axis(rule, primary, anchor, JointType.REVOLUTE)
    assert axis.joint == JointType.REVOLUTE and axis.pitch == 0.0
    # Normal of the mount face (the top), through the handle's centre.
    n_A, _ = nearest_face(anchor, primary.X_WB.translation())
    assert np.allclose(axis.u_A, n_A)
    u_W, p_W = in_world(anchor, axis)
    assert u_W @ UP > 1.0 - 1e-9
    assert distance_to_line(primary.X_WB.translation(), p_W, u_W) < 1e-9
    assert distance_to_line(handle_centre, p_W, u_W) < 5e-3
    # +q opens: counter-clockwise seen from above (the faucet's valve convention).
    arm_tip = handle_centre + X_WO.rotation().matrix()[:, 0] * 0.04
    turned = moved_by(anchor, axis, 0.3, arm_tip)
    assert np.cross(arm_tip - handle_centre, turned - handle_centre) @ UP > 0.0
    assert abs(turned[2] - arm_tip[2]) < 1e-9  # a turn, not a lift


def test_own_axis_of_a_dial_on_a_front_face_is_its_outward_normal():
    # A safe facing the robot (its front towards −x) with a dial on the front.
    X_WO = RigidTransform(RollPitchYaw(0, 0, np.pi), [0.75, 0.0, 0.0])
    body = box_points((0.40, 0.40, 0.40), X_WO @ RigidTransform([0, 0, 0.20]), 4000, (0, 2, 3, 4))
    dial_centre = X_WO @ np.array([0.215, 0.08, 0.28])
    dial = box_points((0.03, 0.06, 0.06), RigidTransform(X_WO.rotation(), dial_centre), 600)
    primary = observe_part("knob", dial)
    anchor = observe_anchor("safe body", body, primary)
    u_W, p_W = in_world(
        anchor, estimate_axis(AxisRule.OWN_AXIS, primary, anchor, JointType.REVOLUTE)
    )
    assert u_W @ np.array([-1.0, 0.0, 0.0]) > 1.0 - 1e-9  # out of the front, towards the robot
    assert distance_to_line(dial_centre, p_W, u_W) < 5e-3


def test_far_edge_of_a_drop_down_door_is_its_bottom_front_edge():
    # An oven standing on the floor, facing the robot, a horizontal bar along its door's top.
    X_WO = RigidTransform(RollPitchYaw(0, 0, np.pi - 0.15), [0.7, -0.05, 0.0])
    D, W, H = 0.40, 0.50, 0.32
    body = box_points((D, W, H), X_WO @ RigidTransform([0, 0, H / 2]), 5000, (0, 2, 3, 4))
    bar_centre = X_WO @ np.array([D / 2 + 0.03, 0.0, H - 0.04])
    bar = box_points((0.02, 0.32, 0.02), RigidTransform(X_WO.rotation(), bar_centre), 800)
    primary = observe_part("door handle", bar)
    anchor = observe_anchor("oven body", body, primary)
    axis = estimate_axis(AxisRule.FAR_EDGE_OF_FRONT, primary, anchor, JointType.REVOLUTE)
    u_W, p_W = in_world(anchor, axis)
    side_W = X_WO.rotation().matrix()[:, 1]
    front_W = X_WO.rotation().matrix()[:, 0]
    assert abs(u_W @ side_W) > 1.0 - 1e-6  # horizontal, along the bar
    hinge_point = X_WO @ np.array([D / 2, 0.0, 0.0])  # bottom edge of the front face
    assert distance_to_line(hinge_point, p_W, u_W) < 0.01
    # +q drops the door: the bar swings out towards the robot and down.
    c = primary.X_WB.translation()
    swung = moved_by(anchor, axis, 0.3, c)
    assert (swung - c) @ front_W > 0.0 and swung[2] < c[2]


def test_front_normal_reads_the_face_a_handle_is_in_front_of_in_half_extents():
    # A deep, wide sideboard; the drawer handle sits 3 cm in front of its wide face, 40 cm off
    # centre: farther along the side than out of the front (0.40 m vs 0.33 m from the centre),
    # but in half extents the front face is nearer (1.1 vs 0.8), the rule's documented choice.
    X_WO = RigidTransform(RollPitchYaw(0, 0, np.pi), [0.9, 0.0, 0.0])
    body = box_points((0.60, 1.00, 0.50), X_WO @ RigidTransform([0, 0, 0.25]), 6000, (0, 2, 3, 4))
    handle_centre = X_WO @ np.array([0.30 + 0.03, 0.40, 0.40])
    handle = box_points((0.02, 0.10, 0.015), RigidTransform(X_WO.rotation(), handle_centre), 400)
    primary = observe_part("drawer handle", handle)
    anchor = observe_anchor("sideboard body", body, primary)
    axis = estimate_axis(AxisRule.FRONT_NORMAL, primary, anchor, JointType.PRISMATIC)
    u_W, p_W = in_world(anchor, axis)
    assert u_W @ X_WO.rotation().matrix()[:, 0] > 1.0 - 1e-6  # pull straight out of the front
    assert np.allclose(p_W, primary.X_WB.translation(), atol=1e-9)
    # Pulling by +q moves the handle towards the robot by q.
    c = primary.X_WB.translation()
    assert np.allclose(moved_by(anchor, axis, 0.1, c) - c, 0.1 * u_W, atol=1e-9)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_a_sliding_sash_slides_back_across_its_frame(side):
    """A frame 80 cm wide facing the robot (−x), a sash covering its ``side`` half in front:
    opening slides the sash towards −side along y, whatever the rotation test would say."""
    frame = box_points((0.06, 0.8, 0.35), RigidTransform([0.7, 0.0, 0.4]), 4000, faces=(1, 4))
    sash = box_points(
        (0.01, 0.38, 0.3), RigidTransform([0.66, side * 0.19, 0.4]), 1500, faces=(1, 4), seed=1
    )
    primary = observe_part("sliding window", sash)
    anchor = observe_anchor("window frame", frame, primary, floor_z=0.225)
    u_W, _ = in_world(
        anchor, estimate_axis(AxisRule.SHARED_EDGE, primary, anchor, JointType.PRISMATIC)
    )
    assert u_W @ np.array([0.0, -side, 0.0]) > 1.0 - 1e-9


# A double-door refrigerator facing the robot: body D × W × H, the task leaf covering the −y
# half of the front, its vertical bar handle by the leaf's inner (free) edge, near the middle
# of the front. The hinge is the leaf's outer edge; measured from the whole front, the handle
# sits just off-centre towards −y and the far edge would be the other leaf's (+y) hinge.
def double_door():
    X_WO = RigidTransform(RollPitchYaw(0, 0, np.pi + 0.1), [0.8, 0.05, 0.0])
    D, W, H = 0.40, 0.60, 0.80
    body = box_points((D, W, H), X_WO @ RigidTransform([0, 0, H / 2]), 6000, (0, 2, 3, 4))
    leaf = box_points(
        (0.03, 0.29, 0.78), X_WO @ RigidTransform([D / 2 + 0.015, -0.15, 0.40]), 3000, (0, 2, 3, 4)
    )
    bar = box_points(
        (0.02, 0.015, 0.12), X_WO @ RigidTransform([D / 2 + 0.05, -0.04, 0.45]), 500, seed=2
    )
    hinge_point = X_WO @ np.array([D / 2, -0.295, 0.4])
    return X_WO, body, leaf, bar, hinge_point


def test_the_hinge_of_a_double_door_leaf_is_the_leafs_far_edge_from_its_handle():
    X_WO, body, leaf, bar, hinge_point = double_door()
    primary = observe_part("door handle", bar)
    anchor = observe_anchor("refrigerator body", body, primary)
    panel = observe_part("door", leaf)
    axis = estimate_axis(
        AxisRule.FAR_EDGE_OF_FRONT, primary, anchor, JointType.REVOLUTE, panel=panel
    )
    u_W, p_W = in_world(anchor, axis)
    assert abs(u_W[2]) > 1.0 - 1e-6
    assert distance_to_line(hinge_point, p_W, u_W) < 0.015
    # +q swings the handle out towards the robot.
    c = primary.X_WB.translation()
    assert (moved_by(anchor, axis, 0.3, c) - c) @ X_WO.rotation().matrix()[:, 0] > 0.0
    # Without the leaf, the front's far edge from the handle is the other leaf's side.
    axis = estimate_axis(AxisRule.FAR_EDGE_OF_FRONT, primary, anchor, JointType.REVOLUTE)
    u_W, p_W = in_world(anchor, axis)
    assert distance_to_line(hinge_point, p_W, u_W) > 0.4


def test_a_panel_that_does_not_hold_the_handle_is_ignored():
    # The other leaf (the +y half) is no reference for this handle.
    X_WO, body, leaf, bar, hinge_point = double_door()
    other = leaf + (X_WO.rotation().matrix()[:, 1] * 0.30)
    primary = observe_part("door handle", bar)
    anchor = observe_anchor("refrigerator body", body, primary)
    with_other = estimate_axis(
        AxisRule.FAR_EDGE_OF_FRONT,
        primary,
        anchor,
        JointType.REVOLUTE,
        panel=observe_part("door", other),
    )
    alone = estimate_axis(AxisRule.FAR_EDGE_OF_FRONT, primary, anchor, JointType.REVOLUTE)
    assert np.allclose(with_other.u_A, alone.u_A) and np.allclose(with_other.p_A, alone.p_A)


def test_a_lower_oven_door_hinges_at_its_own_bottom_not_under_the_handle_at_mid_height():
    # A double oven: the task (lower) door's bar runs along its top, at the body's mid-height,
    # a little below the middle: the front's far edge from it would be the top.
    X_WO = RigidTransform(RollPitchYaw(0, 0, np.pi - 0.2), [0.75, 0.0, 0.1])
    D, W, H = 0.30, 0.34, 0.55
    body = box_points((D, W, H), X_WO @ RigidTransform([0, 0, H / 2]), 6000, (0, 2, 3, 4))
    door = box_points(
        (0.03, 0.32, 0.26), X_WO @ RigidTransform([D / 2 + 0.015, 0.0, 0.135]), 3000, (0, 2, 3, 4)
    )
    bar = box_points(
        (0.02, 0.30, 0.012), X_WO @ RigidTransform([D / 2 + 0.04, 0.0, 0.26]), 500, seed=3
    )
    primary = observe_part("door handle", bar)
    anchor = observe_anchor("oven body", body, primary, floor_z=0.1)
    axis = estimate_axis(
        AxisRule.FAR_EDGE_OF_FRONT,
        primary,
        anchor,
        JointType.REVOLUTE,
        panel=observe_part("door", door),
    )
    u_W, p_W = in_world(anchor, axis)
    assert abs(u_W @ X_WO.rotation().matrix()[:, 1]) > 1.0 - 1e-6
    assert distance_to_line(X_WO @ np.array([D / 2, 0.0, 0.005]), p_W, u_W) < 0.015
    c = primary.X_WB.translation()
    swung = moved_by(anchor, axis, 0.3, c)
    assert swung[2] < c[2]  # it drops


def test_a_leaf_without_a_handle_spanning_part_of_the_frame_hinges_at_its_own_edge():
    # A door frame 50 cm wide, 29 cm tall; the task leaf (no handle: the primary is the leaf)
    # spans y in [0, 0.125] and the full height: a sheet, not a handle.
    X_WO = RigidTransform(RollPitchYaw(0, 0, np.pi), [0.8, 0.0, 0.0])
    frame = box_points((0.02, 0.50, 0.29), X_WO @ RigidTransform([0, 0, 0.145]), 4000, (0, 2, 3, 4))
    leaf = box_points(
        (0.03, 0.125, 0.28),
        X_WO @ RigidTransform([0.015, 0.0625, 0.145]),
        3000,
        (0, 2, 3, 4),
        seed=1,
    )
    primary = observe_part("door handle", leaf)
    anchor = observe_anchor("door frame", frame, primary)
    u_W, p_W = in_world(
        anchor, estimate_axis(AxisRule.FAR_EDGE_OF_FRONT, primary, anchor, JointType.REVOLUTE)
    )
    assert abs(u_W[2]) > 1.0 - 1e-6
    assert distance_to_line(X_WO @ np.array([0.0, 0.125, 0.1]), p_W, u_W) < 0.015


def test_a_centred_round_door_without_a_handle_hinges_on_a_vertical_edge():
    # A porthole door centred on a washing machine's front: no shape or position says which
    # edge; side-hinged is the default, not whichever way its points happen to spread most.
    X_WO = RigidTransform(RollPitchYaw(0, 0, np.pi + 0.3), [0.8, 0.0, 0.0])
    D, W, H = 0.40, 0.34, 0.40
    body = box_points((D, W, H), X_WO @ RigidTransform([0, 0, H / 2]), 6000, (0, 2, 3, 4))
    rng = np.random.default_rng(4)
    r, a = 0.105 * np.sqrt(rng.uniform(0, 1, 3000)), rng.uniform(0, 2 * np.pi, 3000)
    disc_O = np.column_stack(
        [D / 2 + rng.uniform(0.0, 0.02, 3000), r * np.cos(a), 0.2 + r * np.sin(a)]
    )
    disc_O[:, 1] *= 1.03  # a touch wider than tall: its long axis is horizontal
    door = (X_WO.rotation().matrix() @ disc_O.T).T + X_WO.translation()
    primary = observe_part("door handle", door)
    anchor = observe_anchor("washing machine body", body, primary)
    axis, others = estimate_axes(AxisRule.FAR_EDGE_OF_FRONT, primary, anchor, JointType.REVOLUTE)
    u_W, p_W = in_world(anchor, axis)
    assert abs(u_W[2]) > 1.0 - 1e-6
    # Nor which side: the other vertical edge of the front stays a hypothesis, opening too.
    assert len(others) == 1
    v_W, q_W = in_world(anchor, others[0])
    front_W = X_WO.rotation().matrix()[:, 0]
    c = primary.X_WB.translation()
    side_W = X_WO.rotation().matrix()[:, 1]
    assert abs(v_W[2]) > 1.0 - 1e-6 and ((p_W - c) @ side_W) * ((q_W - c) @ side_W) < -0.01
    for u, p in ((u_W, p_W), (v_W, q_W)):
        assert np.cross(u, c - p) @ front_W > 0


def _microwave_front_without_a_handle():
    """A microwave whose door (no handle: the primary is the panel) spans the front's width
    and its upper 80 %: off-centre towards the top, as a door over a strip of the body."""
    X_WO = RigidTransform(RollPitchYaw(0, 0, np.pi + 0.1), [0.8, 0.0, 0.3])
    D, W, H = 0.35, 0.50, 0.30
    body = box_points((D, W, H), X_WO @ RigidTransform([0, 0, H / 2]), 6000, (0, 2, 3, 4))
    door = box_points(
        (0.02, 0.48, 0.24), X_WO @ RigidTransform([D / 2 + 0.01, 0.0, 0.17]), 3000, (0, 2, 3, 4)
    )
    primary = observe_part("door handle", door)
    return X_WO, primary, observe_anchor("microwave body", body, primary, floor_z=0.3)


def test_the_hinge_prior_of_k_turns_a_door_about_a_side_edge_or_its_bottom():
    # By shape alone the panel, off-centre upwards, hinges on its top edge (a flap). K says a
    # microwave's door turns about a side edge: vertical, with the other side a hypothesis;
    # an oven's drops about its bottom edge, with none.
    X_WO, primary, anchor = _microwave_front_without_a_handle()
    rule, rev = AxisRule.FAR_EDGE_OF_FRONT, JointType.REVOLUTE
    u_W, _ = in_world(anchor, estimate_axis(rule, primary, anchor, rev))
    assert abs(u_W[2]) < 1e-6  # the shape's guess: a horizontal edge
    axis, others = estimate_axes(rule, primary, anchor, rev, hinge="vertical")
    u_W, p_W = in_world(anchor, axis)
    assert abs(u_W[2]) > 1.0 - 1e-6 and len(others) == 1
    v_W, q_W = in_world(anchor, others[0])
    assert abs(v_W[2]) > 1.0 - 1e-6 and np.linalg.norm((p_W - q_W)[:2]) > 0.4
    axis, others = estimate_axes(rule, primary, anchor, rev, hinge="bottom")
    u_W, p_W = in_world(anchor, axis)
    assert abs(u_W[2]) < 1e-6 and not others
    assert abs(p_W[2] - 0.35) < 0.015  # the door's bottom edge
    c = primary.X_WB.translation()
    assert moved_by(anchor, axis, 0.3, c)[2] < c[2]  # it drops


def closed_box_with_lid(hinge_side: str, knuckles: bool = True, deck: float = 0.0, seed: int = 0):
    """A 30 × 40 × 20 cm body at x = 0.6 with a 2 cm lid lying closed on its top, hinged at
    its ``hinge_side`` ("+y" or "-y": to the robot's left or right) edge: with two 3 cm hinge
    knuckles standing 8 mm out beyond the body there, or (``deck`` > 0) the lid that much
    short of that edge, the body's top strip left bare."""
    s = 1.0 if hinge_side == "+y" else -1.0
    base = box_points((0.3, 0.4, 0.2), RigidTransform([0.6, 0.0, 0.1]), 5000, (0, 1, 2, 3, 4))
    lid_w = 0.4 - deck
    lid = box_points(
        (0.3, lid_w, 0.02), RigidTransform([0.6, -s * deck / 2, 0.21]), 3000, (0, 1, 2, 3, 4), seed
    )
    if knuckles:
        rng = np.random.default_rng(seed)
        for x in (0.52, 0.68):  # each a cylinder along x, its axis on the hinge line
            t = rng.uniform(0, np.pi, 60)
            knuckle = np.column_stack(
                [
                    x + rng.uniform(-0.015, 0.015, 60),
                    s * 0.2 + s * 0.008 * np.sin(t),
                    0.21 + 0.008 * np.cos(t),
                ]
            )
            lid = np.vstack([lid, knuckle])
    primary = observe_part("lid", lid)
    anchor = observe_anchor("box body", base, primary)
    return primary, anchor, s


@pytest.mark.parametrize("side", ["+y", "-y"])
def test_a_closed_lid_hinges_where_its_knuckles_stand_out(side):
    primary, anchor, s = closed_box_with_lid(side)
    axis = estimate_axis(AxisRule.SHARED_EDGE, primary, anchor, JointType.REVOLUTE)
    u_W, p_W = in_world(anchor, axis)
    assert abs(abs(u_W[0]) - 1.0) < 1e-6  # along the side edge, not the back (y) one
    assert p_W[1] == pytest.approx(s * 0.2, abs=0.01) and p_W[2] == pytest.approx(0.2, abs=0.015)
    # Opening lifts the lid's free side.
    assert np.cross(u_W, primary.X_WB.translation() - p_W)[2] > 0


@pytest.mark.parametrize("side", ["+y", "-y"])
def test_a_closed_lid_hinges_at_the_bare_deck_of_its_body(side):
    primary, anchor, s = closed_box_with_lid(side, knuckles=False, deck=0.05)
    axis = estimate_axis(AxisRule.SHARED_EDGE, primary, anchor, JointType.REVOLUTE)
    u_W, p_W = in_world(anchor, axis)
    assert abs(abs(u_W[0]) - 1.0) < 1e-6
    # On the lid's own edge, 5 cm in from the body's.
    assert p_W[1] == pytest.approx(s * 0.15, abs=0.01)


def test_a_closed_lid_with_no_hinge_cue_keeps_the_prior_of_the_far_edge():
    primary, anchor, _ = closed_box_with_lid("+y", knuckles=False)
    axis = estimate_axis(AxisRule.SHARED_EDGE, primary, anchor, JointType.REVOLUTE)
    u_W, p_W = in_world(anchor, axis)
    assert abs(abs(u_W[1]) - 1.0) < 1e-6 and p_W[0] == pytest.approx(0.75, abs=0.01)


def test_a_closed_lid_with_no_hinge_cue_leaves_its_other_top_edges_as_hypotheses():
    primary, anchor, _ = closed_box_with_lid("+y", knuckles=False)
    axis, others = estimate_axes(AxisRule.SHARED_EDGE, primary, anchor, JointType.REVOLUTE)
    assert len(others) == 3
    lines = [in_world(anchor, a) for a in (axis, *others)]
    # The four top edges of the 30 x 40 cm body, each once, each lifting the lid's centre.
    edges = {(round(abs(u[0])), round(p[0], 2), round(p[1], 2)) for u, p in lines}
    assert edges == {(0, 0.45, 0.0), (0, 0.75, 0.0), (1, 0.6, 0.2), (1, 0.6, -0.2)}
    for u, p in lines:
        assert p[2] == pytest.approx(0.2, abs=0.015)
        assert np.cross(u, primary.X_WB.translation() - p)[2] > 0
    # A cue decides: no hypotheses left.
    primary, anchor, _ = closed_box_with_lid("+y")
    assert estimate_axes(AxisRule.SHARED_EDGE, primary, anchor, JointType.REVOLUTE)[1] == ()


def test_a_closed_laptops_base_seen_as_a_strip_spans_its_screen_and_hinges_at_the_back():
    # A closed laptop (screen 25 × 30 cm) whose base shows only as the strip of its front
    # side under the screen: the base's box is that strip unless the base is taken to lie
    # under the whole screen (``under_lid``); then the hinge is the back edge (farthest from
    # the robot), not an edge a few centimetres behind the front.
    from relafford_drake.graph import Action, Direction, Topology
    from relafford_drake.perception.relational import under_lid

    rng = np.random.default_rng(0)
    screen = np.column_stack(
        [rng.uniform(0.45, 0.70, 3000), rng.uniform(-0.15, 0.15, 3000), np.full(3000, 0.2)]
    )
    strip = np.column_stack(
        [
            rng.uniform(0.45, 0.455, 800),
            rng.uniform(-0.15, 0.15, 800),
            rng.uniform(0.18, 0.195, 800),
        ]
    )
    topology = Topology(
        "laptop", "screen", "base", Action.LIFT, JointType.REVOLUTE, AxisRule.SHARED_EDGE,
        Direction.OPEN, 1.05,
    )  # fmt: skip
    primary = observe_part("screen", screen)
    hidden = under_lid(topology, primary, strip)
    assert hidden is not None
    anchor = observe_anchor("base", strip, primary, floor_z=0.18, hidden_W=hidden)
    axis = estimate_axis(AxisRule.SHARED_EDGE, primary, anchor, JointType.REVOLUTE)
    u_W, p_W = in_world(anchor, axis)
    assert abs(u_W[1]) > 1.0 - 1e-6  # along the back edge (y)
    assert abs(p_W[0] - 0.70) < 0.02
    # Without it the base is the strip, and the hinge sits by the front.
    bare = observe_anchor("base", strip, primary, floor_z=0.18)
    _, q_W = in_world(bare, estimate_axis(AxisRule.SHARED_EDGE, primary, bare, JointType.REVOLUTE))
    assert q_W[0] < 0.5
