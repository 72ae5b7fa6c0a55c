"""PoseTracker: live poses of the primary and anchor parts at the tracker rate (≥ 5 Hz)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageLabel16I
from scipy.spatial import cKDTree

from relafford_drake.config import TrackerConfig
from relafford_drake.graph import PerceptionState, RelationalGraph, TrackedPoses, TrackerState
from relafford_drake.perception.relational import part_points
from relafford_drake.perception.segmentation import PartSegmenter
from relafford_drake.perception.tracking import (
    TemplateTracker,
    arm_exclusion,
    hand_exclusion,
    held_part_follows,
    hidden_by,
    hidden_in_place,
    link_origins,
    plausible_step,
    predicted_part_points,
)
from relafford_drake.sensors import CameraCalibration
from relafford_drake.systems.latency import LatencyLog


class PoseTracker(LeafSystem):
    """Registers each frame's part points to the first frame's (ICP) to follow both parts.

    While the suction cup holds the primary (``vacuum``), the primary follows the hand by the grasp
    offset X_EP taken at sealing time, as the hand hides most of it from the camera; otherwise it is
    registered like the anchor. A vacuum reading says only that the cup sealed on something: once
    the hand has moved, each frame is asked whether the part is still where it was (segmentation by
    motion, ``held_part_follows``); when it is, in ``held_doubts`` frames in a row, the cup holds
    something else (``held_follows`` false), and the primary is reported where it stayed. A
    registration is taken only when it fits (RMSE, fitness) and its step from the last pose is
    plausible (``max_jump``, ``max_jump_deg``): a diverged ICP is an unseen frame, never a pose. The
    anchor is declared lost after ``lost_after`` seconds without a registration, counted only while
    the frame shows it gone from its place: an anchor hidden where it was (the arm over it, a lid
    swung up in front of its body: ``hidden_in_place``) keeps its last pose and is not lost. The ICP
    templates (the first frame's points of each part) are built at the first update after perception
    and kept in the context. With ``track_anchor`` false (the anchor-free ablation) the anchor is
    never registered: it is assumed to stay where perception saw it. A segmenter that segments the
    first frame only (``segments_every_frame`` false: the geometric one) is not asked again: the
    anchor's points are the frame's points near its predicted place, less the robot's hand, and the
    primary, until the robot holds it, moves with the anchor (nothing else has moved it).

    .. pydrake_system::

        name: PoseTracker
        input_ports:
        - depth_image_32f
        - label_image
        - perception
        - X_WE_measured
        - vacuum
        output_ports:
        - tracked_poses
    """

    def __init__(
        self,
        calibration: CameraCalibration,
        segmenter: PartSegmenter,
        config: TrackerConfig | None = None,
        latency: LatencyLog | None = None,
        robot=None,
    ):
        super().__init__()
        config = config or TrackerConfig()
        # The controller's model of the arm (``robot``: a MultibodyPlant of the arm alone):
        # with it, points on any arm link, from the measured joints, are not the object's.
        self._robot = robot
        self._robot_context = robot.CreateDefaultContext() if robot is not None else None
        self._calibration = calibration
        self._K = calibration.intrinsics()
        self._segmenter = segmenter
        # A first-frame-only segmenter is not asked again: parts are cropped by prediction.
        self._by_prediction = not getattr(segmenter, "segments_every_frame", True)
        self._track_anchor = config.track_anchor
        self._min_anchor = config.min_anchor_points
        self._min_primary = config.min_primary_points
        self._max_rmse = config.max_rmse
        self._lost_after = config.lost_after
        self._max_jump = config.max_jump
        self._max_jump_deg = config.max_jump_deg
        self._min_seen_before_hold = config.min_seen_before_hold
        self._held_test_motion = config.held_test_motion
        self._doubts_needed = config.held_doubts
        self._held_test_radius = config.held_test_radius
        self._latency = latency or LatencyLog()
        self._depth = self.DeclareAbstractInputPort(
            "depth_image_32f", AbstractValue.Make(ImageDepth32F())
        )
        self._label = self.DeclareAbstractInputPort(
            "label_image", AbstractValue.Make(ImageLabel16I())
        )
        self._perception = self.DeclareAbstractInputPort(
            "perception", AbstractValue.Make(PerceptionState())
        )
        self._X_WE = self.DeclareAbstractInputPort(
            "X_WE_measured", AbstractValue.Make(RigidTransform())
        )
        self._vacuum = self.DeclareVectorInputPort("vacuum", 1)
        self._robot_state = None
        if robot is not None:
            n = robot.num_positions() + robot.num_velocities()
            self._robot_state = self.DeclareVectorInputPort("robot_state", n)
        self._state = self.DeclareAbstractState(AbstractValue.Make(TrackerState()))
        # (primary, anchor, whole object or None) ICP templates; None until perception has
        # found the graph.
        self._templates = self.DeclareAbstractState(AbstractValue.Make(None))
        self.DeclarePeriodicUnrestrictedUpdateEvent(config.period, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)  # for unit tests
        self.DeclareStateOutputPort("tracked_poses", self._state)

    @property
    def tracks_by_prediction(self) -> bool:
        """Whether later frames are cropped by the predicted template (the segmenter is asked
        only for the first): then the label image is never read after the first frame."""
        return self._by_prediction

    def _update(self, context, state) -> None:
        perception: PerceptionState = self._perception.Eval(context)
        graph = perception.graph
        if graph is None:
            return
        with self._latency.time("tracking"):
            templates = context.get_abstract_state(self._templates).get_value()
            if templates is None:
                primary = TemplateTracker(graph.primary.points_W)
                anchor = TemplateTracker(graph.anchor.points_W)
                templates = (primary, anchor, self._whole_template(graph, primary, anchor))
                state.get_mutable_abstract_state(self._templates).set_value(templates)
            new = self._track(context, graph, *templates)
        state.get_mutable_abstract_state(self._state).set_value(new)

    def _whole_template(self, graph, primary: TemplateTracker, anchor: TemplateTracker):
        """The primary's and the anchor's points as one template, registered until the cup
        first holds the part, where that is needed (else None). Cropped by prediction and
        never held, the primary moves with the anchor (nothing else has moved it): where the
        anchor shows less of itself than the part does and its points leave a motion free,
        the object is registered whole, as one rigid body (a closed laptop's base shows the
        camera only a strip of its front edge under the lid, which ICP rolled 25-90 deg per
        frame while the hand came). An anchor larger than its part is registered alone: the
        test microwave registered whole with its handle stepped 4 cm as the arm passed in
        front, and its first two grasps missed."""
        if not (
            self._by_prediction and anchor.degenerate and len(anchor.points) < len(primary.points)
        ):
            return None
        return TemplateTracker(np.concatenate([graph.primary.points_W, graph.anchor.points_W]))

    def _accepted(self, reg, T_prev: RigidTransform, tracker: TemplateTracker) -> bool:
        """A registration is taken when it fits (RMSE, fitness) and its step from the last
        pose is plausible; otherwise the part counts as unseen in this frame."""
        # Open3D's inlier RMSE is point to point: between two voxel grids of a large part's
        # points (downsampled to at most 2000, voxels of 2-3 cm) it is half a voxel however
        # well they fit, so the bound grows with the template's voxel.
        return (
            reg.rmse <= max(self._max_rmse, 0.6 * tracker.voxel)
            and reg.fitness > 0.3
            and plausible_step(T_prev, reg.T, tracker.centre, self._max_jump, self._max_jump_deg)
        )

    def _track(
        self,
        context,
        graph: RelationalGraph,
        primary_tracker: TemplateTracker,
        anchor_tracker: TemplateTracker,
        whole_tracker: TemplateTracker | None,
    ) -> TrackerState:
        t = context.get_time()
        prev: TrackerState = context.get_abstract_state(self._state).get_value()
        depth = np.array(self._depth.Eval(context).data, copy=False)
        X_WC = self._calibration.X_PC
        held = self._vacuum.Eval(context)[0] > 0.5
        X_WE: RigidTransform = self._X_WE.Eval(context)

        # Anchor: motion of its template since the first frame.
        T_A_prev = prev.poses.X_WA @ graph.X_WA.inverse() if prev.poses else RigidTransform()
        anchor_visible, rmse = False, float("inf")
        T_A = T_A_prev
        pts = ()
        by_prediction = self._by_prediction
        # The label image is rendered only when this frame is segmented again (tracking by
        # prediction crops the depth image by the predicted template instead).
        label = None if by_prediction else self._label.Eval(context).data
        # Points on the robot (its forward kinematics): needed to crop by prediction, and to
        # test a held part; not otherwise.
        on_robot = self._exclusion(context, X_WE) if by_prediction or held else None
        exclude = on_robot if by_prediction else None
        # Never held, the object is registered whole where that is needed (_whole_template).
        whole = whole_tracker is not None and not prev.held_once
        registered = whole_tracker if whole else anchor_tracker
        if self._track_anchor and by_prediction:
            pts = predicted_part_points(
                depth,
                self._K,
                X_WC,
                registered.points,
                T_A_prev,
                exclude=exclude,
                voxel=registered.voxel,
            )
        elif self._track_anchor:
            pts = part_points(
                self._segmenter, graph.topology.anchor, None, depth, label, self._K, X_WC
            )
        if len(pts) >= self._min_anchor:
            # Template points the robot hides (under the hand, behind the arm) are not fitted.
            robot_hides = None if exclude is None else hidden_by(depth, self._K, X_WC, exclude)
            reg = registered.register(pts, T_A_prev, expected=_not(robot_hides))
            seen_enough = not whole or reg.fitted >= self._min_seen_before_hold
            if seen_enough and self._accepted(reg, T_A_prev, registered):
                T_A, rmse, anchor_visible = reg.T, reg.rmse, True
        X_WA = T_A @ graph.X_WA

        # Primary: rigidly in the hand while held (unless the frame shows it stayed where
        # it was: the cup holds something else), else registered to its template.
        X_EP = prev.X_EP
        X_WP_sealed, follows, doubts = prev.X_WP_sealed, prev.held_follows, prev.held_doubts
        primary_visible = False
        if held:
            if X_EP is None:
                X_WP_sealed = prev.poses.X_WP if prev.poses else graph.X_WP
                X_EP = X_WE.inverse() @ X_WP_sealed
                follows, doubts = None, 0
            X_WP = X_WE @ X_EP
            if follows is not False:
                verdict = self._held_verdict(depth, graph, X_WE, X_EP, X_WP_sealed, on_robot)
                if verdict is not None:
                    doubts = doubts + 1 if verdict is False else 0
                    if verdict or doubts >= self._doubts_needed:
                        follows = verdict
            if follows is False:
                X_WP = X_WP_sealed  # the part stayed; the hand took something else
        else:
            X_EP, X_WP_sealed, doubts = None, None, 0
            T_P_prev = prev.poses.X_WP @ graph.X_WP.inverse() if prev.poses else RigidTransform()
            T_P = T_P_prev
            if by_prediction:
                # Not segmented again. Never held, the part has not been moved by the robot,
                # so it moves with the anchor (a knock moves the whole object); once let go,
                # it stays where the hand left it.
                pts_p = ()
                if not prev.held_once:
                    T_P = T_A
            else:
                pts_p = part_points(
                    self._segmenter, graph.topology.primary, None, depth, label, self._K, X_WC
                )
            if len(pts_p) >= self._min_primary:
                reg = primary_tracker.register(pts_p, T_P_prev)
                if self._accepted(reg, T_P_prev, primary_tracker):
                    T_P, primary_visible = reg.T, True
            X_WP = T_P @ graph.X_WP

        hidden = (
            self._track_anchor
            and not anchor_visible
            and hidden_in_place(
                depth,
                self._K,
                X_WC,
                anchor_tracker.points,
                T_A_prev,
                occluders=self._occluders(context, X_WE, on_robot, primary_tracker, X_WP, graph),
            )
        )
        if anchor_visible or hidden or not self._track_anchor:
            lost_since = None
        else:
            lost_since = t if prev.anchor_lost_since is None else prev.anchor_lost_since
        lost = lost_since is not None and t - lost_since >= self._lost_after
        poses = TrackedPoses(
            time=t,
            X_WP=X_WP,
            X_WA=X_WA,
            primary_visible=primary_visible,
            anchor_visible=anchor_visible,
            anchor_rmse=rmse,
        )
        return TrackerState(
            poses=poses,
            X_EP=X_EP,
            anchor_lost_since=lost_since,
            lost=lost,
            held_once=prev.held_once or held,
            X_WP_sealed=X_WP_sealed,
            held_follows=follows if held else None,
            held_doubts=doubts,
        )

    def _held_verdict(self, depth, graph, X_WE, X_EP, X_WP_sealed, on_robot) -> bool | None:
        """Whether the held primary moved with the hand (perception/tracking.py:
        ``held_part_follows``), once the hand has carried its centre ``held_test_motion``
        from where it sealed; None before, or when the frame cannot tell."""
        X_WE_sealed = X_WP_sealed @ X_EP.inverse()
        T_hand = X_WE @ X_WE_sealed.inverse()
        T_sealed = X_WP_sealed @ graph.X_WP.inverse()
        centre = T_sealed @ graph.primary.points_W.mean(axis=0)
        if np.linalg.norm(T_hand @ centre - centre) < self._held_test_motion:
            return None
        points = graph.primary.points_W @ T_sealed.rotation().matrix().T + T_sealed.translation()
        # The cup holds what lies under it: the points around the seal, not a mask's far reach.
        near = np.linalg.norm(points - X_WE_sealed.translation(), axis=1) <= self._held_test_radius
        points = points[near]
        return held_part_follows(
            depth, self._K, self._calibration.X_PC, points, T_hand, exclude=on_robot
        )

    def _occluders(self, context, X_WE, on_robot, primary_tracker, X_WP, graph):
        """Points → mask of those explained as something in front of the anchor: on the robot
        (its joints), or near the primary where the tracker has it now."""
        robot = on_robot if on_robot is not None else self._exclusion(context, X_WE)
        T_P = X_WP @ graph.X_WP.inverse()
        primary = cKDTree(primary_tracker.points @ T_P.rotation().matrix().T + T_P.translation())

        def explained(points):
            d, _ = primary.query(points, distance_upper_bound=0.02)
            return robot(points) | np.isfinite(d)

        return explained

    def _exclusion(self, context, X_WE):
        """Points → mask of those on the robot: its hand, and with the arm's model, every link
        at the measured joints."""
        hand = hand_exclusion(X_WE)
        if self._robot is None:
            return hand
        q = self._robot_state.Eval(context)[: self._robot.num_positions()]
        return arm_exclusion(link_origins(self._robot, self._robot_context, q), hand)


def _not(mask):
    """Points → the negation of ``mask`` (points → bool), or None for None."""
    return None if mask is None else (lambda points: ~mask(points))
