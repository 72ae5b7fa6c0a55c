"""Replanner: creates the manifold plan at grasp and re-instantiates it when the anchor moves."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from relafford_drake.graph import (
    JointType,
    PerceptionState,
    Phase,
    ReplannerState,
    SequencerStatus,
    TrackerState,
)
from relafford_drake.planning.replanning import (
    achieved_coordinate,
    anchor_moved,
    initial_plan,
    joint_path,
    replan,
)
from relafford_drake.systems.latency import LatencyLog


class Replanner(LeafSystem):
    """Plan v0 when execution starts; v1, v2… whenever the anchor drifts past δ or δ_R, and
    (at most ``max_completions`` times) when a traversal ends with the joint short of its
    target by more than the tolerance.

    .. pydrake_system::

        name: Replanner
        input_ports:
        - perception
        - tracked_poses
        - X_WE_measured
        - sequencer_status
        - manifold_progress
        - robot_state (only with a robot model)
        output_ports:
        - manifold_plan
    """

    def __init__(
        self,
        period: float,
        max_translation: float = 0.05,
        max_rotation: float = np.radians(10.0),
        latency: LatencyLog | None = None,
        revolute_tolerance: float = np.radians(2.0),
        prismatic_tolerance: float = 0.01,
        max_completions: int = 2,
        robot=None,
        ee_frame=None,
    ):
        super().__init__()
        # The arm's own model, to chain IK along each plan (null-space guide); optional.
        self._robot = robot
        self._frame = ee_frame
        self._tolerance = (revolute_tolerance, prismatic_tolerance)
        self._max_completions = max_completions
        self._max_translation = max_translation
        self._max_rotation = max_rotation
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
        self._progress = self.DeclareVectorInputPort("manifold_progress", 2)
        n = robot.num_positions() if robot is not None else 0
        self._robot_state = self.DeclareVectorInputPort("robot_state", 2 * n) if n else None
        self._state = self.DeclareAbstractState(AbstractValue.Make(ReplannerState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)  # for unit tests
        self.DeclareStateOutputPort("manifold_plan", self._state)

    def _update(self, context, state) -> None:
        status: SequencerStatus = self._status.Eval(context)
        if status.phase != Phase.EXECUTE:
            return
        current: ReplannerState = context.get_abstract_state(self._state).get_value()
        graph = self._perception.Eval(context).graph
        tracked: TrackerState = self._tracked.Eval(context)
        X_WA = tracked.poses.X_WA if tracked.poses else graph.anchor.X_WP
        X_WE = self._X_WE.Eval(context)
        t = context.get_time()
        new = current
        if current.plan is None:
            new = ReplannerState(
                plan=initial_plan(X_WA, graph.axis, X_WE, graph.topology.q_target, t), replans=0
            )
        elif (
            tracked.poses
            and tracked.poses.anchor_visible
            and anchor_moved(current.plan, X_WA, self._max_translation, self._max_rotation)
        ):
            with self._latency.time("replan"):
                plan = replan(current.plan, X_WA, X_WE, graph.topology.q_target, t)
            new = replace(current, plan=plan, replans=current.replans + 1)
        elif self._progress.Eval(context)[1] >= 1.0 and current.completions < self._max_completions:
            # The traversal is over; if the joint lags the target (measured from the hand's
            # motion relative to the anchor), plan the remainder from where it is.
            q_target = graph.topology.q_target
            q_done = achieved_coordinate(current.plan, X_WA, X_WE)
            tol = self._tolerance[current.plan.axis.joint == JointType.PRISMATIC]
            if abs(q_target - q_done) > tol:
                plan = replan(current.plan, X_WA, X_WE, q_target, t)
                new = replace(current, plan=plan, completions=current.completions + 1)
        if new is not current:
            if self._robot is not None and new.plan is not current.plan:
                q = self._robot_state.Eval(context)[: self._robot.num_positions()]
                with self._latency.time("replan_ik"):
                    q_path = joint_path(self._robot, self._frame, new.plan, q)
                new = replace(new, plan=replace(new.plan, q_path=q_path))
            state.get_mutable_abstract_state(self._state).set_value(new)
