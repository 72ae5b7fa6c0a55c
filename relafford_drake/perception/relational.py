"""Ψ = instantiate the topology in RGB-D: masks → clouds → part poses → joint axis → grasp.

The anchor's box is cut at the surface it stands on, estimated from the same depth image
(``perception/support.py``): objects stand on counters as well as on the table, and a box
stretched to the table misplaces every axis on its bottom edge (a drop-down door's hinge).
Where that surface is tilted (by more than ``SupportParams.level_below_deg``), both parts'
boxes stand on it, aligned with its normal instead of with gravity.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform
from scipy.ndimage import binary_dilation

from relafford_drake.errors import PerceptionError
from relafford_drake.graph import (
    Action,
    AxisRule,
    JointType,
    PartObservation,
    RelationalGraph,
    ScrewAxis,
    Topology,
)
from relafford_drake.kinematics.axis_rules import (
    KNUCKLE_BEYOND,
    estimate_axes,
    nearest_face,
    transform_points,
)
from relafford_drake.kinematics.manifolds import stay_open_target
from relafford_drake.perception.geometric_segmentation import CROWN_PART, role_of
from relafford_drake.perception.parts import (
    MIN_PART_POINTS,
    grasp_alternatives,
    grasp_pose,
    lever_arm,
    observe_anchor,
    observe_part,
    sealable_first,
)
from relafford_drake.perception.pointcloud import depth_to_points, largest_cluster
from relafford_drake.perception.segmentation import PartSegmenter, instance_masks
from relafford_drake.perception.support import SupportParams, estimate_support_from_depth


def part_points(
    segmenter: PartSegmenter,
    part: str,
    color: np.ndarray | None,
    depth: np.ndarray,
    label: np.ndarray | None,
    K: np.ndarray,
    X_WC: RigidTransform,
) -> np.ndarray:
    """World points of ``part`` in one RGB-D frame."""
    mask = segmenter.mask(part, color, label, depth=depth, K=K, X_WC=X_WC)
    return depth_to_points(depth, K, X_WC, mask)


# The panel a handle is on is the instance of the handle's part ("door" for "door handle") with
# the most pixels within PANEL_RING_PX of the handle's mask; fewer than PANEL_MIN_TOUCH there
# (the part is elsewhere in the image: another leaf) and there is none.
PANEL_RING_PX = 4
PANEL_MIN_TOUCH = 20


def panel_part_name(primary: str) -> str | None:
    """The part a handle is the handle of: 'door handle' → 'door' (the knowledge base names
    a door-like primary 'X handle'); None for a primary that is not an 'X handle'."""
    words = primary.lower().split()
    if len(words) >= 2 and words[-1] == "handle":
        return " ".join(words[:-1])
    return None


def observe_panel(
    topology: Topology,
    segmenter: PartSegmenter,
    color: np.ndarray | None,
    depth: np.ndarray,
    label: np.ndarray | None,
    K: np.ndarray,
    X_WC: RigidTransform,
    primary_mask: np.ndarray,
    up_W: np.ndarray | None = None,
) -> PartObservation | None:
    """The panel the primary (a handle) is mounted on, seen in the same frame: the instance
    of the handle's part that surrounds the handle in the image, or None (no such part, the
    primary is the panel itself, or no instance touches it). The hinge of a door is an edge
    of its own leaf, not of the whole front: a double door's leaf, or a lower oven door under
    an upper one, covers only part of the body's face."""
    name = panel_part_name(topology.primary)
    resolve = getattr(segmenter, "resolve", None)
    if name is None or resolve is None:
        return None
    resolved = resolve(name)
    if resolved is None or resolved in (resolve(topology.primary), resolve(topology.anchor)):
        return None
    primary_mask = np.asarray(primary_mask, bool)
    if not primary_mask.any():
        return None
    ring = binary_dilation(primary_mask, iterations=PANEL_RING_PX) & ~primary_mask
    best, touch = None, PANEL_MIN_TOUCH - 1
    for mask in instance_masks(segmenter, name, color, label, depth=depth, K=K, X_WC=X_WC):
        mask = np.asarray(mask, bool).reshape(primary_mask.shape)
        n = int((mask & ring).sum())
        if n > touch:
            best, touch = mask, n
    if best is None:
        return None
    try:
        return observe_part(name, depth_to_points(depth, K, X_WC, best), up_W=up_W)
    except PerceptionError:
        return None


