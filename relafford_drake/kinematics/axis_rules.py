"""Axis rules: joint axes read off the primary's and anchor's poses and boxes
(docs/architecture.md, Axis rules).

RelAfford6D computes the axis "analytically from the relative transformation between primary
and anchor parts, aligned to the dominant geometric direction consistent with the action
token". Each knowledge-base relation names one rule; the rule takes the two
:class:`PartObservation` s (the anchor's pose is its box frame A) and returns a
:class:`ScrewAxis` in A whose sign makes a positive coordinate open the joint.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform

from relafford_drake.graph import AxisRule, JointType, PartObservation, ScrewAxis

_FACE_NORMALS = np.vstack([np.eye(3), -np.eye(3)])


def transform_points(X_AB: RigidTransform, pts_B: np.ndarray) -> np.ndarray:
    """Points (N, 3) expressed in B, re-expressed in A."""
    return pts_B @ X_AB.rotation().matrix().T + X_AB.translation()


def nearest_face(anchor: PartObservation, point_W: np.ndarray) -> tuple[np.ndarray, float]:
    """The outward unit normal (in A) of the anchor-box face nearest ``point_W``, and its offset.

    "Nearest" is measured in units of the half extents, so a point in front of a wide, shallow
    face still picks that face.
    """
    half = 0.5 * np.asarray(anchor.box.extents, float)
    c_A = anchor.X_WB.inverse() @ np.asarray(point_W, float)
    scores = np.concatenate([c_A / half, -c_A / half])
    i = int(np.argmax(scores))
    n = _FACE_NORMALS[i]
    return n, float(half[i % 3])


def _primary_centre_A(anchor: PartObservation, primary: PartObservation) -> np.ndarray:
    return anchor.X_WB.inverse() @ primary.X_WB.translation()


def front_normal(primary: PartObservation, anchor: PartObservation, joint: JointType) -> ScrewAxis:
    """Prismatic pull: v = outward normal of the anchor face the primary sits on."""
    n, _ = nearest_face(anchor, primary.X_WB.translation())
    return ScrewAxis(joint=joint, u_A=n.copy(), p_A=_primary_centre_A(anchor, primary))


# A primary spanning at least PANEL_COVER of the anchor face along one in-face axis and
# PANEL_MIN_COVER along the other is a door panel itself (the object has no separate handle),
# not a handle on it: a sheet, not a bar or a knob. A leaf of a double door spans the face's
# height but only part of its width.
PANEL_COVER = 0.5
PANEL_MIN_COVER = 0.2
# A handle whose in-face extents differ by at least this factor is a bar: the hinge is parallel
# to it. A squarer one (a knob, a short pull) says nothing by its shape; where it sits does.
HANDLE_ASPECT = 3.0
# A primary whose in-face extents differ by less than this factor has no long axis (a round
# porthole door, a square knob): where its position says nothing either, the hinge is vertical
# (side-hinged doors are the common kind; a drop-down door's handle is a bar, which decides).
SQUARE_ASPECT = 1.25
# A position decides the hinge edge when the primary sits at least this far off-centre (in half
# extents) along one face axis and at least OFF_CENTRE_RATIO times as far as along the other.
OFF_CENTRE_MIN = 0.1
OFF_CENTRE_RATIO = 2.0
# A panel observation holds the handle when the handle's in-face extent lies within the
# panel's, give or take PANEL_MARGIN (m), and the panel is at least PANEL_AREA_RATIO times the
# handle's in-face area.
PANEL_MARGIN = 0.02
PANEL_AREA_RATIO = 2.0
# A panel is a sheet across the front: its extent is read off its points within PANEL_SLAB (m)
# of its front surface along the face normal. A pixel the label image gives the panel at its
# silhouette may carry the depth of what lies behind it (one such point, half a metre out,
# moves a fridge leaf's hinge by 21 cm).
PANEL_SLAB = 0.05


def _points_A(anchor: PartObservation, part: PartObservation) -> np.ndarray:
    if len(part.points_W):
        return transform_points(anchor.X_WB.inverse(), part.points_W)
    return _primary_centre_A(anchor, part)[None]


def panel_points_A(panel: PartObservation, anchor: PartObservation, n: np.ndarray) -> np.ndarray:
    """The panel's points in A within PANEL_SLAB of its front surface along ``n``."""
    q = _points_A(anchor, panel)
    h = q @ n
    return q[h >= np.percentile(h, 95.0) - PANEL_SLAB]


