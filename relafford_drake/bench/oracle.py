"""The oracle: the simulator's part poses and joint axis handed to the executor.

**Evaluation only** (issue 13's ``oracle`` suite of ``relafford bench``): an upper bound that
separates perception and axis errors from control and grasp errors. It is wired in by
``episode.make_episode_diagram`` only when ``scenario.oracle`` is set, replacing two of the
pipeline's systems (``pipeline.make_pipeline(stages=...)``); nothing in ``perception/``,
``kinematics/``, ``planning/`` or ``systems/`` imports it, and the default pipeline never
loads it. Results of such an episode carry ``oracle: true``, and the bench's rows and tables
name their perception "oracle".

What is ground truth (read here from the plant's ``body_poses`` and the object's model):

* **the joint axis**: the task joint's true direction (and for a revolute joint, a point on
  its line), oriented so that a positive coordinate opens, in the anchor frame A; no axis
  hypotheses;
* **the parts' orientations**: A is turned onto the true axes of the body that carries the
  joint (the joint's parent), P onto those of the link the cup seals to, each the signed
  permutation of the link's axes nearest perception's own frame (so A keeps +x towards the
  primary and +z up; a frame further than MAX_TURN_DEG from them keeps perception's
  orientation: the faucet's lever, whose link frame sits 45° from its geometry); the origins
  stay where perception put them, then fixed to those bodies;
* **the tracked poses**: X_WA(t) and X_WP(t) are those frames carried by their bodies' true
  motion at every tracker period; both always visible, the anchor never lost.

What is not (the pipeline's own, exactly as without the oracle): the topology (the
reasoner), the segmentation (the scenario's segmenter: the label image by default), the
parts' points, boxes and extents (the boxes turned onto the true orientation about their
own centres), the grasp candidates (from the points, towards the anchor's true face normal,
levered about the true hinge), and everything downstream: grasp selection, the reach and its
planner, the manifold, replanning, screw refinement, compliance and control.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageLabel16I
from scipy.optimize import linear_sum_assignment

from relafford_drake.config import PerceptionConfig, TrackerConfig
from relafford_drake.errors import ScenarioError
from relafford_drake.graph import (
    JointType,
    OrientedBox,
    PartObservation,
    PerceptionState,
    RelationalGraph,
    ScrewAxis,
    Topology,
    TrackedPoses,
    TrackerState,
)
from relafford_drake.perception.relational import graph_with_axis, observe_parts
from relafford_drake.systems.latency import LatencyLog
from relafford_drake.systems.perception_system import PerceptionSystem

# Perception's frame is turned onto the true link's axes only when they are this close
# (deg); a link whose axes are not its part's (a model frame at an angle to its geometry)
# keeps perception's orientation, and the graph says so (OracleGraph.turned).
MAX_TURN_DEG = 30.0


@dataclass(frozen=True)
class OracleBodies:
    """Where the truth is in the plant: the bodies (their indices in ``body_poses``) of the
    object's root link O, of the anchor (the task joint's parent) and of the primary (the
    link the cup seals to), and the task joint's truth in O (``JointGroundTruth``)."""

    root: int
    anchor: int
    primary: int
    joint: object


@dataclass(frozen=True)
class OracleGraph(RelationalGraph):
    """A relational graph made from ground truth (evaluation only): besides the graph, the
    frames P and A in their true bodies' frames (Lp, La), which the oracle tracker carries
    along with the bodies, and whether each frame could be turned onto its body's axes."""

    X_LpP: RigidTransform = dataclasses.field(default_factory=RigidTransform)
    X_LaA: RigidTransform = dataclasses.field(default_factory=RigidTransform)
    turned: tuple[bool, bool] = (True, True)  # (primary, anchor)


def oracle_bodies(station) -> OracleBodies:
    """The truth of ``station``'s object (a simulated station; the hardware one has none)."""
    gt = station.ground_truth
    if gt is None:
        raise ScenarioError("oracle: true needs a simulated station (it reads ground truth)")
    plant, obj = gt.plant, gt.object
    joint = plant.GetJointByName(obj.joint.name, gt.object_instance)
    return OracleBodies(
        root=int(gt.root_body().index()),
        anchor=int(joint.parent_body().index()),
        primary=int(plant.GetBodyByName(obj.grasp_link, gt.object_instance).index()),
        joint=obj.joint,
    )