def build_relational_graph(
    topology: Topology,
    segmenter: PartSegmenter,
    color: np.ndarray | None,
    depth: np.ndarray,
    label: np.ndarray | None,
    K: np.ndarray,
    X_WC: RigidTransform,
    time: float = 0.0,
    support: SupportParams | None = None,
) -> RelationalGraph:
    """RelAfford6D's graph for one frame; raises PerceptionError when a part is not seen.

    The parts (:func:`observe_parts`), the joint axis their topology's rule reads off them
    (with the hypotheses it could not rule out), then the grasp (:func:`graph_with_axis`).
    """
    primary, anchor, panel = observe_parts(
        topology, segmenter, color, depth, label, K, X_WC, support
    )
    axis, hypotheses = estimate_axes(
        topology.axis_rule, primary, anchor, topology.joint, panel=panel, hinge=topology.hinge
    )
    return graph_with_axis(
        topology, primary, anchor, axis, hypotheses, time, camera_W=X_WC.translation()
    )


def primary_mask_or_panel(
    topology: Topology, segmenter: PartSegmenter, color, label, frame: dict
) -> tuple[np.ndarray, str]:
    """The primary's mask and the part it shows: the primary's own, or, where no handle stands
    off the panel (many real doors and drawer fronts have none) or too little of one is seen
    to make a part (a flush pull, a few pixels), the panel's: the cup holds the panel itself,
    as a person pulls a handleless door by its edge; for a handle turning on its own axis,
    the object's crown (see :func:`turns_on_its_own_axis`). ``frame``: the segmenter's depth, K,
    X_WC and prompts."""
    mask = segmenter.mask(topology.primary, color, label, **frame)
    fallback = primary_fallback(topology)
    if not fallback:
        return mask, topology.primary
    seen = largest_cluster(depth_to_points(frame["depth"], frame["K"], frame["X_WC"], mask))
    if len(seen) >= MIN_PART_POINTS:
        return mask, topology.primary
    return segmenter.mask(fallback, color, label, **frame), fallback


def graph_prompts(topology: Topology) -> tuple[str, ...]:
    """Every part name a graph asks the segmenter for: the primary, the anchor, and what the
    primary may fall back to (its panel, or the object's crown); a segmenter that splits an
    object into parts answers the anchor with what the others do not take."""
    fallback = primary_fallback(topology)
    return tuple(p for p in (topology.primary, topology.anchor, fallback) if p)


def primary_fallback(topology: Topology) -> str | None:
    """What the graph holds where the primary is not seen: a handle's panel, or, for a knob
    or lever that turns on its own axis and stands off no surface (a faucet's cross handle
    on its column, seen against the room), the object's crown; else None."""
    if panel := panel_part_name(topology.primary):
        return panel
    return CROWN_PART if turns_on_its_own_axis(topology) else None


def turns_on_its_own_axis(topology: Topology) -> bool:
    """A revolute primary on its own axis whose prompt is a handle (a faucet's, a valve's)."""
    return (
        AxisRule(topology.axis_rule) == AxisRule.OWN_AXIS
        and topology.joint == JointType.REVOLUTE
        and role_of(topology.primary) == "handle"
    )