def holds_handle(
    panel: PartObservation,
    primary: PartObservation,
    anchor: PartObservation,
    n: np.ndarray,
    in_face: list[int],
) -> bool:
    """Whether ``panel`` (seen points) is the panel the ``primary`` handle sits on, in the face
    of outward normal ``n``: the handle lies within the panel's in-face extent and the panel is
    larger."""
    if not len(panel.points_W) or not len(primary.points_W):
        return False
    q, pts = panel_points_A(panel, anchor, n), _points_A(anchor, primary)
    plo, phi, lo, hi = q.min(axis=0), q.max(axis=0), pts.min(axis=0), pts.max(axis=0)
    inside = all(lo[k] >= plo[k] - PANEL_MARGIN and hi[k] <= phi[k] + PANEL_MARGIN for k in in_face)
    area = np.prod([phi[k] - plo[k] for k in in_face])
    return bool(inside and area >= PANEL_AREA_RATIO * np.prod([hi[k] - lo[k] for k in in_face]))


def far_edge_of_front(
    primary: PartObservation,
    anchor: PartObservation,
    joint: JointType,
    panel: PartObservation | None = None,
) -> ScrewAxis:
    """Hinged door: :func:`far_edge_of_front_hypotheses`' axis."""
    return far_edge_of_front_hypotheses(primary, anchor, joint, panel)[0]


