"""Replanner: creates the manifold plan at grasp and re-instantiates it when the anchor moves,
when the hand's own motion shows a different screw, when a traversal ends short, or on a stall.

The screw refinement (beyond the paper) exists because an axis rule's hinge line a few
centimetres off makes the compliant arm fight the door until the seal tears: while the part is
held, the hand's poses in the tracked anchor frame trace the real joint, so the replanner fits
the screw to them (``planning.replanning.refine_screw``) and plans the rest of the motion on it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from relafford_drake.config import ReplannerConfig
from relafford_drake.graph import (
    Action,
    AxisRule,
    Direction,
    JointType,
    ManifoldProgress,
    PerceptionState,
    Phase,
    ReplannerState,
    ScrewAxis,
    SequencerStatus,
    TrackerState,
)
from relafford_drake.kinematics.axis_rules import front_face_edges
from relafford_drake.planning.replanning import (
    achieved_coordinate,
    anchor_moved,
    arc_residual,
    hand_lag,
    hand_turn,
    initial_plan,
    joint_path,
    pose_moved,
    probe_axis,
    refine_screw,
    replan,
    resumed_plan,
    return_plan,
    turning_axis,
    without_turn_about_axis,
)
from relafford_drake.systems.latency import LatencyLog


def probe_first(topology) -> bool:
    """Whether a probe can tell this relation's joint: a door, lid or drawer being opened,
    the axis rules whose part's first motion is along its face's normal (the probe's straight
    pull). Not a slider (prismatic on ``shared_edge``: a sash moves in its own plane, and a
    pull off its face only strains the seal)."""
    rule = AxisRule(topology.axis_rule)
    return (
        topology.direction is Direction.OPEN
        and topology.action is not Action.PRESS
        and rule in (AxisRule.FAR_EDGE_OF_FRONT, AxisRule.SHARED_EDGE, AxisRule.FRONT_NORMAL)
        and not (rule is AxisRule.SHARED_EDGE and topology.joint == JointType.PRISMATIC)
    )


class Replanner(LeafSystem):
    """Plan v0 when execution starts; v1, v2… whenever the anchor drifts past δ or δ_R
    (RelAfford6D §3.3), and beyond the paper: at most ``max_refinements`` times when the screw
    fitted to the hand's motion (past ``refine_min_rotation_deg`` / ``refine_min_translation``)
    departs from the plan's axis in ``refine_confirmations`` consecutive updates, at most
    ``max_completions`` times when a traversal ends with the joint short of its target, and
    once when the hand stalls behind its command (a second stall is the failure ``stalled``).
    Each plan carries the IK-chained joint path that guides differential IK's null space.

    .. pydrake_system::

        name: Replanner
        input_ports:
        - perception
        - tracked_poses
        - X_WE_measured
        - sequencer_status
        - manifold_progress
        - robot_state
        output_ports:
        - manifold_plan
        - replanner_status
    """

    def __init__(
        self,
        period: float,
        robot: MultibodyPlant,
        ee_frame,
        config: ReplannerConfig | None = None,
        latency: LatencyLog | None = None,
    ):
        super().__init__()
        config = config or ReplannerConfig()
        # The arm's own model, to chain IK along each plan (the null-space guide).
        self._robot = robot
        self._frame = ee_frame
        self._n = robot.num_positions()
        self._tolerance = (np.radians(config.revolute_tolerance_deg), config.prismatic_tolerance)
        on = config.enabled
        self._max_completions = config.max_completions if on else 0
        self._max_translation = config.max_translation if on else np.inf
        self._max_rotation = np.radians(config.max_rotation_deg) if on else np.inf
        self._stall_distance = config.stall_distance
        self._stall_time = config.stall_time
        self._max_stall_replans = 1 if on else 0
        self._reverse_below = (np.radians(config.reverse_below_deg), config.reverse_below)
        self._max_refinements = config.max_refinements if on else 0
        self._max_regrasps = config.max_regrasps if on else 0
        self._regrasp_motion = (
            np.radians(config.regrasp_min_rotation_deg),
            config.regrasp_min_translation,
        )
        # The joints that move the hand (the fingers do not): their limits bound the reach.
        context = robot.CreateDefaultContext()
        J = robot.CalcJacobianSpatialVelocity(
            context,
            JacobianWrtVariable.kQDot,
            ee_frame,
            np.zeros(3),
            robot.world_frame(),
            robot.world_frame(),
        )
        self._arm = np.linalg.norm(J, axis=0) > 1e-9
        lower, upper = robot.GetPositionLowerLimits(), robot.GetPositionUpperLimits()
        finite = np.isfinite(lower) & np.isfinite(upper) & self._arm
        self._limits = (
            lower,
            upper,
            finite,
            config.limit_fraction * np.where(finite, upper - lower, 0.0),
        )
        # Least motion before a fit counts: (revolute rad, prismatic m).
        self._refine_motion = (
            np.radians(config.refine_min_rotation_deg),
            config.refine_min_translation,
        )
        self._refine_angle = np.radians(config.refine_angle_deg)
        self._refine_distance = config.refine_distance
        self._refine_residual = config.refine_max_residual
        self._refine_plan_residual = config.refine_plan_residual
        self._refine_anchor_quiet = config.refine_anchor_quiet
        self._max_anchor_replans = config.max_anchor_replans
        self._refine_twist = np.radians(config.refine_twist_deg)
        self._probe = config.probe and on
        self._probe_distance = config.probe_distance
        self._probe_settings = dict(
            revolute_above_deg=config.probe_revolute_above_deg,
            max_angle_deg=config.probe_max_angle_deg,
        )
        self._probe_return = (config.probe_return_moved, np.radians(config.probe_return_moved_deg))
        self._refine_confirmations = max(1, config.refine_confirmations)
        self._max_axis_switches = config.max_axis_switches if on else 0
        self._hypothesis_turn = (
            np.radians(config.hypothesis_min_rotation_deg),
            np.radians(config.hypothesis_max_angle_deg),
        )
        self._track_jump = (
            np.radians(config.hypothesis_track_jump_deg),
            config.hypothesis_track_jump,
        )
        self._hypothesis_drag = config.hypothesis_anchor_moved
        self._hypothesis_residual = config.hypothesis_max_residual
        self._latency = latency or LatencyLog()
        self._perception = self.DeclareAbstractInputPort(
            "perception", AbstractValue.Make(PerceptionState())
        )
        self._tracked = self.DeclareAbstractInputPort(
            "tracked_poses", AbstractValue.Make(TrackerState())
        )
        self._X_WE = self.DeclareAbstractInputPort(
            "X_WE_measured", AbstractValue.Make(RigidTransform())
        )
        self._status = self.DeclareAbstractInputPort(
            "sequencer_status", AbstractValue.Make(SequencerStatus())
        )
        self._progress = self.DeclareAbstractInputPort(
            "manifold_progress", AbstractValue.Make(ManifoldProgress())
        )
        self._robot_state = self.DeclareVectorInputPort("robot_state", 2 * self._n)
        self._state = self.DeclareAbstractState(AbstractValue.Make(ReplannerState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)  # for unit tests
        state_only = {self.abstract_state_ticket(self._state)}
        # The current ManifoldPlan, or None before execution.
        self.DeclareAbstractOutputPort(
            "manifold_plan",
            lambda: AbstractValue.Make(None),
            lambda context, out: out.set_value(self._current(context).plan),
            prerequisites_of_calc=state_only,
        )
        # Counters, the pipeline's estimate of the achieved coordinate, and a failure.
        self.DeclareStateOutputPort("replanner_status", self._state)

    def _current(self, context) -> ReplannerState:
        return context.get_abstract_state(self._state).get_value()

    def _update(self, context, state) -> None:
        status: SequencerStatus = self._status.Eval(context)
        current: ReplannerState = context.get_abstract_state(self._state).get_value()
        if status.phase != Phase.EXECUTE:
            if status.phase == Phase.RELEASE and status.regrasp and not current.regrasp:
                # The sequencer lets go to grasp again (the seal tore, ``regrasp_ready``):
                # a regrasp like one asked for, from the coordinate achieved.
                new = _regrasp(current, current.q_achieved or 0.0)
                state.get_mutable_abstract_state(self._state).set_value(new)
            return
        if (
            current.t_execute is not None
            and status.t_phase != current.t_execute
            and not current.regrasp
        ):
            # A new execution that is no regrasp: the sequencer let go of a grasp that held
            # something else and holds another candidate now. Plan afresh from it.
            current = ReplannerState()
        if current.failure is not None:
            return
        graph = self._perception.Eval(context).graph
        tracked: TrackerState = self._tracked.Eval(context)
        X_WA = tracked.poses.X_WA if tracked.poses else graph.X_WA
        if current.plan is not None and AxisRule(graph.topology.axis_rule) == AxisRule.OWN_AXIS:
            # The body's turn about the part's own axis is noise to registration, and no
            # motion of the manifold (see without_turn_about_axis).
            X_WA = without_turn_about_axis(current.plan, X_WA)
        # A copy: an input port's RigidTransform is a view of the end-effector system's
        # output cache, rewritten in place at the next evaluation, and it is kept in the plan.
        X_WE = RigidTransform(self._X_WE.Eval(context))
        q_target = graph.topology.q_target
        t = context.get_time()
        X_AE = X_WA.inverse() @ X_WE
        if current.regrasp and status.t_phase == current.t_execute:
            return  # the sequencer has not let go yet
        if current.plan is None:
            probing = self._probes(graph)
            if probing:
                # The probe: straight back along the cup's axis, away from the face it holds.
                v_A = X_WA.rotation().inverse() @ (-X_WE.rotation().matrix()[:, 2])
                axis = ScrewAxis(JointType.PRISMATIC, v_A, np.zeros(3))
                plan = initial_plan(X_WA, axis, X_WE, self._probe_distance, t)
            else:
                plan = initial_plan(X_WA, graph.axis, X_WE, q_target, t)
            new = ReplannerState(
                plan=plan,
                hand_samples=(X_AE,),
                t_execute=status.t_phase,
                X_WA_last=X_WA,
                X_WE_last=X_WE,
                probing=probing,
            )
        elif current.regrasp:
            # A new grasp after a regrasp: go on from the coordinate achieved before it.
            q_done = current.q_achieved or 0.0
            new = replace(
                current,
                plan=resumed_plan(current.plan, X_WA, X_WE, q_target, q_done, t),
                regrasp=False,
                t_execute=status.t_phase,
                q_at_grasp=q_done,
                hand_samples=(X_AE,),
                stalled_since=None,
                refine_votes=0,
                hypothesis_votes=0,
                hand_turn_A=None,
                anchor_drag_W=None,
                X_WA_last=X_WA,
                X_WE_last=X_WE,
            )
        else:
            # Record the hand's pose in the anchor frame, for the screw refinement; only while
            # the anchor stays where the plan has it (within 1 cm): while it is knocked, and
            # until a replan re-bases the plan, the tracked frame lags the object and the
            # samples would fit the knock, not the joint. Then the record starts again.
            if current.probing:
                # The probe's second: the hand in the anchor frame where the probe began (a
                # jittering anchor track would restart the record every update), and the
                # tracked anchor with it (``_probe_step`` may read the hand against it).
                samples = current.hand_samples + (current.plan.X_WA.inverse() @ X_WE,)
                current = replace(current, probe_anchors=current.probe_anchors + (X_WA,))
            else:
                quiet = (
                    np.linalg.norm(X_WA.translation() - current.plan.X_WA.translation())
                    <= self._refine_anchor_quiet
                )
                samples = current.hand_samples + (X_AE,) if quiet else (X_AE,)
            current = replace(current, hand_samples=samples)
            if current.probe_found is not None:
                new = self._return_step(context, current, X_WA, X_WE, q_target, t)
            elif current.probing:
                new = self._probe_step(context, graph, current, X_WA, X_WE, q_target, t)
            else:
                new = self._next(context, graph, current, tracked, X_WA, X_WE, q_target, t)
        if new.probing:
            new = replace(new, q_achieved=None)  # the probe's pull is no joint coordinate
        elif new.plan is not None:
            q_achieved = round(float(achieved_coordinate(new.plan, X_WA, X_WE)), 4)
            new = replace(new, q_achieved=q_achieved)
        ready = (
            new.plan is not None
            and not new.probing
            and new.q_achieved is not None
            and self._can_regrasp(new, new.q_achieved)
        )
        new = replace(new, regrasp_ready=ready)
        if new.plan is not current.plan:
            q = self._robot_state.Eval(context)[: self._n]
            with self._latency.time("replan_ik"):
                q_path = joint_path(self._robot, self._frame, new.plan, q)
            new = replace(new, plan=replace(new.plan, q_path=q_path))
        state.get_mutable_abstract_state(self._state).set_value(new)

    def _probes(self, graph) -> bool:
        """Whether this execution starts with a probe (``probe_first``)."""
        return bool(self._probe and probe_first(graph.topology))

    def _probe_step(self, context, graph, current, X_WA, X_WE, q_target, t) -> ReplannerState:
        """While the probe pulls: once its traversal is done, or the hand stalls behind it
        (``stall_distance`` for ``stall_time``), read the joint off the hand's motion
        (``probe_axis``) and plan the whole motion on it, counted from the grasp. A probe
        that finds another joint type than the topology's, or no motion, leaves the
        perceived axis (the stall and wrong-part logic then take over)."""
        over, since = self._traversal_over(context, current, X_WE, t)
        if not over:
            return (
                replace(current, stalled_since=since) if since != current.stalled_since else current
            )
        hypotheses = tuple(h for h in graph.axis_hypotheses if h.joint == graph.axis.joint)
        if AxisRule(graph.topology.axis_rule) == AxisRule.FAR_EDGE_OF_FRONT:
            # A door may hinge on any edge of the face it is on: the probe's turn decides.
            hypotheses += front_face_edges(graph.primary, graph.anchor, graph.axis.joint)
        with self._latency.time("probe"):
            found = probe_axis(current.hand_samples, graph.axis, hypotheses, **self._probe_settings)
            moved = found.motion >= 0.5 * self._probe_distance
            if moved and (found.joint != graph.axis.joint or found.source == "none"):
                # The hand went at least half the pull but turned too little to tell, or
                # about no edge, where the probe began. A light body tips up under a lid
                # that the stiff cup holds level (the hand then turns nothing in the world):
                # against the tracked body it turned about the lid's hinge. (Not when the
                # part held the hand back, 1 cm of a real laptop's stiff screen: then the
                # tracked body's jitter is all that turns.)
                live = probe_axis(
                    self._against_anchor(current),
                    graph.axis,
                    hypotheses,
                    **self._probe_settings,
                )
                if live.joint == graph.axis.joint and live.source != "none":
                    found = live
        axis = (
            found.axis if found.joint == graph.axis.joint and found.source != "none" else graph.axis
        )
        if axis is not graph.axis:
            # Judged against the true joint like a refinement (evaluation.RefinedTruth).
            current = replace(
                current, probes=current.probes + 1, refined_axis=axis, X_WA_refined=X_WA
            )
        if pose_moved(current.plan.X_WA, X_WA, *self._probe_return):
            # The pull moved the body (a light box tips up on its lid held level): back to
            # where the probe began first, so that it settles (``_return_step``).
            return replace(
                current,
                plan=return_plan(current.plan, X_WE, t),
                probe=found,
                probe_found=axis,
                stalled_since=None,
            )
        probed = replace(
            current,
            plan=replace(current.plan, axis=axis),
            probing=False,
            probe=found,
            stalled_since=None,
        )
        return replace(probed, plan=replan(probed.plan, X_WA, X_WE, q_target, t))

    def _traversal_over(self, context, current, X_WE, t) -> tuple[bool, float | None]:
        """Whether the current (probe or return) traversal is over: done, or the hand has
        lagged it by ``stall_distance`` for ``stall_time``; and since when it lags (None:
        it does not)."""
        progress: ManifoldProgress = self._progress.Eval(context)
        since = current.stalled_since
        if hand_lag(current.plan, progress.q_commanded, X_WE) > self._stall_distance:
            since = t if since is None else since
        else:
            since = None
        stalled = since is not None and t - since >= self._stall_time
        return bool(progress.done or stalled), since

    @staticmethod
    def _against_anchor(current) -> tuple:
        """The probe's hand poses in the anchor frame tracked with each (``probe_anchors``;
        ``hand_samples`` are in the frame where the probe began)."""
        X_WA0 = current.plan.X_WA
        anchors = (X_WA0,) + current.probe_anchors
        anchors = anchors[len(anchors) - len(current.hand_samples) :]
        return tuple(
            X_WA.inverse() @ X_WA0 @ X_AE
            for X_WA, X_AE in zip(anchors, current.hand_samples, strict=True)
        )

    def _return_step(self, context, current, X_WA, X_WE, q_target, t) -> ReplannerState:
        """While the hand goes back to where the probe began: once there (or stalled), the
        whole motion on the axis the probe found, from this grasp pose and the body where
        the tracker has it now."""
        over, since = self._traversal_over(context, current, X_WE, t)
        if not over:
            return replace(current, stalled_since=since)
        plan = replace(
            initial_plan(X_WA, current.probe_found, X_WE, q_target, t),
            version=current.plan.version + 1,
        )
        return replace(
            current,
            plan=plan,
            probing=False,
            probe_found=None,
            stalled_since=None,
            hand_samples=(X_WA.inverse() @ X_WE,),
            X_WA_last=X_WA,
            X_WE_last=X_WE,
        )

    def _next(self, context, graph, current, tracked, X_WA, X_WE, q_target, t) -> ReplannerState:
        """The replan triggers in order: the held part turns about another axis hypothesis,
        the anchor moved, the fitted screw departs from the plan's, the hand stalls, the
        traversal ended short."""
        switched = self._test_hypotheses(graph, current, X_WA, X_WE, q_target, t)
        if switched.plan is not current.plan:
            return switched
        current = switched
        if (
            tracked.poses
            and tracked.poses.anchor_visible
            and anchor_moved(current.plan, X_WA, self._max_translation, self._max_rotation)
        ):
            if current.replans >= self._max_anchor_replans:
                return replace(
                    current,
                    failure=(
                        f"unstable: the anchor kept moving after {current.replans} replans "
                        "(the object is being pushed, or its tracking slides)"
                    ),
                )
            with self._latency.time("replan"):
                plan = replan(current.plan, X_WA, X_WE, q_target, t)
            return replace(
                current,
                plan=plan,
                replans=current.replans + 1,
                stalled_since=None,
                hand_samples=(X_WA.inverse() @ X_WE,),
                refine_votes=0,
            )
        refined = self._refine(current, X_WA, X_WE, q_target, t)
        if refined.plan is not current.plan:
            return refined
        current = refined
        progress: ManifoldProgress = self._progress.Eval(context)
        if progress.done and self._at_target(current.plan, X_WA, X_WE, q_target):
            # Nothing left to follow: a hand that lags there (a lid at its stop) is no stall.
            return (
                current if current.stalled_since is None else replace(current, stalled_since=None)
            )
        q = self._robot_state.Eval(context)[: self._n]
        new = self._check_stall(current, progress.q_commanded, X_WA, X_WE, t, q)
        # A traversal that ends with the hand lagging far behind it is a stall, not a short
        # one: the arm could not follow (its reach ends, its elbow straight), and planning the
        # remainder from there, again and again, only hid it (a laptop's screen left at 0.69
        # of 1.05 rad, "done"). The stall's own course (a replan, then a regrasp) takes it.
        lagging = new.stalled_since is not None or new.regrasp
        if new.plan is current.plan and new.failure is None and progress.done and not lagging:
            new = self._complete(new, X_WA, X_WE, q_target, t)
        return new

    def _test_hypotheses(self, graph, current: ReplannerState, X_WA, X_WE, q_target, t):
        """Axis hypotheses (beyond the paper): perception left the joint undecided among a few
        axes (``RelationalGraph.axis_hypotheses``: a lid that shows no hinge cue, on the edge
        a prior guessed); once the hand has turned about another of them since the grasp, in
        ``refine_confirmations`` consecutive updates, plan the rest on that one (from the hand,
        the achieved coordinate measured on it). The turn is summed update by update, leaving
        out those in which the anchor's track jumped (``hypothesis_track_jump_deg``): a
        laptop's base whose track jumped 15 degrees as its screen rose looked like a turn
        about another edge. And only once the pull has dragged the body, summed over the
        same updates (``hypothesis_anchor_moved``): a wrong hinge moves the body, the right
        one the part; and with the hand on that hypothesis's arc (``arc_residual``).
        Before the screw refinement, which then fits the line on it. Returns ``current``
        with its sums updated, with a new plan when it switches."""
        plan = current.plan
        if (
            graph is None
            or not graph.axis_hypotheses
            or plan.axis.joint != JointType.REVOLUTE
            or current.axis_switches >= self._max_axis_switches
            or current.refinements > 0
        ):
            return current
        axes = (graph.axis, *graph.axis_hypotheses)
        turn = np.zeros(3) if current.hand_turn_A is None else current.hand_turn_A
        drag = np.zeros(3) if current.anchor_drag_W is None else current.anchor_drag_W
        X_AE = X_WA.inverse() @ X_WE
        if current.X_WA_last is not None and not pose_moved(
            current.X_WA_last, X_WA, self._track_jump[1], self._track_jump[0]
        ):
            X_AE_last = current.X_WA_last.inverse() @ current.X_WE_last
            turn = turn + hand_turn(X_AE_last, X_AE)
            drag = drag + (X_WA.translation() - current.X_WA_last.translation())
        current = replace(
            current, hand_turn_A=turn, anchor_drag_W=drag, X_WA_last=X_WA, X_WE_last=X_WE
        )
        i = turning_axis(turn, axes, *self._hypothesis_turn)
        if np.linalg.norm(drag) < self._hypothesis_drag:
            i = None
        elif i is not None and i != current.hypothesis:
            residual = arc_residual(axes[i], plan.X_AE_grasp, X_AE, turn)
            if residual > self._hypothesis_residual:
                i = None
        if i is None or i == current.hypothesis:
            return replace(current, hypothesis_votes=0) if current.hypothesis_votes else current
        votes = current.hypothesis_votes + 1
        if votes < self._refine_confirmations:
            return replace(current, hypothesis_votes=votes)
        return replace(
            current,
            plan=replan(plan, X_WA, X_WE, q_target, t, axis=axes[i]),
            hypothesis=i,
            axis_switches=current.axis_switches + 1,
            hypothesis_votes=0,
            refined_axis=axes[i],
            X_WA_refined=X_WA,
            stalled_since=None,
            refine_votes=0,
        )

    def _refine(self, current: ReplannerState, X_WA, X_WE, q_target, t) -> ReplannerState:
        """Online screw refinement (beyond the paper): once the hand has moved far enough
        since the grasp, fit the screw to its poses in the anchor frame; when the fit departs
        from the plan's axis in ``refine_confirmations`` consecutive updates, plan the
        remainder on it (from the hand's pose, the achieved coordinate measured on the fitted
        axis from the grasp). Returns ``current`` itself when nothing changes."""
        plan = current.plan
        if (
            current.refinements >= self._max_refinements
            or plan.axis.joint == JointType.HELICAL
            or len(current.hand_samples) < 3
        ):
            return current
        prismatic = plan.axis.joint == JointType.PRISMATIC
        # The n-th refinement waits for n times the least motion: a longer arc, a better fit.
        least = (current.refinements + 1) * self._refine_motion[prismatic]
        with self._latency.time("refine"):
            fit = refine_screw(plan.axis, current.hand_samples, q_target, self._refine_twist)
        departs = (
            fit is not None
            and fit.motion >= least
            and fit.residual <= self._refine_residual
            and (
                self._refine_plan_residual <= 0.0
                or fit.plan_residual >= max(self._refine_plan_residual, 2.0 * fit.residual)
            )
            and (
                fit.angle > self._refine_angle
                or (not prismatic and fit.distance > self._refine_distance)
            )
        )
        votes = current.refine_votes + 1 if departs else 0
        if votes < self._refine_confirmations:
            return (
                current if votes == current.refine_votes else replace(current, refine_votes=votes)
            )
        return replace(
            current,
            plan=replan(plan, X_WA, X_WE, q_target, t, axis=fit.axis),
            refinements=current.refinements + 1,
            refined_axis=fit.axis,
            X_WA_refined=X_WA,
            refine_votes=0,
            stalled_since=None,
        )

    def at_joint_limit(self, q: np.ndarray) -> bool:
        """Whether an arm joint of ``q`` is within ``limit_fraction`` of its range from a
        limit (the fingers do not count)."""
        lower, upper, finite, tol = self._limits
        q = np.asarray(q, float)
        near = (q - lower <= tol) | (upper - q <= tol)
        return bool(np.any(near & finite))

    def _check_stall(
        self,
        current: ReplannerState,
        q_commanded: float,
        X_WA,
        X_WE,
        t: float,
        q: np.ndarray | None = None,
    ) -> ReplannerState:
        """Count how long the hand lags its command (``q_commanded``, the trajectory source's
        total coordinate); replan once (in the opposite sense when the part has not moved at
        all), then fail. Beyond the paper: when the part has moved since the grasp and the
        arm stalls at a joint limit, or stalls again after the replan, ask for a regrasp
        instead (at most ``max_regrasps`` times)."""
        plan = current.plan
        lag = hand_lag(plan, q_commanded, X_WE)
        if lag <= self._stall_distance:
            return (
                current if current.stalled_since is None else replace(current, stalled_since=None)
            )
        since = t if current.stalled_since is None else current.stalled_since
        prismatic = plan.axis.joint == JointType.PRISMATIC
        q_done = achieved_coordinate(plan, X_WA, X_WE)
        limited = q is not None and self.at_joint_limit(q)
        can_regrasp = self._can_regrasp(current, q_done)
        # An arm at its joint limit cannot catch up: regrasp without waiting (the longer it
        # strains against the part there, the likelier the seal tears).
        waited = t - since >= self._stall_time
        # Only there: a hand that lags for another reason (a jam, a slow arm) is not helped by
        # a new grasp, and reaching again next to a stuck part risks knocking it.
        if can_regrasp and limited:
            return _regrasp(current, q_done)
        if not waited:
            return replace(current, stalled_since=since)
        if current.stall_replans < self._max_stall_replans:
            # Plan the remainder from where the hand is (the next update fills the IK path);
            # stuck from the start, the other way round.
            axis = None
            if abs(q_done) < self._reverse_below[prismatic]:
                axis = replace(plan.axis, u_A=-np.asarray(plan.axis.u_A))
            return replace(
                current,
                # From the live anchor: a knock that has not yet crossed the anchor threshold
                # also makes the hand lag.
                plan=replan(plan, X_WA, X_WE, plan.q_offset + plan.q_goal, t, axis=axis),
                stall_replans=current.stall_replans + 1,
                stalled_since=None,
            )
        if can_regrasp:
            # Stalled again after the replan, with the part well on its way: the arm cannot
            # take it further from this grasp (its reach, the part's weight on the cup):
            # grasp it again where it now is.
            return _regrasp(current, q_done)
        return replace(
            current,
            stalled_since=since,
            failure=(
                f"stalled: the hand lagged its manifold command by {100 * lag:.1f} cm for "
                f"{t - since:.1f} s (after {current.stall_replans} stall replan)"
            ),
        )

    def _can_regrasp(self, current: ReplannerState, q_done: float) -> bool:
        """Whether a regrasp may follow now: one left, and the part moved at least the
        regrasp motion (``regrasp_min_rotation_deg`` / ``regrasp_min_translation``) since
        this grasp, to ``q_done`` on the current plan's axis."""
        prismatic = current.plan.axis.joint == JointType.PRISMATIC
        return bool(
            current.regrasps < self._max_regrasps
            and abs(q_done - current.q_at_grasp) >= self._regrasp_motion[prismatic]
        )

    def _at_target(self, plan, X_WA, X_WE, q_target) -> bool:
        """Whether the joint, measured from the hand's motion relative to the anchor, is within
        the replanner's tolerance of ``q_target``."""
        tol = self._tolerance[plan.axis.joint == JointType.PRISMATIC]
        return abs(q_target - achieved_coordinate(plan, X_WA, X_WE)) <= tol

    def _complete(self, current: ReplannerState, X_WA, X_WE, q_target, t) -> ReplannerState:
        """The traversal is over; if the joint lags the target (measured from the hand's
        motion relative to the anchor), plan the remainder from where it is."""
        # (Called at the traversal's end, which ``_next`` has found short of the target.)
        if current.completions >= self._max_completions:
            return current
        plan = replan(current.plan, X_WA, X_WE, q_target, t)
        return replace(current, plan=plan, completions=current.completions + 1, stalled_since=None)


def _regrasp(current: ReplannerState, q_done: float) -> ReplannerState:
    """``current`` asking the sequencer for a regrasp, with the coordinate achieved so far."""
    return replace(
        current,
        regrasp=True,
        regrasps=current.regrasps + 1,
        stalled_since=None,
        q_achieved=round(float(q_done), 4),
    )