def observe_parts(
    topology: Topology,
    segmenter: PartSegmenter,
    color: np.ndarray | None,
    depth: np.ndarray,
    label: np.ndarray | None,
    K: np.ndarray,
    X_WC: RigidTransform,
    support: SupportParams | None = None,
) -> tuple[PartObservation, PartObservation, PartObservation | None]:
    """The primary, the anchor and (for a door's handle) the panel it is on, in one frame
    (f_sem then f_geo); raises PerceptionError when a part is not seen.

    The anchor box reaches down to the support plane found around it in ``depth``; where none
    is found, to the anchor's lowest observed point. That fallback, not the table (z = 0), is
    the safer one: the lowest point is off at most by the height of the object's hidden
    underside (its feet, a few centimetres), while the table is off by the whole height of
    whatever the object stands on (20–40 cm for a counter), and it adds no volume that the
    image does not show to be the anchor's.
    """
    # The frame, and every part name this graph asks for (a segmenter that splits an object
    # into parts answers "body" with what the other prompts do not take).
    frame = {"depth": depth, "K": K, "X_WC": X_WC, "prompts": graph_prompts(topology)}
    # The primary's mask may spill over its edge onto the surface behind (the door around a
    # handle): its points are the largest cluster of what the mask covers.
    primary_mask, _ = primary_mask_or_panel(topology, segmenter, color, label, frame)
    primary_pts = largest_cluster(depth_to_points(depth, K, X_WC, primary_mask))
    anchor_mask = segmenter.mask(topology.anchor, color, label, **frame)
    anchor_pts = depth_to_points(depth, K, X_WC, anchor_mask)
    plane = None
    if len(anchor_pts):
        plane = estimate_support_from_depth(
            depth,
            K,
            X_WC,
            anchor_pts,
            exclude_mask=np.asarray(primary_mask, bool) | np.asarray(anchor_mask, bool),
            params=support,
        )
    # Boxes stand on the support: gravity-aligned (the prior) unless the support plane is
    # measurably tilted, then aligned with its normal.
    up_W, floor = None, None
    if plane is not None:
        tilt_snap = (support or SupportParams()).level_below_deg
        if plane.tilt_deg > tilt_snap:
            up_W, floor = plane.normal_W, -plane.offset
        else:
            floor = plane.height
    # The whole object (anchor and primary) gives the turn of what cannot give its own: a
    # small primary (a bar handle), and an anchor under a lid, seen only as slivers of its
    # walls, whose own footprint can be 45° off.
    whole = np.vstack([anchor_pts, primary_pts]) if len(anchor_pts) else None
    primary = observe_part(topology.primary, primary_pts, up_W=up_W, mounted_on_W=whole)
    anchor = observe_anchor(
        topology.anchor,
        anchor_pts,
        primary,
        floor_z=floor,
        up_W=up_W,
        yaw_points_W=whole,
        hidden_W=under_lid(topology, primary, anchor_pts) if up_W is None else None,
    )
    panel = None
    if AxisRule(topology.axis_rule) == AxisRule.FAR_EDGE_OF_FRONT:
        panel = observe_panel(
            topology, segmenter, color, depth, label, K, X_WC, primary_mask, up_W=up_W
        )
    return primary, anchor, panel


# A lid lies on its body when its lowest points are no more than LID_ON_TOP under the body's
# top (its 98th-percentile height) and it is flat (thinner than LID_FLAT of its width).
LID_ON_TOP = 0.02
LID_FLAT = 0.3
# How far inside the lid's outline the hidden body is taken to end (m): beyond the reach of a
# hinge's knuckles (axis_rules.KNUCKLE_BEYOND), so that they still stand out past it.
UNDER_LID_INSET = KNUCKLE_BEYOND[1] + 0.005


def under_lid(
    topology: Topology, primary: PartObservation, anchor_pts: np.ndarray
) -> np.ndarray | None:
    """Where a closed lid's body must be though it is not seen: under the whole lid (a
    closed laptop's base under its screen, seen only as a strip of its front; a box's walls
    seen on two sides). The lid's points a few millimetres under its lowest, when the
    primary is a flat lid lying on the anchor's top (a shared-edge relation); else None.
    The body's box, and with it the hinge's top edges, then spans the lid's footprint."""
    if AxisRule(topology.axis_rule) != AxisRule.SHARED_EDGE or topology.joint != JointType.REVOLUTE:
        return None
    if len(anchor_pts) == 0 or len(primary.points_W) == 0:
        return None
    ext = np.asarray(primary.box.extents, float)
    if ext[2] >= LID_FLAT * max(ext[0], ext[1]):
        return None
    lid = primary.points_W
    bottom = float(np.percentile(lid[:, 2], 2.0))
    if bottom < float(np.percentile(anchor_pts[:, 2], 98.0)) - LID_ON_TOP:
        return None
    # Inset from the lid's outline by more than hinge hardware stands out: a body side the
    # camera did not see stays short of the lid there, as ``lid_hinge_edge`` reads a hidden
    # side (its knuckles and deck cues are measured from the lid's own edge).
    q = transform_points(primary.box.X_WB.inverse(), lid)
    half = 0.5 * ext[:2] - UNDER_LID_INSET
    if np.any(half <= 0.01):
        return None
    inside = (np.abs(q[:, 0]) <= half[0]) & (np.abs(q[:, 1]) <= half[1])
    under = lid[inside][::4].copy()
    if len(under) == 0:
        return None
    under[:, 2] = bottom - 0.005
    return under


