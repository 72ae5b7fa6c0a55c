"""Ψ = instantiate the topology in RGB-D: masks → clouds → part poses → joint axis → grasp."""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform

from relafford_drake.graph import RelationalGraph, Topology
from relafford_drake.kinematics.axis_rules import estimate_axis, nearest_face
from relafford_drake.perception.parts import grasp_pose, observe_anchor, observe_part
from relafford_drake.perception.pointcloud import depth_to_points
from relafford_drake.perception.segmentation import PartSegmenter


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
    mask = segmenter.mask(part, color, label)
    return depth_to_points(depth, K, X_WC, mask)


def build_relational_graph(
    topology: Topology,
    segmenter: PartSegmenter,
    color: np.ndarray | None,
    depth: np.ndarray,
    label: np.ndarray | None,
    K: np.ndarray,
    X_WC: RigidTransform,
    time: float = 0.0,
) -> RelationalGraph:
    """RelAfford6D's graph for one frame; raises PerceptionError when a part is not seen."""
    primary_pts = part_points(segmenter, topology.primary, color, depth, label, K, X_WC)
    anchor_pts = part_points(segmenter, topology.anchor, color, depth, label, K, X_WC)
    primary = observe_part(topology.primary, primary_pts)
    anchor = observe_anchor(topology.anchor, anchor_pts, primary)
    axis = estimate_axis(topology.axis_rule, primary, anchor, topology.joint)
    n_A, _ = nearest_face(anchor, primary.X_WB.translation())
    approach_W = anchor.X_WB.rotation() @ n_A
    return RelationalGraph(
        topology=topology,
        primary=primary,
        anchor=anchor,
        axis=axis,
        X_WG=grasp_pose(primary, approach_W),
        time=time,
    )