def far_edge_of_front_hypotheses(
    primary: PartObservation,
    anchor: PartObservation,
    joint: JointType,
    panel: PartObservation | None = None,
    hinge: str = "",
) -> tuple[ScrewAxis, tuple[ScrewAxis, ...]]:
    """Hinged door: u ∥ a front-face edge; p on the hinge side.

    The edges are those of the door's own panel where it is seen (``panel``: the leaf the
    handle is on, which holds the handle), else of the anchor's front face. A leaf of a double
    door, or a lower oven door under an upper one, covers only part of the front: its handle
    sits by the leaf's free edge, which may be the middle of the front.

    - A handle bar (elongated in the face): the edge parallel to it, the far one from it.
    - A short handle or knob: the edge across the face axis along which it sits most
      off-centre (handles sit by the free edge), the far one from it.
    - The door panel itself (the primary is a sheet spanning most of the face one way: the
      object has no separate handle): the edge across the face axis along which the panel is
      most off-centre, on the side it is off-centre towards, at the panel's own edge there (a
      panel is flush with its hinge side; its free side meets the rest of the front, e.g. a
      microwave's control panel, or the other leaf of a double door).
    A shape or position that says nothing (a centred panel, a centred knob) falls back to the
    edge parallel to the primary's long axis, or, for a primary with none (round, square), to
    the vertical edge. Where the position did not decide the side (not off-centre enough
    across the chosen edge), the opposite edge is returned as a hypothesis too, for the held
    door's own turn to decide. ``hinge`` (K's prior, ``Topology.hinge``) fixes the edge's
    direction on a vertical front: "vertical" (then the rules above pick the side only) or
    "bottom" (one edge, no hypothesis).
    """
    half = 0.5 * np.asarray(anchor.box.extents, float)
    n, offset = nearest_face(anchor, primary.X_WB.translation())
    c = _primary_centre_A(anchor, primary)
    long_A = anchor.X_WB.rotation().inverse() @ primary.long_axis_W
    in_face = [k for k in range(3) if abs(n[k]) < 0.5]
    pts_A = _points_A(anchor, primary)
    lo, hi = pts_A.min(axis=0), pts_A.max(axis=0)
    ext, mid = hi - lo, 0.5 * (lo + hi)
    # The reference face: the handle's own panel, or the anchor's front.
    ref_c, ref_half = np.zeros(3), half.copy()
    on_panel = panel is not None and holds_handle(panel, primary, anchor, n, in_face)
    if on_panel:
        q = panel_points_A(panel, anchor, n)
        ref_c, ref_half = 0.5 * (q.min(axis=0) + q.max(axis=0)), 0.5 * np.ptp(q, axis=0)
        ref_half = np.maximum(ref_half, 1e-9)
    cover = sorted(ext[k] / max(2.0 * ref_half[k], 1e-9) for k in in_face)
    is_panel = not on_panel and cover[1] >= PANEL_COVER and cover[0] >= PANEL_MIN_COVER
    centre = (mid if is_panel else c) - ref_c
    off = {k: abs(centre[k]) / max(ref_half[k], 1e-9) for k in in_face}
    spans = sorted(ext[k] for k in in_face)
    bar = not is_panel and spans[1] >= HANDLE_ASPECT * max(spans[0], 1e-9)
    k_off = max(in_face, key=lambda k: off[k])
    k_other = next(k for k in in_face if k != k_off)
    decisive = off[k_off] >= max(OFF_CENTRE_MIN, OFF_CENTRE_RATIO * off[k_other])
    if hinge in ("vertical", "bottom") and 2 in in_face:
        # K knows the edge's direction (a fridge's door turns about a side edge, an oven's
        # about its bottom one): the shape only picks the side, and a bottom hinge has one.
        k_edge = 2 if hinge == "vertical" else next(k for k in in_face if k != 2)
        k_across = next(k for k in in_face if k != k_edge)
        decisive = decisive and k_off == k_across
        if hinge == "bottom":
            # At the bottom whatever the primary's place (its centre is above the edge).
            centre = centre.copy()
            centre[2] = -1.0 if is_panel else 1.0
            decisive, k_off = True, 2
    elif bar or not decisive:
        if not bar and spans[1] < SQUARE_ASPECT * max(spans[0], 1e-9) and 2 in in_face:
            k_edge = 2  # no long axis: the vertical edge (A's z is up)
        else:
            # The edge direction is the in-face box axis most parallel to the handle.
            k_edge = max(in_face, key=lambda k: abs(long_A[k]))
        k_across = next(k for k in in_face if k != k_edge)
    else:
        k_across, k_edge = k_off, k_other
    u = np.zeros(3)
    u[k_edge] = 1.0
    # Of the two edges (±half along k_across): the one farther from a handle, nearer a panel.
    side = np.sign(centre[k_across]) if abs(centre[k_across]) > 1e-9 else 1.0
    p = n * offset
    if is_panel:
        p[k_across] = hi[k_across] if side > 0 else lo[k_across]
    else:
        p[k_across] = ref_c[k_across] - side * ref_half[k_across]
    axis = ScrewAxis(joint=joint, u_A=_opening_sign(u, p, c, n), p_A=p)
    if decisive and k_across == k_off:
        return axis, ()
    # Where the primary sits said nothing of the side: the opposite edge stays a hypothesis.
    q = p.copy()
    if is_panel:
        q[k_across] = lo[k_across] if side > 0 else hi[k_across]
    else:
        q[k_across] = ref_c[k_across] + side * ref_half[k_across]
    return axis, (ScrewAxis(joint=joint, u_A=_opening_sign(u, q, c, n), p_A=q),)


def front_face_edges(
    primary: PartObservation, anchor: PartObservation, joint: JointType
) -> tuple[ScrewAxis, ...]:
    """Every edge of the anchor's face that the primary sits on, as a hinge (in A, oriented
    to open): what a door could hinge on when its shape and position are not to be trusted.
    A probing pull's turn picks among them (``planning.replanning.probe_axis``)."""
    half = 0.5 * np.asarray(anchor.box.extents, float)
    n, offset = nearest_face(anchor, primary.X_WB.translation())
    c = _primary_centre_A(anchor, primary)
    in_face = [k for k in range(3) if abs(n[k]) < 0.5]
    out = []
    for k_edge in in_face:
        k_across = next(k for k in in_face if k != k_edge)
        for side in (-1.0, 1.0):
            u = np.zeros(3)
            u[k_edge] = 1.0
            p = n * offset
            p[k_across] = side * half[k_across]
            out.append(ScrewAxis(joint=joint, u_A=_opening_sign(u, p, c, n), p_A=p))
    return tuple(out)