def true_axis_W(bodies: OracleBodies, body_poses) -> tuple[np.ndarray, np.ndarray]:
    """The task joint's direction (positive opens) and a point on it, in W, now."""
    X_WO = body_poses[bodies.root]
    return X_WO.rotation() @ np.asarray(bodies.joint.axis_O, float), X_WO @ np.asarray(
        bodies.joint.point_O, float
    )


def nearest_link_axes(R_WL: RotationMatrix, R_WB: RotationMatrix) -> RotationMatrix:
    """The rotation nearest ``R_WB`` whose axes are the link L's own axes, signed and
    permuted (a proper rotation: when the nearest signed permutation is a reflection, the
    axis matched worst is flipped)."""
    M = (R_WL.inverse() @ R_WB).matrix()  # B's axes in L
    rows, cols = linear_sum_assignment(-np.abs(M))
    S = np.zeros((3, 3))
    for i, j in zip(rows, cols, strict=True):
        S[i, j] = 1.0 if M[i, j] >= 0 else -1.0
    if np.linalg.det(S) < 0:
        worst = min(zip(rows, cols, strict=True), key=lambda ij: abs(M[ij]))
        S[worst] = -S[worst]
    return RotationMatrix(R_WL.matrix() @ S)


def _turn_deg(R_a: RotationMatrix, R_b: RotationMatrix) -> float:
    return float(np.degrees((R_a.inverse() @ R_b).ToAngleAxis().angle()))


def turned_part(part: PartObservation, R_WL: RotationMatrix) -> tuple[PartObservation, bool]:
    """``part`` with its frame and box turned onto the link's axes (about their own origins:
    the frame's, the box's centre; the extents and points as perceived); unchanged, and
    False, when the link's axes are further than MAX_TURN_DEG from perception's frame."""
    R = nearest_link_axes(R_WL, part.X_WB.rotation())
    if _turn_deg(R, part.X_WB.rotation()) > MAX_TURN_DEG:
        return part, False
    # The box's axes are the frame's (the anchor's frame is its box) or share them.
    R_box = R @ (part.X_WB.rotation().inverse() @ part.box.X_WB.rotation())
    box = OrientedBox(RigidTransform(R_box, part.box.X_WB.translation()), part.box.extents)
    X_WB = RigidTransform(R, part.X_WB.translation())
    return dataclasses.replace(part, X_WB=X_WB, box=box), True


def oracle_graph(
    topology: Topology,
    primary: PartObservation,
    anchor: PartObservation,
    bodies: OracleBodies,
    body_poses,
    time: float = 0.0,
) -> OracleGraph:
    """The graph of the perceived ``primary`` and ``anchor`` with the truth of ``bodies``
    (at ``body_poses``, this frame's): the frames turned onto their bodies' axes and the
    true joint axis in A (see the module's docstring for what is truth and what is not)."""
    X_WLa, X_WLp = body_poses[bodies.anchor], body_poses[bodies.primary]
    primary, turned_p = turned_part(primary, X_WLp.rotation())
    anchor, turned_a = turned_part(anchor, X_WLa.rotation())
    u_W, p_W = true_axis_W(bodies, body_poses)
    X_AW = anchor.X_WB.inverse()
    joint = JointType(bodies.joint.joint)
    axis = ScrewAxis(joint=joint, u_A=X_AW.rotation() @ u_W, p_A=X_AW @ p_W)
    graph = graph_with_axis(topology, primary, anchor, axis, (), time)
    return OracleGraph(
        **{f.name: getattr(graph, f.name) for f in dataclasses.fields(RelationalGraph)},
        X_LpP=X_WLp.inverse() @ primary.X_WB,
        X_LaA=X_WLa.inverse() @ anchor.X_WB,
        turned=(turned_p, turned_a),
    )


def _body_poses_port(system: LeafSystem):
    return system.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))


