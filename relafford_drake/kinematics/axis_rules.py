"""Axis rules: joint axes read off the primary's and anchor's poses and boxes (DESIGN.md §2).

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


def far_edge_of_front(
    primary: PartObservation, anchor: PartObservation, joint: JointType
) -> ScrewAxis:
    """Hinged door: u ∥ the front-face edge parallel to the handle; p on the far such edge."""
    half = 0.5 * np.asarray(anchor.box.extents, float)
    n, offset = nearest_face(anchor, primary.X_WB.translation())
    c = _primary_centre_A(anchor, primary)
    long_A = anchor.X_WB.rotation().inverse() @ primary.long_axis_W
    # The two in-face box axes; the edge direction is the one most parallel to the handle.
    in_face = [k for k in range(3) if abs(n[k]) < 0.5]
    k_edge = max(in_face, key=lambda k: abs(long_A[k]))
    k_across = next(k for k in in_face if k != k_edge)
    u = np.zeros(3)
    u[k_edge] = 1.0
    # Of the two edges (±half along k_across), take the one farther from the handle.
    side = -np.sign(c[k_across]) if abs(c[k_across]) > 1e-9 else 1.0
    p = n * offset
    p[k_across] = side * half[k_across]
    return ScrewAxis(joint=joint, u_A=_opening_sign(u, p, c, n), p_A=p)


def shared_edge(
    primary: PartObservation,
    anchor: PartObservation,
    joint: JointType,
    robot_W: np.ndarray | None = None,
) -> ScrewAxis:
    """Lid or screen: u ∥ the anchor-box edge shared with the primary; p on that edge.

    A primary standing off the anchor (an open screen) shares the anchor edge nearest its
    points. A primary lying flat on the anchor's top (a closed lid or laptop) is equally near
    all four top edges; objects face the robot and lids hinge at the back, so the hinge is the top
    edge farthest from the robot (``robot_W``, the world origin by default: the robot's base).
    """
    if joint == JointType.PRISMATIC:
        return slide_across(primary, anchor, joint)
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
    robot_A = anchor.X_WB.inverse() @ (np.zeros(3) if robot_W is None else np.asarray(robot_W))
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
    u = np.zeros(3)
    u[k] = 1.0
    # Opening moves the primary away from the anchor's centre (the origin of A): up, for a lid.
    return ScrewAxis(joint=joint, u_A=_opening_sign(u, p, c, c), p_A=p)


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
    rule: AxisRule, primary: PartObservation, anchor: PartObservation, joint: JointType
) -> ScrewAxis:
    """Apply ``rule`` to the two observed parts; the result is in the anchor frame A."""
    return _RULES[AxisRule(rule)](primary, anchor, joint)
