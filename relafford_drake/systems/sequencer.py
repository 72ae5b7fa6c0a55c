"""Sequencer: perceive → reach → grasp → execute → release → done (or failed), with a log.

It owns the phase and the end-effector command: during the reach a joint-space min-jerk
transit to the IK pre-grasp, then the joint-space approach to the IK grasp (as end-effector
poses, corrected by the tracked part's motion since perception); during
execution it passes the manifold trajectory through; on release it backs off along the
approach axis. Every phase change and the failure reason are recorded.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from relafford_drake.errors import UnreachablePoseError
from relafford_drake.graph import (
    PerceptionState,
    Phase,
    ReplannerState,
    SequencerStatus,
    TrackerState,
)
from relafford_drake.kinematics.manifolds import manifold_pose, min_jerk
from relafford_drake.planning.grasp_ik import plan_grasp_configuration
from relafford_drake.systems.latency import LatencyLog


def interpolate_pose(X0: RigidTransform, X1: RigidTransform, s: float) -> RigidTransform:
    """Straight-line position and slerped orientation between two poses, s ∈ [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    q0 = X0.rotation().ToQuaternion()
    q1 = X1.rotation().ToQuaternion()
    q = Quaternion(q0.slerp(s, q1).wxyz())
    p = (1 - s) * X0.translation() + s * X1.translation()
    return RigidTransform(RotationMatrix(q), p)


@dataclass(frozen=True)
class SequencerMemory:
    """The sequencer's abstract state."""

    status: SequencerStatus = SequencerStatus()
    X_WE_command: RigidTransform = RigidTransform()
    # Joint-space command while reaching (None: the end-effector command is in charge).
    q_command: np.ndarray | None = None
    suction_on: bool = False
    # Reach: joint-space transit q0 → q_pre over [t0, t0 + T], then approach over T_approach.
    q_start: np.ndarray | None = None
    q_pre: np.ndarray | None = None
    q_grasp: np.ndarray | None = None
    T_transit: float = 0.0
    X_PG: RigidTransform | None = None  # grasp frame in the primary part's frame
    X_WG_final: RigidTransform | None = None
    X_WE_release: RigidTransform | None = None
    t_done: float | None = None  # when the manifold traversal first reported completion


class Sequencer(LeafSystem):
    """The episode's state machine.

    .. pydrake_system::

        name: Sequencer
        input_ports:
        - perception
        - tracked_poses
        - robot_state
        - X_WE_measured
        - vacuum
        - manifold_plan
        - manifold_X_WE_desired
        - manifold_progress
        output_ports:
        - X_WE_desired
        - suction_command
        - status
    """

    def __init__(
        self,
        robot: MultibodyPlant,
        ee_frame,
        period: float,
        X_WE_initial: RigidTransform,
        q_initial: np.ndarray,
        pregrasp_distance: float = 0.1,
        approach_time: float = 1.2,
        grasp_timeout: float = 1.5,
        settle_time: float = 0.3,
        release_distance: float = 0.08,
        release_time: float = 1.0,
        transit_speed: float = 1.2,
        regrasp_distance: float = 0.02,
        latency: LatencyLog | None = None,
    ):
        super().__init__()
        self._robot = robot
        self._frame = ee_frame
        self._robot_context = robot.CreateDefaultContext()
        self._n = robot.num_positions()
        self._pregrasp = pregrasp_distance
        self._approach_time = approach_time
        self._grasp_timeout = grasp_timeout
        self._settle = settle_time
        self._release_distance = release_distance
        self._release_time = release_time
        self._transit_speed = transit_speed
        self._regrasp = regrasp_distance
        self._latency = latency or LatencyLog()

        self._perception = self.DeclareAbstractInputPort(
            "perception", AbstractValue.Make(PerceptionState())
        )
        self._tracked = self.DeclareAbstractInputPort(
            "tracked_poses", AbstractValue.Make(TrackerState())
        )
        self._robot_state = self.DeclareVectorInputPort("robot_state", 2 * self._n)
        self._X_WE = self.DeclareAbstractInputPort(
            "X_WE_measured", AbstractValue.Make(RigidTransform())
        )
        self._vacuum = self.DeclareVectorInputPort("vacuum", 1)
        self._plan = self.DeclareAbstractInputPort(
            "manifold_plan", AbstractValue.Make(ReplannerState())
        )
        self._manifold_pose = self.DeclareAbstractInputPort(
            "manifold_X_WE_desired", AbstractValue.Make(RigidTransform())
        )
        self._progress = self.DeclareVectorInputPort("manifold_progress", 2)
        self._memory = self.DeclareAbstractState(
            AbstractValue.Make(SequencerMemory(X_WE_command=X_WE_initial))
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)  # for unit tests
        # Outputs depend on the state only (no feedthrough), which breaks the loops through
        # the station (command → vacuum → sequencer).
        state_only = {self.abstract_state_ticket(self._memory)}
        self.DeclareAbstractOutputPort(
            "X_WE_desired",
            lambda: AbstractValue.Make(RigidTransform()),
            self._calc_pose,
            prerequisites_of_calc=state_only,
        )
        self.DeclareVectorOutputPort(
            "suction_command", 1, self._calc_suction, prerequisites_of_calc=state_only
        )
        self.DeclareAbstractOutputPort(
            "status",
            lambda: AbstractValue.Make(SequencerStatus()),
            self._calc_status,
            prerequisites_of_calc=state_only,
        )
        self._q_initial = np.asarray(q_initial, float)
        self.DeclareVectorOutputPort(
            "q_desired", self._n, self._calc_q, prerequisites_of_calc=state_only
        )
        self.DeclareVectorOutputPort(
            "use_joint_command", 1, self._calc_use_joint, prerequisites_of_calc=state_only
        )
        self.DeclareAbstractOutputPort(
            "use_robot_state",
            lambda: AbstractValue.Make(False),
            self._calc_use_robot_state,
            prerequisites_of_calc=state_only,
        )

    # -- outputs --------------------------------------------------------------------------
    def memory(self, context) -> SequencerMemory:
        """The sequencer's state (phase, commands, the hand's pose at release)."""
        return context.get_abstract_state(self._memory).get_value()

    def _calc_pose(self, context, output) -> None:
        m = self.memory(context)
        output.set_value(m.X_WE_command)

    def _calc_suction(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, 1.0 if self.memory(context).suction_on else 0.0)

    def _calc_status(self, context, output) -> None:
        output.set_value(self.memory(context).status)

    def _calc_q(self, context, output: BasicVector) -> None:
        q = self.memory(context).q_command
        output.SetFromVector(self._q_initial if q is None else q)

    def _joint_mode(self, context) -> bool:
        m = self.memory(context)
        return m.q_command is not None or m.status.phase == Phase.PERCEIVE

    def _calc_use_joint(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, 1.0 if self._joint_mode(context) else 0.0)

    def _calc_use_robot_state(self, context, output) -> None:
        # Differential IK restarts from the measured joints until it takes over.
        output.set_value(self._joint_mode(context))

    # -- the state machine ----------------------------------------------------------------
    def _fk(self, q: np.ndarray) -> RigidTransform:
        self._robot.SetPositions(self._robot_context, q)
        return self._frame.CalcPoseInWorld(self._robot_context)

    @staticmethod
    def _enter(m: SequencerMemory, phase: Phase, t: float, failure: str | None = None, **kw):
        log = m.status.log + ({"phase": phase.value, "t": round(t, 3)},)
        status = SequencerStatus(phase=phase, t_phase=t, log=log, failure=failure)
        return replace(m, status=status, **kw)

    def _update(self, context, state) -> None:
        with self._latency.time("control"):
            m = self._step(context, self.memory(context))
        state.get_mutable_abstract_state(self._memory).set_value(m)

    def _step(self, context, m: SequencerMemory) -> SequencerMemory:
        t = context.get_time()
        phase = m.status.phase
        if not m.status.log:
            m = self._enter(m, Phase.PERCEIVE, t)
        if phase == Phase.PERCEIVE:
            return self._perceive(context, m, t)
        if phase == Phase.REACH:
            return self._reach(context, m, t)
        if phase == Phase.GRASP:
            return self._grasp(context, m, t)
        if phase == Phase.EXECUTE:
            return self._execute(context, m, t)
        if phase == Phase.RELEASE:
            return self._release(context, m, t)
        return m

    def _perceive(self, context, m: SequencerMemory, t: float) -> SequencerMemory:
        perception: PerceptionState = self._perception.Eval(context)
        if perception.failure:
            return self._enter(m, Phase.FAILED, t, failure=perception.failure)
        graph = perception.graph
        if graph is None:
            return m
        return self._plan_reach(context, m, t, graph.X_WG, Phase.REACH)

    def _plan_reach(
        self, context, m: SequencerMemory, t: float, X_WG: RigidTransform, phase: Phase
    ) -> SequencerMemory:
        """IK for a grasp configuration that can follow the perceived manifold, then reach."""
        graph = self._perception.Eval(context).graph
        q = self._robot_state.Eval(context)[: self._n]
        q_target = graph.topology.q_target
        X_WP = graph.primary.X_WP if m.X_PG is None else X_WG @ m.X_PG.inverse()
        tracked: TrackerState = self._tracked.Eval(context)
        X_WA = tracked.poses.X_WA if tracked.poses else graph.anchor.X_WP

        def path_for(X_WG_rolled):
            return [
                manifold_pose(X_WA, graph.axis, X_WG_rolled, q_target * s)
                for s in np.linspace(0.125, 1.0, 8)
            ]

        try:
            with self._latency.time("grasp_planning"):
                q_pre, q_grasp, X_WG = plan_grasp_configuration(
                    self._robot, self._frame, X_WG, self._pregrasp, path_for, q
                )
        except UnreachablePoseError as e:
            return self._enter(m, Phase.FAILED, t, failure=f"unreachable: {e}")
        T = max(1.5, 1.875 * float(np.max(np.abs(q_pre - q))) / self._transit_speed)
        return self._enter(
            m,
            phase,
            t,
            q_start=q,
            q_pre=q_pre,
            q_grasp=q_grasp,
            T_transit=T,
            X_PG=X_WP.inverse() @ X_WG,
        )

    def _live_grasp(self, context, m: SequencerMemory) -> RigidTransform:
        tracked: TrackerState = self._tracked.Eval(context)
        graph = self._perception.Eval(context).graph
        X_WP = tracked.poses.X_WP if tracked.poses else graph.primary.X_WP
        return X_WP @ m.X_PG

    def _reach(self, context, m: SequencerMemory, t: float) -> SequencerMemory:
        tau = t - m.status.t_phase
        if tau <= m.T_transit:
            q = m.q_start + min_jerk(tau / m.T_transit) * (m.q_pre - m.q_start)
        else:
            # The object moved since perception (it was knocked): plan the reach again.
            X_WG_planned = self._fk(m.q_grasp)
            X_WG = self._live_grasp(context, m)
            if np.linalg.norm(X_WG.translation() - X_WG_planned.translation()) > self._regrasp:
                return self._plan_reach(context, m, t, X_WG, Phase.REACH)
            s = min_jerk((tau - m.T_transit) / self._approach_time)
            q = m.q_pre + s * (m.q_grasp - m.q_pre)
        m = replace(m, q_command=q, X_WE_command=self._fk(q))
        if tau >= m.T_transit + self._approach_time:
            return self._enter(m, Phase.GRASP, t, X_WG_final=m.X_WE_command, suction_on=True)
        return m

    def _grasp(self, context, m: SequencerMemory, t: float) -> SequencerMemory:
        m = replace(m, X_WE_command=m.X_WG_final, suction_on=True)
        if self._vacuum.Eval(context)[0] > 0.5 and t - m.status.t_phase >= 0.2:
            # Hand over to differential IK, from the measured joints.
            return self._enter(m, Phase.EXECUTE, t, q_command=None)
        if t - m.status.t_phase > self._grasp_timeout:
            return self._enter(
                m,
                Phase.FAILED,
                t,
                suction_on=False,
                failure="grasp_failed: the suction cup did not seal on the primary part",
            )
        return m

    def _execute(self, context, m: SequencerMemory, t: float) -> SequencerMemory:
        if self._vacuum.Eval(context)[0] < 0.5:
            return self._enter(
                m,
                Phase.FAILED,
                t,
                suction_on=False,
                failure="grasp_lost: vacuum dropped during execution",
            )
        tracked: TrackerState = self._tracked.Eval(context)
        if tracked.lost:
            return self._enter(m, Phase.FAILED, t, failure="tracking_lost: anchor not seen")
        if self._plan.Eval(context).plan is None:
            return m
        m = replace(m, X_WE_command=self._manifold_pose.Eval(context))
        if self._progress.Eval(context)[1] >= 1.0:
            t_done = m.t_done if m.t_done is not None else t
            if t - t_done >= self._settle:
                return self._enter(
                    m,
                    Phase.RELEASE,
                    t,
                    suction_on=False,
                    X_WE_release=self._X_WE.Eval(context),
                    t_done=t_done,
                )
            return replace(m, t_done=t_done)
        return replace(m, t_done=None)

    def _release(self, context, m: SequencerMemory, t: float) -> SequencerMemory:
        tau = t - m.status.t_phase
        X_back = m.X_WE_release @ RigidTransform([0.0, 0.0, -self._release_distance])
        m = replace(
            m,
            X_WE_command=interpolate_pose(
                m.X_WE_release, X_back, min_jerk(tau / self._release_time)
            ),
        )
        if tau >= self._release_time:
            return self._enter(m, Phase.DONE, t)
        return m