class OraclePerceptionSystem(PerceptionSystem):
    """The PerceptionSystem whose graph is :func:`oracle_graph`: the parts observed in the
    camera's images as perception does, then given their true orientations and the true
    joint axis from the plant's ``body_poses`` (evaluation only).

    .. pydrake_system::

        name: OraclePerceptionSystem
        input_ports:
        - color_image
        - depth_image_32f
        - label_image
        - topology
        - body_poses
        output_ports:
        - perception
    """

    def __init__(
        self,
        calibration,
        segmenter,
        config: PerceptionConfig | None = None,
        latency: LatencyLog | None = None,
        *,
        bodies: OracleBodies,
    ):
        super().__init__(calibration, segmenter, config, latency)
        self._bodies = bodies
        self._body_poses = _body_poses_port(self)

    def build_graph(self, context, topology: Topology) -> RelationalGraph:
        primary, anchor, _ = observe_parts(topology, self._segmenter, *self.frame(context))
        return oracle_graph(
            topology, primary, anchor, self._bodies, self._body_poses.Eval(context),
            context.get_time(),
        )  # fmt: skip


class OraclePoseTracker(LeafSystem):
    """The PoseTracker's outputs from the truth (evaluation only): at each tracker period the
    graph's frames P and A carried by their bodies' poses in ``body_poses``, both visible.

    The camera and hand inputs are declared so that it takes the PoseTracker's place in the
    pipeline unchanged; they are never read (no image is rendered for it). ``vacuum`` keeps
    ``held_once`` as the PoseTracker does.

    .. pydrake_system::

        name: OraclePoseTracker
        input_ports:
        - depth_image_32f
        - label_image
        - perception
        - X_WE_measured
        - vacuum
        - body_poses
        output_ports:
        - tracked_poses
    """

    def __init__(
        self,
        calibration=None,
        segmenter=None,
        config: TrackerConfig | None = None,
        latency: LatencyLog | None = None,
        *,
        bodies: OracleBodies,
    ):
        super().__init__()
        config = config or TrackerConfig()
        self._bodies = bodies
        self.DeclareAbstractInputPort("depth_image_32f", AbstractValue.Make(ImageDepth32F()))
        self.DeclareAbstractInputPort("label_image", AbstractValue.Make(ImageLabel16I()))
        self._perception = self.DeclareAbstractInputPort(
            "perception", AbstractValue.Make(PerceptionState())
        )
        self.DeclareAbstractInputPort("X_WE_measured", AbstractValue.Make(RigidTransform()))
        self._vacuum = self.DeclareVectorInputPort("vacuum", 1)
        self._body_poses = _body_poses_port(self)
        self._state = self.DeclareAbstractState(AbstractValue.Make(TrackerState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(config.period, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)  # for unit tests
        self.DeclareStateOutputPort("tracked_poses", self._state)

    def _update(self, context, state) -> None:
        graph = self._perception.Eval(context).graph
        if graph is None:
            return
        if not isinstance(graph, OracleGraph):
            raise TypeError("the OraclePoseTracker follows an OracleGraph only")
        prev: TrackerState = context.get_abstract_state(self._state).get_value()
        poses = self._body_poses.Eval(context)
        tracked = TrackedPoses(
            time=context.get_time(),
            X_WP=poses[self._bodies.primary] @ graph.X_LpP,
            X_WA=poses[self._bodies.anchor] @ graph.X_LaA,
            primary_visible=True,
            anchor_visible=True,
            anchor_rmse=0.0,
        )
        held = self._vacuum.Eval(context)[0] > 0.5
        new = TrackerState(poses=tracked, held_once=prev.held_once or held)
        state.get_mutable_abstract_state(self._state).set_value(new)


def oracle_stages(station) -> dict:
    """The pipeline stages the oracle replaces (``make_pipeline(stages=...)``), reading the
    truth of ``station``'s object."""
    bodies = oracle_bodies(station)
    return {
        "perception": functools.partial(OraclePerceptionSystem, bodies=bodies),
        "pose_tracker": functools.partial(OraclePoseTracker, bodies=bodies),
    }