def graph_with_axis(
    topology: Topology,
    primary: PartObservation,
    anchor: PartObservation,
    axis: ScrewAxis,
    hypotheses: tuple[ScrewAxis, ...] = (),
    time: float = 0.0,
    camera_W: np.ndarray | None = None,
) -> RelationalGraph:
    """The graph of the observed ``primary`` and ``anchor`` with joint ``axis`` (in A): a
    lift's target past its hinge's vertical, the grasp on the primary's face towards the
    anchor's nearest face (the side seen from ``camera_W``, where given) and its
    alternatives, levered about the hinge when it is decided."""
    if topology.action == Action.LIFT:
        # A lifted part is let go where it stays open, past its hinge's vertical (the task's
        # target is what the evaluation judges, at least; this is how far the hand takes it).
        q = stay_open_target(
            axis,
            anchor.X_WB.inverse() @ primary.X_WB.translation(),
            topology.q_target,
            anchor.X_WB.rotation().inverse() @ np.array([0.0, 0.0, 1.0]),
        )
        if q != topology.q_target:
            topology = dataclasses.replace(topology, q_target=round(q, 6))
    n_A, _ = nearest_face(anchor, primary.X_WB.translation())
    approach_W = anchor.X_WB.rotation() @ n_A
    if camera_W is not None and approach_W @ (camera_W - primary.X_WB.translation()) < 0.0:
        # The part was seen from the camera, so the face the cup goes to faces it: a sash
        # or a panel set back behind its frame's centre is nearer the frame's back face.
        approach_W = -approach_W
    X_WG = grasp_pose(primary, approach_W)
    hinge_W = None
    # With the hinge undecided among hypotheses, the surface centre (a lever about every
    # edge) stays first: a grasp levered about the guessed edge may sit by the true hinge.
    if axis.joint == JointType.REVOLUTE and not hypotheses:
        hinge_W = (anchor.X_WB @ np.asarray(axis.p_A), anchor.X_WB.rotation() @ axis.u_A)
    alternatives = grasp_alternatives(primary, X_WG, hinge_W)
    if hinge_W is not None and alternatives:
        X_WG, alternatives = lever_first(X_WG, alternatives, hinge_W)
    # Of those, where the cup's lip meets the part all round first (no hole under it).
    X_WG, *rest = sealable_first(primary.points_W, (X_WG, *alternatives))
    alternatives = tuple(rest)
    return RelationalGraph(
        topology=topology,
        primary=primary,
        anchor=anchor,
        axis=axis,
        X_WG=X_WG,
        time=time,
        grasp_alternatives=alternatives,
        axis_hypotheses=hypotheses,
    )


# The surface-centre grasp gives way to the best-levered alternative when its own lever arm
# about the hinge is under this fraction of that one's.
MIN_LEVER_FRACTION = 0.5


def lever_first(X_WG, alternatives, hinge_W) -> tuple:
    """``(X_WG, alternatives)``, or the alternative furthest from the hinge first when the
    surface-centre grasp ``X_WG`` is much nearer the hinge than it: a lid whose highest slab
    lies by its hinge (its back raised) put the grasp beside the hinge, where the arc is a
    few centimetres and the hand turns over the hinge instead of lifting the lid. A handle
    (the alternatives lie along it) or a door panel (its centre is half the width out) keeps
    its centre grasp. ``alternatives`` are ordered by lever already (``grasp_alternatives``)."""
    best = alternatives[0]
    lever = lever_arm(X_WG.translation(), hinge_W)
    if lever >= MIN_LEVER_FRACTION * lever_arm(best.translation(), hinge_W):
        return X_WG, alternatives
    return best, (*alternatives[1:], X_WG)