# Hinge cues of a closed lid (see :func:`lid_hinge_edge`): hinge hardware (knuckles, barrels)
# shows as at least KNUCKLE_MIN_POINTS of the lid's points beyond the body's edge by
# KNUCKLE_BEYOND[0]..[1] (m), in patches that cover at most KNUCKLE_MAX_COVER of the edge's
# length (in KNUCKLE_BIN bins; a lip along the whole edge is no hinge); a rear deck that
# carries the hinge (a toilet's) as the body reaching at least DECK_MIN_INSET (m) past the
# lid's own edge (its LID_EDGE_PERCENTILE).
KNUCKLE_BEYOND = (0.002, 0.03)
KNUCKLE_MIN_POINTS = 3
KNUCKLE_MAX_COVER = 0.5
KNUCKLE_BIN = 0.01
DECK_MIN_INSET = 0.02
DECK_DOMINANCE = 2.0
LID_EDGE_PERCENTILE = 99.0


def lid_hinge_edge(pts_A: np.ndarray, half: np.ndarray) -> tuple[int, float] | None:
    """The top edge of the anchor box that a closed lid's points ``pts_A`` (in A; ``half``
    the anchor box's half extents) show to carry its hinge: A's axis across that edge (0 or
    1) and the hinge line's coordinate along that axis (its sign the edge's side; the lid's
    own edge there); None when no single edge shows one.

    A lid's free edges lie flush with the body's walls (or overhang them evenly, a lip to lift
    it by); its hinge edge shows either the hinge's knuckles standing out beyond the body's
    back wall, or a strip of the body (the deck the hinge is screwed to, a toilet's tank) that
    the lid does not cover. Knuckles at one edge decide; else the edge where the body reaches
    furthest past the lid, by at least DECK_MIN_INSET and DECK_DOMINANCE times as far as at any
    other, with the lid not overhanging the opposite edge (a lid merely shifted on its body
    shows an inset at one edge and an overhang at the other). None (knuckles at several
    edges, or no dominant deck): the caller keeps its prior.

    A lid rests on its body, so where it reaches further past the body's box than hinge
    hardware would (KNUCKLE_BEYOND[1]), the body is hidden under it (seen as slivers), not
    shorter: the body's edge there is taken at the lid's."""
    if len(pts_A) == 0:
        return None
    xy = np.asarray(pts_A, float)[:, :2]
    lid_lo = np.percentile(xy, 100 - LID_EDGE_PERCENTILE, axis=0)
    lid_hi = np.percentile(xy, LID_EDGE_PERCENTILE, axis=0)
    half = np.asarray(half, float)[:2]
    body = {
        -1.0: np.where(lid_lo < -half - KNUCKLE_BEYOND[1], lid_lo, -half),
        1.0: np.where(lid_hi > half + KNUCKLE_BEYOND[1], lid_hi, half),
    }
    lid = {-1.0: lid_lo, 1.0: lid_hi}
    knuckles, insets = [], {}
    for k in (0, 1):
        length = body[1.0][1 - k] - body[-1.0][1 - k]
        for side in (-1.0, 1.0):
            beyond = side * (xy[:, k] - body[side][k])  # outward past the body's edge
            out = (beyond > KNUCKLE_BEYOND[0]) & (beyond < KNUCKLE_BEYOND[1])
            bins = np.unique(np.floor((xy[out, 1 - k] - body[-1.0][1 - k]) / KNUCKLE_BIN))
            cover = len(bins) * KNUCKLE_BIN / max(length, 1e-9)
            if int(out.sum()) >= KNUCKLE_MIN_POINTS and cover <= KNUCKLE_MAX_COVER:
                knuckles.append((k, float(body[side][k])))
            insets[(k, side)] = side * (body[side][k] - lid[side][k])
    if knuckles:
        return knuckles[0] if len(knuckles) == 1 else None
    ranked = sorted(insets.items(), key=lambda kv: kv[1], reverse=True)
    ((k, side), inset), (_, second) = ranked[0], ranked[1]
    flush_opposite = insets[(k, -side)] >= -KNUCKLE_BEYOND[0]
    if inset >= DECK_MIN_INSET and inset >= DECK_DOMINANCE * max(second, 0.0) and flush_opposite:
        return k, float(lid[side][k])
    return None


