"""Sequencer: perceive → reach → grasp → execute → release → done (or failed), with a log.

A state machine and nothing else. Each phase has an action (the joint command and the vacuum
while in it) and a table of transitions (condition → next phase, with the entry data the next
phase needs). Per-phase data is typed (:class:`ReachData`, :class:`GraspData`, ...). The
sequencer never carries poses it does not produce: during execution the manifold trajectory
reaches differential IK directly, and the sequencer only selects, through Drake's
``PortSwitch``, whether its own joint-space command or differential IK drives the arm
(``control_mode``), and tells differential IK when to restart from the measured joints
(``reset_diff_ik``), as manipulation's clutter planner does.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, InputPortIndex, LeafSystem

from relafford_drake.config import ReplannerConfig, SequencerConfig
from relafford_drake.errors import PlanningError, UnreachablePoseError
from relafford_drake.graph import (
    Action,
    JointType,
    ManifoldProgress,
    PerceptionState,
    Phase,
    PlannedJointPath,
    RelationalGraph,
    ReplannerState,
    SequencerStatus,
    SharedWhenCopied,
    TrackerState,
)
from relafford_drake.kinematics.manifolds import min_jerk
from relafford_drake.planning.collision_free import ReachPlanner, perceived_obstacles
from relafford_drake.planning.grasp_ik import solve_pose_ik
from relafford_drake.planning.reach import (
    ReachPlan,
    path_command,
    plan_reach,
    plan_reach_to_candidates,
    plan_release,
    reach_command,
)
from relafford_drake.systems.latency import LatencyLog

# Inputs of the pipeline's command switch (a PortSwitch; index 0 is its selector), in the
# order the pipeline declares them.
JOINT_TRAJECTORY = InputPortIndex(1)
DIFFERENTIAL_IK = InputPortIndex(2)
COMMAND_SWITCH_INPUTS = ("joint_trajectory", "differential_ik")


@dataclass(frozen=True)
class PerceiveData:
    """Holding still where the arm started."""


@dataclass(frozen=True)
class ReachData:
    plan: ReachPlan
    # How many times this reach was planned again because the part moved in the approach.
    rereaches: int = 0


@dataclass(frozen=True)
class GraspData:
    q_grasp: np.ndarray
    # The grasp pushed ``seal_advance`` further along the cup's axis (None: no IK for it).
    q_advanced: np.ndarray | None = None
    # The command when the vacuum first read a seal (None: not yet), and when.
    q_sealed: np.ndarray | None = None
    t_sealed: float | None = None
    # Which of the perceived grasp candidates this is, and how many there are.
    candidate: int = 0
    candidates: int = 1


@dataclass(frozen=True)
class ExecuteData:
    q_grasp: np.ndarray
    # When the manifold traversal first reported completion (None: not yet).
    t_done: float | None = None
    # The grasp candidate held, and how many there are.
    candidate: int = 0
    candidates: int = 1


@dataclass(frozen=True)
class ReleaseData:
    # Joint waypoints of the straight back-off, from where the arm let go.
    path: tuple
    # The failure to report once the arm has backed off (None: the episode is done).
    failure: str | None = None
    # Grasp the part again once the arm has backed off (the replanner asked for a regrasp).
    regrasp: bool = False
    # Reach for this grasp candidate once the arm has backed off (the last one held
    # something other than the part).
    retry: int | None = None


@dataclass(frozen=True)
class StoppedData:
    """Done or failed: hold ``q_hold`` with the vacuum off."""

    q_hold: np.ndarray


PhaseData = PerceiveData | ReachData | GraspData | ExecuteData | ReleaseData | StoppedData


@dataclass(frozen=True)
class SequencerMemory(SharedWhenCopied):
    """The sequencer's abstract state: status, the phase's data and its current commands."""

    status: SequencerStatus = SequencerStatus()
    data: PhaseData = PerceiveData()
    q_command: np.ndarray | None = None
    # The command switch's input in charge (an InputPortIndex's int: those do not copy).
    control_mode: int = int(JOINT_TRAJECTORY)
    reset_diff_ik: bool = True
    suction_on: bool = False


@dataclass(frozen=True)
class Inputs:
    """What the sequencer reads in one step."""

    t: float
    tau: float  # time in the current phase
    perception: PerceptionState
    tracked: TrackerState
    q: np.ndarray
    vacuum: bool
    planner: ReplannerState
    progress: ManifoldProgress


@dataclass(frozen=True)
class Transition:
    """When ``when(inputs, memory)`` is truthy, go to ``to``; ``enter(inputs, memory)`` gives
    the next phase's data (it may raise UnreachablePoseError: the sequencer then fails with
    ``unreachable``). For ``FAILED``, a string returned by ``when`` is the failure reason."""

    when: Callable
    to: Phase
    enter: Callable | None = None


# How near its target (rad, m) the part must be, by the replanner's estimate, for execution
# to count as finished when the anchor is lost from view: the replanner's own tolerance.
TARGET_TOLERANCE = (
    np.radians(ReplannerConfig.revolute_tolerance_deg),
    ReplannerConfig.prismatic_tolerance,
)


def at_target(i: Inputs) -> bool:
    """Whether the replanner's achieved coordinate has the part at its target (past it,
    for a lift, which is taken beyond its vertical)."""
    graph = i.perception.graph
    q = i.planner.q_achieved
    if graph is None or q is None:
        return False
    target = graph.topology.q_target
    tol = TARGET_TOLERANCE[graph.topology.joint == JointType.PRISMATIC]
    if graph.topology.action == Action.LIFT and np.sign(q - target) == np.sign(target):
        return True
    return bool(abs(q - target) <= tol)


class Sequencer(LeafSystem):
    """The episode's state machine.

    .. pydrake_system::

        name: Sequencer
        input_ports:
        - perception
        - tracked_poses
        - robot_state
        - vacuum
        - replanner_status
        - manifold_progress
        output_ports:
        - q_desired
        - control_mode
        - reset_diff_ik
        - suction_command
        - status
        - reach_path
    """

    def __init__(
        self,
        robot: MultibodyPlant,
        ee_frame,
        period: float,
        config: SequencerConfig | None = None,
        latency: LatencyLog | None = None,
        add_robot=None,
    ):
        super().__init__()
        self._robot = robot
        # ``add_robot(plant, parser)`` adds the arm's own model for the collision-free transit
        # (planning/collision_free.py); None: straight transits.
        self._add_robot = add_robot
        self._frame = ee_frame
        self._robot_context = robot.CreateDefaultContext()
        self._n = robot.num_positions()
        self._config = config or SequencerConfig()
        self._latency = latency or LatencyLog()

        self._perception = self.DeclareAbstractInputPort(
            "perception", AbstractValue.Make(PerceptionState())
        )
        self._tracked = self.DeclareAbstractInputPort(
            "tracked_poses", AbstractValue.Make(TrackerState())
        )
        self._robot_state = self.DeclareVectorInputPort("robot_state", 2 * self._n)
        self._vacuum = self.DeclareVectorInputPort("vacuum", 1)
        self._planner = self.DeclareAbstractInputPort(
            "replanner_status", AbstractValue.Make(ReplannerState())
        )
        self._progress = self.DeclareAbstractInputPort(
            "manifold_progress", AbstractValue.Make(ManifoldProgress())
        )
        self._memory = self.DeclareAbstractState(AbstractValue.Make(SequencerMemory()))
        # The first phase starts at initialization, holding the measured joints.
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)  # for unit tests
        # Outputs depend on the state only (no feedthrough), which breaks the loops through
        # the station (command → vacuum → sequencer).
        state_only = {self.abstract_state_ticket(self._memory)}
        self.DeclareVectorOutputPort(
            "q_desired", self._n, self._calc_q, prerequisites_of_calc=state_only
        )
        self.DeclareAbstractOutputPort(
            "control_mode",
            lambda: AbstractValue.Make(JOINT_TRAJECTORY),
            lambda context, out: out.set_value(InputPortIndex(self.memory(context).control_mode)),
            prerequisites_of_calc=state_only,
        )
        self.DeclareAbstractOutputPort(
            "reset_diff_ik",
            lambda: AbstractValue.Make(True),
            lambda context, out: out.set_value(self.memory(context).reset_diff_ik),
            prerequisites_of_calc=state_only,
        )
        self.DeclareVectorOutputPort(
            "suction_command", 1, self._calc_suction, prerequisites_of_calc=state_only
        )
        self.DeclareAbstractOutputPort(
            "status",
            lambda: AbstractValue.Make(SequencerStatus()),
            lambda context, out: out.set_value(self.memory(context).status),
            prerequisites_of_calc=state_only,
        )
        # The reach being followed, sampled in joint space (None outside the reach phase).
        self.DeclareAbstractOutputPort(
            "reach_path",
            lambda: AbstractValue.Make(None),
            lambda context, out: out.set_value(self._reach_path(self.memory(context))),
            prerequisites_of_calc=state_only,
        )
        c = self._config
        # The table: per phase, its transitions in priority order.
        self._transitions: dict[Phase, tuple[Transition, ...]] = {
            Phase.PERCEIVE: (
                Transition(lambda i, m: i.perception.failure, Phase.FAILED),
                Transition(lambda i, m: i.perception.graph is not None, Phase.REACH, self._reach),
            ),
            Phase.REACH: (
                # The part moved since the reach was planned (it was knocked): plan it again.
                Transition(self._part_moved, Phase.REACH, self._reach),
                Transition(
                    lambda i, m: i.tau >= m.data.plan.T_transit + c.approach_time,
                    Phase.GRASP,
                    self._grasp,
                ),
            ),
            Phase.GRASP: (
                Transition(
                    lambda i, m: (
                        i.vacuum
                        and m.data.t_sealed is not None
                        and i.t - m.data.t_sealed >= c.grasp_hold_time
                    ),
                    Phase.EXECUTE,
                    lambda i, m: ExecuteData(
                        q_grasp=m.data.q_sealed,
                        candidate=m.data.candidate,
                        candidates=m.data.candidates,
                    ),
                ),
                # No seal: reach for the next grasp candidate, if there is one.
                Transition(
                    lambda i, m: (
                        i.tau > c.grasp_timeout and m.data.candidate + 1 < m.data.candidates
                    ),
                    Phase.REACH,
                    lambda i, m: self._reach(i, m, first=m.data.candidate + 1),
                ),
                Transition(
                    lambda i, m: (
                        i.tau > c.grasp_timeout
                        and "grasp_failed: the suction cup did not seal on the primary part"
                        + (
                            f" ({m.data.candidates} grasp candidates)"
                            if m.data.candidates > 1
                            else ""
                        )
                    ),
                    Phase.FAILED,
                ),
            ),
            Phase.EXECUTE: (
                # The cup holds something other than the part (the camera sees the part stay
                # where it was as the hand moves; or the hand stalled, or the seal tore,
                # before the part moved): let go and try the next candidate, or fail.
                Transition(
                    self._wrong_part,
                    Phase.RELEASE,
                    lambda i, m: self._release(
                        i,
                        failure=self._wrong_part_failure(i, m),
                        retry=self._next_candidate(m),
                    ),
                ),
                # The seal tore with the part well on its way: grasp it again where it is
                # now and go on (a vacuum gripper's controller reads the drop, too).
                Transition(
                    lambda i, m: (
                        not i.vacuum and i.planner.regrasp_ready and self._plan_is_current(i, m)
                    ),
                    Phase.RELEASE,
                    lambda i, m: self._release(i, regrasp=True),
                ),
                Transition(
                    lambda i, m: not i.vacuum and "grasp_lost: vacuum dropped during execution",
                    Phase.FAILED,
                ),
                # The anchor out of sight (an opened lid hides its body): let go and back
                # off; with the part already at its target, that is the end of the task.
                Transition(
                    lambda i, m: i.tracked.lost,
                    Phase.RELEASE,
                    lambda i, m: self._release(
                        i,
                        failure=None if at_target(i) else "tracking_lost: anchor not seen",
                    ),
                ),
                # The arm cannot follow further from this grasp: release, back off, regrasp.
                Transition(
                    self._regrasp_requested,
                    Phase.RELEASE,
                    lambda i, m: self._release(i, regrasp=True),
                ),
                # Execution cannot go on (the hand stalled twice): release, back off, fail.
                Transition(
                    lambda i, m: i.planner.failure is not None,
                    Phase.RELEASE,
                    lambda i, m: self._release(i, failure=i.planner.failure),
                ),
                Transition(
                    lambda i, m: m.data.t_done is not None and i.t - m.data.t_done >= c.settle_time,
                    Phase.RELEASE,
                    lambda i, m: self._release(i),
                ),
            ),
            Phase.RELEASE: (
                Transition(
                    lambda i, m: i.tau >= c.release_time and m.data.failure,
                    Phase.FAILED,
                ),
                Transition(
                    lambda i, m: i.tau >= c.release_time and m.data.regrasp,
                    Phase.REACH,
                    self._reach,
                ),
                Transition(
                    lambda i, m: i.tau >= c.release_time and m.data.retry is not None,
                    Phase.REACH,
                    lambda i, m: self._reach(i, m, first=m.data.retry),
                ),
                Transition(lambda i, m: i.tau >= c.release_time, Phase.DONE),
            ),
            Phase.DONE: (),
            Phase.FAILED: (),
        }
        self._actions: dict[Phase, Callable] = {
            Phase.PERCEIVE: lambda i, m: self._command(m, m.q_command),
            Phase.REACH: lambda i, m: self._command(
                m, reach_command(m.data.plan, i.tau, c.approach_time)
            ),
            Phase.GRASP: self._press,
            Phase.EXECUTE: self._execute,
            Phase.RELEASE: lambda i, m: self._command(
                m, path_command(m.data.path, min_jerk(i.tau / c.release_time))
            ),
            Phase.DONE: lambda i, m: self._command(m, m.data.q_hold),
            Phase.FAILED: lambda i, m: self._command(m, m.data.q_hold),
        }

    # -- state and outputs -----------------------------------------------------------------
    def memory(self, context) -> SequencerMemory:
        """The sequencer's state (phase, phase data, commands)."""
        return context.get_abstract_state(self._memory).get_value()

    def _calc_q(self, context, output: BasicVector) -> None:
        q = self.memory(context).q_command
        output.SetFromVector(np.zeros(self._n) if q is None else q)

    def _reach_path(self, m: SequencerMemory, samples: int = 40) -> PlannedJointPath | None:
        """The reach ``m`` follows (transit, then approach), as the commands it gives."""
        if not isinstance(m.data, ReachData):
            return None
        plan, approach = m.data.plan, self._config.approach_time
        taus = np.linspace(0.0, plan.T_transit + approach, samples)
        return PlannedJointPath(
            t_planned=m.status.t_phase,
            times=m.status.t_phase + taus,
            qs=np.array([reach_command(plan, tau, approach) for tau in taus]),
            collision_free=plan.transit is not None,
        )

    def _calc_suction(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, 1.0 if self.memory(context).suction_on else 0.0)

    # -- the machine -----------------------------------------------------------------------
    def _initialize(self, context, state) -> None:
        t = context.get_time()
        q = self._robot_state.Eval(context)[: self._n].copy()
        status = SequencerStatus(
            phase=Phase.PERCEIVE,
            t_phase=t,
            log=({"phase": Phase.PERCEIVE.value, "t": round(t, 3)},),
        )
        state.get_mutable_abstract_state(self._memory).set_value(
            SequencerMemory(status=status, data=PerceiveData(), q_command=q)
        )

    def _update(self, context, state) -> None:
        with self._latency.time("control"):
            m = self._step(self._read(context), self.memory(context))
        state.get_mutable_abstract_state(self._memory).set_value(m)

    def _read(self, context) -> Inputs:
        t = context.get_time()
        return Inputs(
            t=t,
            tau=t - self.memory(context).status.t_phase,
            perception=self._perception.Eval(context),
            tracked=self._tracked.Eval(context),
            q=self._robot_state.Eval(context)[: self._n].copy(),
            vacuum=bool(self._vacuum.Eval(context)[0] > 0.5),
            planner=self._planner.Eval(context),
            progress=self._progress.Eval(context),
        )

    def _step(self, i: Inputs, m: SequencerMemory) -> SequencerMemory:
        if m.q_command is None:  # not initialized (a unit test's forced update)
            m = replace(m, q_command=i.q, status=replace(m.status, log=_log(m.status, i.t)))
        for transition in self._transitions[m.status.phase]:
            verdict = transition.when(i, m)
            if not verdict:
                continue
            if transition.to == Phase.FAILED:
                return self._fail(i, m, verdict if isinstance(verdict, str) else None)
            try:
                data = transition.enter(i, m) if transition.enter else StoppedData(q_hold=i.q)
            except UnreachablePoseError as e:
                return self._fail(i, m, f"unreachable: {e}")
            except PlanningError as e:
                return self._fail(i, m, f"reach_planning_failed: {e}")
            m = self._enter(m, transition.to, i.t, data)
            i = replace(i, tau=0.0)
            break
        return self._actions[m.status.phase](i, m)

    @staticmethod
    def _enter(m: SequencerMemory, phase: Phase, t: float, data, failure=None):
        status = SequencerStatus(
            phase=phase,
            t_phase=t,
            log=_log(m.status, t, phase),
            failure=failure,
            regrasp=isinstance(data, ReleaseData) and data.regrasp,
        )
        return replace(m, status=status, data=data)

    def _fail(self, i: Inputs, m: SequencerMemory, reason: str | None) -> SequencerMemory:
        """Stop where the arm is, vacuum off, and say why."""
        reason = reason or (m.data.failure if isinstance(m.data, ReleaseData) else None)
        m = self._enter(m, Phase.FAILED, i.t, StoppedData(q_hold=i.q), failure=reason)
        return self._command(m, i.q)

    @staticmethod
    def _command(m: SequencerMemory, q, suction: bool = False) -> SequencerMemory:
        return replace(
            m,
            q_command=q,
            control_mode=int(JOINT_TRAJECTORY),
            reset_diff_ik=True,
            suction_on=suction,
        )

    # -- phase entries and actions ---------------------------------------------------------
    def _reach(self, i: Inputs, m: SequencerMemory, first: int = 0) -> ReachData:
        """Plan the reach to the perceived grasp candidates from ``first`` on (corrected by the
        tracked part's motion): the first the arm can follow along the whole manifold; when
        the part moved during the approach, to the same grasp on it again.

        For a regrasp (the replanner asked for one), the manifold checked is what remains of
        the motion, on the replanner's current axis."""
        graph: RelationalGraph = i.perception.graph
        X_WP = self._live_primary(i, graph)
        axis, q_goal = graph.axis, graph.topology.q_target
        if i.planner.regrasp and i.planner.plan is not None:
            axis = i.planner.plan.axis
            q_goal = q_goal - (i.planner.q_achieved or 0.0)
        X_WA = i.tracked.poses.X_WA if i.tracked.poses else graph.X_WA
        planner = None
        if self._add_robot is not None and self._config.planner.enabled:
            # The perceived parts where the tracker sees them now, and the table.
            planner = ReachPlanner(
                self._add_robot,
                perceived_obstacles(graph, X_WP, X_WA),
                self._config.planner,
                self._latency,
            )
            if not planner.is_free(i.q):
                # The arm is already at the part (a re-reach from the approach, a regrasp
                # after the back-off), inside the boxes' padding: that transit is short and
                # goes straight, as the approach does (its plan has no ``transit``).
                planner = None
        with self._latency.time("grasp_planning"):
            if isinstance(m.data, ReachData):  # the same grasp, on the part where it went
                plan = plan_reach(
                    self._robot,
                    self._frame,
                    X_WP @ m.data.plan.X_PG,
                    X_WP,
                    X_WA,
                    axis,
                    q_goal,
                    i.q,
                    self._config,
                    planner=planner,
                )
                plan = replace(plan, candidate=m.data.plan.candidate)
            else:
                moved = X_WP @ graph.X_WP.inverse()
                plan = plan_reach_to_candidates(
                    self._robot,
                    self._frame,
                    tuple(moved @ X for X in graph.grasps),
                    X_WP,
                    X_WA,
                    axis,
                    q_goal,
                    i.q,
                    self._config,
                    first=first,
                    planner=planner,
                )
        rereaches = m.data.rereaches + 1 if isinstance(m.data, ReachData) else 0
        return ReachData(plan=plan, rereaches=rereaches)

    def _grasp(self, i: Inputs, m: SequencerMemory) -> GraspData:
        """At the grasp pose, with the configuration that presses ``seal_advance`` further."""
        plan = m.data.plan
        q_advanced = None
        if self._config.seal_advance > 0.0:
            self._robot.SetPositions(self._robot_context, plan.q_grasp)
            X_WE = self._frame.CalcPoseInWorld(self._robot_context)
            X_WEa = X_WE @ RigidTransform([0.0, 0.0, self._config.seal_advance])
            try:
                q_advanced = solve_pose_ik(
                    self._robot, self._frame, X_WEa, plan.q_grasp, what="seal advance"
                )
            except UnreachablePoseError:
                q_advanced = None  # press no further than the grasp
        graph = i.perception.graph if i is not None else None
        return GraspData(
            q_grasp=plan.q_grasp,
            q_advanced=q_advanced,
            candidate=plan.candidate,
            candidates=len(graph.grasps) if graph is not None else 1,
        )

    def _press(self, i: Inputs, m: SequencerMemory) -> SequencerMemory:
        """Hold the grasp with the vacuum on; with no seal after ``seal_settle``, press on along
        the cup's axis at ``seal_advance_speed`` (up to ``seal_advance``), as a suction
        gripper's controller advances until its vacuum sensor reads a seal; then hold there."""
        c, d = self._config, m.data
        if d.q_sealed is not None:
            return self._command(m, d.q_sealed, suction=True)
        q = d.q_grasp
        if d.q_advanced is not None and i.tau > c.seal_settle:
            s = min(1.0, (i.tau - c.seal_settle) * c.seal_advance_speed / c.seal_advance)
            q = d.q_grasp + s * (d.q_advanced - d.q_grasp)
        if i.vacuum:
            m = replace(m, data=replace(d, q_sealed=np.asarray(m.q_command, float), t_sealed=i.t))
            return self._command(m, m.data.q_sealed, suction=True)
        return self._command(m, q, suction=True)

    @staticmethod
    def _live_primary(i: Inputs, graph: RelationalGraph) -> RigidTransform:
        return i.tracked.poses.X_WP if i.tracked.poses else graph.X_WP

    def _part_moved(self, i: Inputs, m: SequencerMemory) -> bool:
        """In the approach, whether the live grasp is further than ``regrasp_distance`` from
        the one the reach was planned for; after ``max_rereaches`` such replans the approach
        goes on to the latest one (a part whose track jitters as the arm occludes it, such as
        a round washing-machine door, re-planned the reach every 2 s until the timeout)."""
        plan = m.data.plan
        if i.tau <= plan.T_transit or m.data.rereaches >= self._config.max_rereaches:
            return False
        X_WG_live = self._live_primary(i, i.perception.graph) @ plan.X_PG
        self._robot.SetPositions(self._robot_context, plan.q_grasp)
        X_WE_grasp = self._frame.CalcPoseInWorld(self._robot_context)
        d = np.linalg.norm(X_WG_live.translation() - X_WE_grasp.translation())
        return bool(d > self._config.regrasp_distance)

    def _plan_is_current(self, i: Inputs, m: SequencerMemory) -> bool:
        """Whether the replanner's plan belongs to this execution (after a regrasp, the
        previous grasp's plan stays out until the replanner plans from the new grasp)."""
        return i.planner.plan is not None and (
            i.planner.t_execute is None or i.planner.t_execute == m.status.t_phase
        )

    def _regrasp_requested(self, i: Inputs, m: SequencerMemory) -> bool:
        return bool(i.planner.regrasp and self._plan_is_current(i, m))

    def _execute(self, i: Inputs, m: SequencerMemory) -> SequencerMemory:
        """Differential IK on the manifold once there is a plan; note when it completes."""
        if not self._plan_is_current(i, m):
            return self._command(m, m.data.q_grasp, suction=True)
        t_done = None
        # Not while the hand lags the traversal's end and the replanner waits out the stall
        # (its replan or regrasp takes the part further).
        if i.progress.done and i.planner.stalled_since is None:
            t_done = m.data.t_done if m.data.t_done is not None else i.t
        return replace(
            m,
            data=replace(m.data, t_done=t_done),
            q_command=i.q,
            control_mode=int(DIFFERENTIAL_IK),
            reset_diff_ik=False,
            suction_on=True,
        )

    def _release(
        self,
        i: Inputs,
        failure: str | None = None,
        regrasp: bool = False,
        retry: int | None = None,
    ) -> ReleaseData:
        path = plan_release(self._robot, self._frame, i.q, self._config.release_distance)
        return ReleaseData(
            path=path, failure=None if retry is not None else failure, regrasp=regrasp, retry=retry
        )

    def _part_unmoved(self, i: Inputs) -> bool:
        """Whether the part has moved less than ``retry_below`` (deg / m) since the grasp, by
        the replanner's estimate (none yet: unmoved)."""
        q = abs(i.planner.q_achieved or 0.0)
        graph = i.perception.graph
        prismatic = graph is not None and graph.topology.joint == JointType.PRISMATIC
        c = self._config
        return bool(q < (c.retry_below if prismatic else np.radians(c.retry_below_deg)))

    def _wrong_part(self, i: Inputs, m: SequencerMemory) -> bool:
        """The grasp holds something other than the part: the camera saw the part stay while
        the hand moved (the tracker's ``held_follows`` false), or, before the part moved, the
        seal tore or execution could not go on (the hand stalled: the cup is on something
        that does not move that way)."""
        if i.tracked.held_follows is False:
            return True
        if not i.vacuum and self._far_from_done(i):
            return True
        stalled = i.planner.failure is not None and i.planner.failure.startswith("stalled")
        return bool(stalled and self._part_unmoved(i))

    def _far_from_done(self, i: Inputs) -> bool:
        """Whether the part has gone less than ``retry_torn_below_fraction`` of the way to its
        target, by the replanner's estimate (or less than ``retry_below``: unmoved)."""
        graph = i.perception.graph
        if self._part_unmoved(i) or graph is None:
            return True
        done = abs(i.planner.q_achieved or 0.0) / max(abs(graph.topology.q_target), 1e-9)
        return bool(done < self._config.retry_torn_below_fraction)

    @staticmethod
    def _next_candidate(m: SequencerMemory) -> int | None:
        d = m.data
        return d.candidate + 1 if d.candidate + 1 < d.candidates else None

    @staticmethod
    def _wrong_part_failure(i: Inputs, m: SequencerMemory) -> str:
        tried = f"({m.data.candidates} grasp candidates)"
        if i.tracked.held_follows is False:
            return f"wrong_part: the part stayed where it was as the hand moved {tried}"
        if not i.vacuum:
            return f"grasp_lost: vacuum dropped far from the target {tried}"
        return f"{i.planner.failure} {tried}"


def _log(status: SequencerStatus, t: float, phase: Phase | None = None) -> tuple:
    phase = phase or status.phase
    return status.log + ({"phase": phase.value, "t": round(t, 3)},)