def shared_edge(
    primary: PartObservation,
    anchor: PartObservation,
    joint: JointType,
    robot_W: np.ndarray | None = None,
) -> ScrewAxis:
    """Lid or screen: u ∥ the anchor-box edge shared with the primary; p on that edge.

    A primary standing off the anchor (an open screen) shares the anchor edge nearest its
    points. A primary lying flat on the anchor's top (a closed lid or laptop) is equally near
    all four top edges: the hinge is the one whose cue the lid's points show
    (:func:`lid_hinge_edge`: knuckles, or the deck it is mounted on), the line then at the
    lid's own edge there; with no cue, the prior that objects face the robot and lids hinge at
    the back: the top edge farthest from the robot (``robot_W``, the world origin by default:
    the robot's base). :func:`shared_edge_hypotheses` also gives the edges that prior could
    not rule out.
    """
    return shared_edge_hypotheses(primary, anchor, joint, robot_W)[0]


def shared_edge_hypotheses(
    primary: PartObservation,
    anchor: PartObservation,
    joint: JointType,
    robot_W: np.ndarray | None = None,
) -> tuple[ScrewAxis, tuple[ScrewAxis, ...]]:
    """:func:`shared_edge`'s axis and the other hinges it could not rule out: for a lid lying
    on top with no hinge cue, the other three top edges (each oriented to open, lifting the
    lid off its body), which the part's own motion, once held, tells apart
    (``planning.replanning.turning_axis``); none otherwise."""
    if joint == JointType.PRISMATIC:
        return slide_across(primary, anchor, joint), ()
    half = 0.5 * np.asarray(anchor.box.extents, float)
    if len(primary.points_W):
        pts_A = transform_points(anchor.X_WB.inverse(), primary.points_W)
    else:
        pts_A = _primary_centre_A(anchor, primary)[None]
    c = pts_A.mean(axis=0)
    n, _ = nearest_face(anchor, primary.X_WB.translation())
    ext = np.asarray(primary.box.extents, float)
    lying_flat = ext[2] < 0.3 * max(ext[0], ext[1])
    on_top = n[2] > 0.5 and lying_flat and joint != JointType.PRISMATIC
    cue = lid_hinge_edge(pts_A, half) if on_top and len(primary.points_W) else None
    others: tuple[ScrewAxis, ...] = ()
    if cue is not None:
        k_across, edge = cue
        k = 1 - k_across
        p = np.zeros(3)
        p[k_across], p[2] = edge, half[2]  # on that edge, at the body's top
    else:
        robot = np.zeros(3) if robot_W is None else np.asarray(robot_W, float)
        k, p = _shared_edge_prior(pts_A, half, on_top, anchor.X_WB.inverse() @ robot)
        if on_top:
            others = tuple(
                _edge_axis(joint, k_other, p_other, c)
                for k_other, p_other in _top_edges(half)
                if not (k_other == k and np.allclose(p_other, p))
            )
    return _edge_axis(joint, k, p, c), others


def _edge_axis(joint: JointType, k: int, p: np.ndarray, c: np.ndarray) -> ScrewAxis:
    """The hinge along A's axis ``k`` through ``p``, oriented so that opening moves the
    primary's centre ``c`` away from the anchor's centre (the origin of A): up, for a lid."""
    u = np.zeros(3)
    u[k] = 1.0
    return ScrewAxis(joint=joint, u_A=_opening_sign(u, p, c, c), p_A=np.asarray(p, float))


def _top_edges(half: np.ndarray):
    """The anchor box's four top edges: (A's axis along the edge, its midpoint)."""
    for k in (0, 1):
        a = 1 - k
        for side in (-1.0, 1.0):
            p = np.zeros(3)
            p[a], p[2] = side * half[a], half[2]
            yield k, p


def _shared_edge_prior(pts_A, half, on_top: bool, robot_A) -> tuple[int, np.ndarray]:
    """The anchor-box edge (its direction's axis k, and a point on it) shared with a primary
    whose points are ``pts_A``: the one nearest them; for a lid lying on top, the top edge
    farthest from the robot at ``robot_A``."""
    best = None
    for k in range(3):  # edge direction along axis k
        a, b = [j for j in range(3) if j != k]
        for sa in (-1.0, 1.0):
            for sb in (-1.0, 1.0):
                p = np.zeros(3)
                p[a], p[b] = sa * half[a], sb * half[b]
                if on_top:
                    if k == 2 or p[2] < 0:
                        continue  # only the four top edges
                    score = -np.hypot(robot_A[a] - p[a], robot_A[b] - p[b])
                else:
                    score = np.hypot(pts_A[:, a] - p[a], pts_A[:, b] - p[b]).mean()
                if best is None or score < best[0]:
                    best = (score, k, p)
    _, k, p = best
    return k, p


def slide_across(primary: PartObservation, anchor: PartObservation, joint: JointType) -> ScrewAxis:
    """Sliding sash or panel: v in the plane of the anchor face it sits in, along the in-face
    box axis on which it is most off-centre, pointing back across the centre. A slider covers
    part of its frame and opens by moving over the part it does not cover; the sign comes
    from where the part is, not from a rotation test (which means nothing for a prismatic
    joint)."""
    half = 0.5 * np.asarray(anchor.box.extents, float)
    n, _ = nearest_face(anchor, primary.X_WB.translation())
    c = _primary_centre_A(anchor, primary)
    in_face = [k for k in range(3) if abs(n[k]) < 0.5]
    k = max(in_face, key=lambda j: abs(c[j]) / half[j])
    u = np.zeros(3)
    u[k] = -1.0 if c[k] > 0 else 1.0
    return ScrewAxis(joint=joint, u_A=u, p_A=c)


def own_axis(primary: PartObservation, anchor: PartObservation, joint: JointType) -> ScrewAxis:
    """Knob or faucet handle: u = normal of the mount face, through the primary's centre."""
    n, _ = nearest_face(anchor, primary.X_WB.translation())
    return ScrewAxis(joint=joint, u_A=n.copy(), p_A=_primary_centre_A(anchor, primary))


def _opening_sign(u: np.ndarray, p: np.ndarray, c: np.ndarray, outward: np.ndarray) -> np.ndarray:
    """Flip u so that rotating the point c about (u, p) by +q first moves it along ``outward``."""
    velocity = np.cross(u, c - p)
    return u if velocity @ outward >= 0.0 else -u


_RULES = {
    AxisRule.FRONT_NORMAL: front_normal,
    AxisRule.FAR_EDGE_OF_FRONT: far_edge_of_front,
    AxisRule.SHARED_EDGE: shared_edge,
    AxisRule.OWN_AXIS: own_axis,
}


def estimate_axis(
    rule: AxisRule,
    primary: PartObservation,
    anchor: PartObservation,
    joint: JointType,
    panel: PartObservation | None = None,
) -> ScrewAxis:
    """Apply ``rule`` to the two observed parts; the result is in the anchor frame A.
    ``panel``: the panel the primary (a handle) is on, where seen; only ``far_edge_of_front``
    reads it (the hinge is an edge of the door's own leaf)."""
    return estimate_axes(rule, primary, anchor, joint, panel)[0]


def estimate_axes(
    rule: AxisRule,
    primary: PartObservation,
    anchor: PartObservation,
    joint: JointType,
    panel: PartObservation | None = None,
    hinge: str = "",
) -> tuple[ScrewAxis, tuple[ScrewAxis, ...]]:
    """:func:`estimate_axis`'s axis, and the other axes the observation could not rule out
    (the hypotheses a held part's motion decides between: a cue-less lid's other top edges,
    :func:`shared_edge_hypotheses`; a door's other side where its handle sits centred,
    :func:`far_edge_of_front_hypotheses`), each in A and oriented to open."""
    rule = AxisRule(rule)
    if rule == AxisRule.SHARED_EDGE:
        return shared_edge_hypotheses(primary, anchor, joint)
    if rule == AxisRule.FAR_EDGE_OF_FRONT:
        return far_edge_of_front_hypotheses(primary, anchor, joint, panel=panel, hinge=hinge)
    return _RULES[rule](primary, anchor, joint), ()
