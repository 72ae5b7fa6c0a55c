"""The rigid tasks' two systems: CubePerception (images → cube and goal poses) and
CubeTaskSequencer (poses + joint states → joint commands, fingers included).

The sequencer acts on the object-level relation of the topology: the primary (a cube) goes to
a fixed SE(3) target relative to the anchor (PickCube's goal marker, StackCube's other cube)
or is pushed along the table into the anchor (PushCube's goal disc). It plans from the live
perceived poses (``planning/cube_tasks.py``) and closes the loop twice: a cube that moved
before the grasp is approached again from where it now is, and a cube that is not between
the fingers (the finger joints close past its width: missed or dropped) is perceived and
grasped again; a pushed cube that drifts off the push line is re-approached.

Both read only what a real robot has: camera images, the camera calibration and joint
states. With ``perception.segmenter: geometric`` the cubes and the goal are found by colour and
known shape (``perception/cube_detection.py``) and the label image is never evaluated; with
``label`` (the named oracle condition) the simulator's label image stands in for a trained
segmentation model, as in the articulated pipeline.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.framework import LeafSystem

from relafford_drake.config import CubeTaskConfig
from relafford_drake.errors import PerceptionError, UnreachablePoseError
from relafford_drake.graph import JointType, Phase, PlannedJointPath, SequencerStatus, Topology
from relafford_drake.kinematics.manifolds import min_jerk
from relafford_drake.perception.cubes import (
    estimate_cube,
    estimate_disc,
    estimate_sphere,
    wrap_quarter,
)
from relafford_drake.perception.pointcloud import depth_to_points
from relafford_drake.planning.cube_tasks import (
    FINGERTIP_BEYOND_TCP,
    JointPath,
    lateral_offset,
    push_geometry,
    rank_by_reach,
    solve_cube_ik,
    topdown_grasps,
)
from relafford_drake.sensors import CameraCalibration
from relafford_drake.systems.latency import LatencyLog
from relafford_drake.systems.perception_system import declare_image_inputs

# The fingers' fully open command (m per finger).
FINGERS_OPEN = 0.04
# How long (s) a push waits to see the cube after a stroke before backing off to look.
LOOK_TIMEOUT = 1.0


@dataclass(frozen=True)
class CubeScene:
    """The latest perceived poses: the primary cube, the anchor (a cube's pose, or the goal
    point as a translation) and when each was last seen (None: never)."""

    X_WP: RigidTransform | None = None
    X_WA: RigidTransform | None = None
    primary_seen_at: float | None = None
    anchor_seen_at: float | None = None
    frames: int = 0


def anchor_kind(topology: Topology) -> str:
    """How the anchor is registered: ``cube``, ``disc`` (a planar push's goal region) or
    ``sphere`` (a goal point's marker)."""
    if "cube" in topology.anchor:
        return "cube"
    return "disc" if topology.joint == JointType.PLANAR else "sphere"


class CubePerception(LeafSystem):
    """Segments the topology's primary and anchor by prompt and registers their known models
    every ``config.perception_period``; a part not seen keeps its last pose. The label image
    is read only by a segmenter that reads it (``reads_label``, true unless it says not).

    .. pydrake_system::

        name: CubePerception
        input_ports:
        - color_image
        - depth_image_32f
        - label_image
        - topology
        output_ports:
        - cube_scene
    """

    def __init__(
        self,
        calibration: CameraCalibration,
        segmenter,
        config: CubeTaskConfig,
        topology: Topology,
        latency: LatencyLog | None = None,
    ):
        super().__init__()
        self._calibration = calibration
        self._K = calibration.intrinsics()
        self._segmenter = segmenter
        self._config = config
        self._topology = topology
        self._latency = latency or LatencyLog()
        self._reads_label = bool(getattr(segmenter, "reads_label", True))
        self._color, self._depth, self._label = declare_image_inputs(self)
        self._state = self.DeclareAbstractState(AbstractValue.Make(CubeScene()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(config.perception_period, 0.0, self._update)
        self.DeclareStateOutputPort("cube_scene", self._state)

    def _points(self, part, color, depth, label, shape: str = "cube") -> np.ndarray:
        # ``shape``: the known model the part is registered to (a segmenter that finds parts
        # by shape may use it; one that does not ignores it).
        X_WC = self._calibration.X_PC
        mask = self._segmenter.mask(
            part, color, label, depth=depth, K=self._K, X_WC=X_WC, shape=shape
        )
        return depth_to_points(depth, self._K, X_WC, np.asarray(mask, bool))

    def _update(self, context, state) -> None:
        scene: CubeScene = context.get_abstract_state(self._state).get_value()
        t = context.get_time()
        top = self._topology
        h = self._config.cube_half_size
        with self._latency.time("perception"):
            color = self._color.Eval(context).data
            depth = np.array(self._depth.Eval(context).data, copy=False)[:, :, 0]
            label = self._label.Eval(context).data if self._reads_label else None
            new = {"frames": scene.frames + 1}
            try:
                P = self._points(top.primary, color, depth, label)
                new["X_WP"] = estimate_cube(P, h, self._config.min_points).X_WC
                new["primary_seen_at"] = t
            except PerceptionError:
                pass
            try:
                kind = anchor_kind(top)
                P = self._points(top.anchor, color, depth, label, kind)
                if kind == "cube":
                    new["X_WA"] = estimate_cube(P, h, self._config.min_points).X_WC
                elif kind == "disc":
                    new["X_WA"] = RigidTransform(
                        estimate_disc(P, self._config.goal_disc_radius, self._config.min_points)
                    )
                else:
                    c = estimate_sphere(
                        P, self._config.goal_marker_radius, self._calibration.X_PC.translation()
                    )
                    new["X_WA"] = RigidTransform(c)
                new["anchor_seen_at"] = t
            except PerceptionError:
                pass
        state.get_mutable_abstract_state(self._state).set_value(replace(scene, **new))


@dataclass(frozen=True)
class CubeMemory:
    """The sequencer's state: the phase, the stage within it and the joint path it follows."""

    status: SequencerStatus = SequencerStatus()
    stage: str = "wait"
    t_stage: float = 0.0
    path: JointPath | None = None
    # The cube pose the current approach was planned for, and the grasp pose of the hand.
    X_WP_planned: RigidTransform | None = None
    X_WE_grasp: RigidTransform | None = None
    # Grasps (or push approaches) begun, re-reaches of one approach, push strokes made.
    attempts: int = 0
    rereaches: int = 0
    strokes: int = 0
    push_direction: tuple[float, float] | None = None


class CubeTaskSequencer(LeafSystem):
    """Perceive → reach → grasp → carry (or push) → release, from the live poses.

    .. pydrake_system::

        name: CubeTaskSequencer
        input_ports:
        - robot_state
        - cube_scene
        output_ports:
        - q_desired
        - status
        - planned_path
    """

    def __init__(
        self,
        robot,
        ee_frame,
        q_home: np.ndarray,
        period: float,
        config: CubeTaskConfig,
        topology: Topology,
        latency: LatencyLog | None = None,
        perceive_timeout: float = 3.0,
        num_arm_joints: int = 7,
    ):
        """``robot`` is the controller's own model of the arm and its fingers (positions: the
        ``num_arm_joints`` arm joints, then the finger joints)."""
        super().__init__()
        self._n_arm = num_arm_joints
        self._robot = robot
        self._frame = ee_frame
        self._context = robot.CreateDefaultContext()
        self._n = robot.num_positions()
        self._q_home = np.asarray(q_home, float)
        self._config = config
        self._topology = topology
        self._push = topology.joint == JointType.PLANAR
        self._latency = latency or LatencyLog()
        self._perceive_timeout = perceive_timeout
        self._state_port = self.DeclareVectorInputPort("robot_state", 2 * self._n)
        self._scene = self.DeclareAbstractInputPort("cube_scene", AbstractValue.Make(CubeScene()))
        self._memory = self.DeclareAbstractState(
            AbstractValue.Make(CubeMemory(path=JointPath.hold(self._q_home, 0.0)))
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort("q_desired", self._n, self._calc_q)
        self.DeclareAbstractOutputPort(
            "status", lambda: AbstractValue.Make(SequencerStatus()), self._calc_status
        )
        # The joint path being followed (a move, a stroke, the fingers; a hold is one point).
        self.DeclareAbstractOutputPort(
            "planned_path", lambda: AbstractValue.Make(None), self._calc_planned_path
        )

    # -- outputs ------------------------------------------------------------------------------
    def _calc_q(self, context, output) -> None:
        m: CubeMemory = context.get_abstract_state(self._memory).get_value()
        output.SetFromVector(m.path.value(context.get_time()))

    def _calc_status(self, context, output) -> None:
        m: CubeMemory = context.get_abstract_state(self._memory).get_value()
        output.set_value(m.status)

    def _calc_planned_path(self, context, output) -> None:
        path: JointPath = context.get_abstract_state(self._memory).get_value().path
        output.set_value(PlannedJointPath(t_planned=path.t_start, times=path.times, qs=path.qs))

    # -- kinematics helpers -------------------------------------------------------------------
    def _X_WE(self, q) -> RigidTransform:
        self._robot.SetPositions(self._context, q)
        return self._frame.CalcPoseInWorld(self._context)

    def _with_fingers(self, q, opening: float) -> np.ndarray:
        q = np.array(q, float)
        q[self._n_arm :] = opening
        return q

    def _opening(self, q) -> float:
        """The commanded opening of one finger in ``q``."""
        return float(q[self._n_arm])

    def _line(self, q0, X1: RigidTransform, t, fingers: float) -> JointPath:
        c = self._config
        path = JointPath.line(self._robot, self._frame, q0, self._X_WE(q0), X1, t, c.linear_speed)
        return JointPath(path.times, [self._with_fingers(qi, fingers) for qi in path.qs])

    def _fingers(self, q_arm, start: float, end: float, t) -> JointPath:
        s = np.linspace(0.0, 1.0, 10)
        qs = [self._with_fingers(q_arm, start + (end - start) * float(a)) for a in min_jerk(s)]
        return JointPath(t + s * self._config.finger_time, qs)

    def _gap(self, q) -> float:
        """The measured gap between the fingers (the sum of their joints)."""
        return float(np.sum(q[self._n_arm :]))

    # -- the state machine --------------------------------------------------------------------
    def _update(self, context, state) -> None:
        m: CubeMemory = context.get_abstract_state(self._memory).get_value()
        if m.status.phase in (Phase.DONE, Phase.FAILED):
            return
        t = context.get_time()
        q = self._state_port.Eval(context)[: self._n]
        scene: CubeScene = self._scene.Eval(context)
        try:
            new = self._step(m, t, q, scene)
        except UnreachablePoseError as e:
            what = "target_unreachable" if m.status.phase == Phase.EXECUTE else "unreachable"
            new = self._to(
                m, t, Phase.FAILED, failure=f"{what}: {e}", path=JointPath.hold(m.path.value(t), t)
            )
        if new is not m:
            state.get_mutable_abstract_state(self._memory).set_value(new)

    def _to(
        self,
        m: CubeMemory,
        t: float,
        phase: Phase | None = None,
        event: str | None = None,
        **changes,
    ) -> CubeMemory:
        """``m`` moved on at ``t``: into ``phase`` (logged), with ``event`` (a replan from the
        live pose, logged as ``{"phase", "t", "event"}``) and the other ``changes``."""
        status = m.status
        if event is not None:
            entry = {"phase": status.phase.value, "t": round(t, 3), "event": event}
            status = replace(status, log=status.log + (entry,))
        if phase is not None and phase != status.phase:
            failure = changes.pop("failure", None)
            log = status.log + ({"phase": phase.value, "t": round(t, 3)},)
            status = SequencerStatus(phase=phase, t_phase=t, log=log, failure=failure)
        changes.setdefault("t_stage", t)
        return replace(m, status=status, **changes)

    def _step(self, m: CubeMemory, t: float, q, scene: CubeScene) -> CubeMemory:
        c = self._config
        phase = m.status.phase
        q_cmd = m.path.value(t)
        if phase == Phase.PERCEIVE:
            fresh = lambda seen: seen is not None and seen >= m.t_stage  # noqa: E731
            if fresh(scene.primary_seen_at) and fresh(scene.anchor_seen_at):
                with self._latency.time("plan"):
                    return (
                        self._plan_push(m, t, q_cmd, scene)
                        if self._push
                        else self._plan_grasp(m, t, q_cmd, scene)
                    )
            if t - m.t_stage > self._perceive_timeout:
                missing = self._topology.primary if scene.X_WP is None else self._topology.anchor
                return self._to(m, t, Phase.FAILED, failure=f"perception_failed: no {missing!r}")
            return m
        if self._push:
            return self._step_push(m, t, q, q_cmd, scene)
        held = self._gap(q) > 2 * c.cube_half_size - c.grip_tolerance
        if phase == Phase.EXECUTE and not held and m.stage in ("lift", "carry", "lower"):
            return self._recover(m, t, q_cmd, "cube_dropped")
        if not m.path.done(t):
            return m
        if m.stage == "recover":
            return self._to(m, t, Phase.PERCEIVE, stage="wait")
        if phase == Phase.REACH and m.stage == "transit":
            moved = (
                0.0
                if scene.X_WP is None
                else float(np.linalg.norm(scene.X_WP.translation() - m.X_WP_planned.translation()))
            )
            if moved > c.replan_distance and m.rereaches < 3:
                with self._latency.time("plan"):
                    m = replace(m, rereaches=m.rereaches + 1)
                    m = self._to(m, t, event=f"cube_moved {moved:.3f} m")
                    return self._plan_grasp(m, t, q_cmd, scene, count=False)
            path = self._line(q_cmd, m.X_WE_grasp, t, FINGERS_OPEN)
            return self._to(m, t, stage="descend", path=path)
        if phase == Phase.REACH and m.stage == "descend":
            closed = c.cube_half_size - c.squeeze_depth
            return self._to(
                m, t, Phase.GRASP, stage="close", path=self._fingers(q_cmd, FINGERS_OPEN, closed, t)
            )
        if phase == Phase.GRASP:
            if t < m.path.t_end + 0.3:
                return m
            if not held:
                return self._recover(m, t, q_cmd, "grasp_missed")
            X = self._X_WE(q_cmd)
            up = RigidTransform(X.rotation(), X.translation() + [0, 0, c.lift_height])
            return self._to(
                m,
                t,
                Phase.EXECUTE,
                stage="lift",
                path=self._line(q_cmd, up, t, self._opening(q_cmd)),
            )
        if phase == Phase.EXECUTE and m.stage == "lift":
            return self._to(
                m,
                t,
                stage="carry",
                path=self._line(q_cmd, self._carry_target(q_cmd, scene), t, self._opening(q_cmd)),
            )
        if phase == Phase.EXECUTE and m.stage == "carry":
            if anchor_kind(self._topology) == "cube":
                X = self._X_WE(q_cmd)
                down = RigidTransform(X.rotation(), self._place_point(scene))
                return self._to(
                    m, t, stage="lower", path=self._line(q_cmd, down, t, self._opening(q_cmd))
                )
            return self._to(m, t, stage="hold", path=JointPath.hold(q_cmd, t))
        if phase == Phase.EXECUTE and m.stage == "hold":
            if t - m.t_stage >= 0.3:
                return self._to(m, t, Phase.DONE)
            return m
        if phase == Phase.EXECUTE and m.stage == "lower":
            return self._to(
                m,
                t,
                Phase.RELEASE,
                stage="open",
                path=self._fingers(q_cmd, self._opening(q_cmd), FINGERS_OPEN, t),
            )
        if phase == Phase.RELEASE and m.stage == "open":
            X = self._X_WE(q_cmd)
            up = RigidTransform(X.rotation(), X.translation() + [0, 0, 0.06])
            return self._to(m, t, stage="retreat", path=self._line(q_cmd, up, t, FINGERS_OPEN))
        if phase == Phase.RELEASE and m.stage == "retreat":
            return self._to(m, t, Phase.DONE)
        return m

    # -- pick and place -------------------------------------------------------------------------
    def _plan_grasp(self, m, t, q_cmd, scene, count: bool = True) -> CubeMemory:
        c = self._config
        obstacles = [scene.X_WA.translation()] if anchor_kind(self._topology) == "cube" else []
        grasps = topdown_grasps(scene.X_WP, c.cube_half_size, obstacles)
        best = rank_by_reach(
            self._robot,
            self._frame,
            grasps,
            q_cmd,
            c.pregrasp_height,
            # The wrist's roll counts double (a cube's 4 grasps differ mostly in it); the
            # fingers not at all.
            weights=np.r_[np.ones(self._n_arm - 1), 2.0, np.zeros(self._n - self._n_arm)],
        )[0]
        q_pre = self._with_fingers(best.q_pre, FINGERS_OPEN)
        path = JointPath.transit(
            self._with_fingers(q_cmd, self._opening(q_cmd)), q_pre, t, c.transit_speed
        )
        return self._to(
            m,
            t,
            Phase.REACH,
            stage="transit",
            path=path,
            X_WP_planned=scene.X_WP,
            X_WE_grasp=best.X_WE,
            attempts=m.attempts + (1 if count else 0),
            rereaches=m.rereaches if not count else 0,
        )

    def _carry_target(self, q_cmd, scene) -> RigidTransform:
        """Where the hand carries the cube: to the goal point, or above the anchor cube with
        the held cube's faces turned to the anchor's."""
        X = self._X_WE(q_cmd)
        if anchor_kind(self._topology) != "cube":
            return RigidTransform(X.rotation(), scene.X_WA.translation())
        hand_yaw = float(RollPitchYaw(X.rotation()).yaw_angle())
        anchor_yaw = float(RollPitchYaw(scene.X_WA.rotation()).yaw_angle())
        turn = wrap_quarter(anchor_yaw - hand_yaw)
        R = RotationMatrix.MakeZRotation(turn) @ X.rotation()
        p = self._place_point(scene) + [0.0, 0.0, 0.04]
        return RigidTransform(R, p)

    def _place_point(self, scene) -> np.ndarray:
        c = self._config
        return scene.X_WA.translation() + [0.0, 0.0, 2 * c.cube_half_size + c.release_clearance]

    def _recover(self, m, t, q_cmd, reason: str) -> CubeMemory:
        """Open, back up and perceive again (the cube is then grasped from where it is)."""
        c = self._config
        if m.attempts >= c.max_grasp_attempts:
            return self._to(m, t, Phase.FAILED, failure=reason, path=JointPath.hold(q_cmd, t))
        X = self._X_WE(q_cmd)
        up = RigidTransform(X.rotation(), X.translation() + [0, 0, c.pregrasp_height])
        opened = self._with_fingers(q_cmd, FINGERS_OPEN)
        path = self._line(opened, up, t + c.finger_time, FINGERS_OPEN)
        times = np.concatenate([[t], path.times])
        qs = np.vstack([q_cmd, path.qs])
        return self._to(m, t, stage="recover", path=JointPath(times, qs), event=reason)

    # -- push -----------------------------------------------------------------------------------
    def _tcp_height(self) -> float:
        return self._config.push_height + FINGERTIP_BEYOND_TCP

    def _plan_push(self, m, t, q_cmd, scene) -> CubeMemory:
        c = self._config
        if m.attempts >= c.max_grasp_attempts + 2:
            return self._to(m, t, Phase.FAILED, failure="push_lost: the cube kept turning away")
        g = push_geometry(
            scene.X_WP.translation(),
            scene.X_WA.translation(),
            c.cube_half_size,
            self._tcp_height(),
            c.push_standoff,
        )
        above = RigidTransform(g.X_WE_pre.rotation(), g.X_WE_pre.translation() + [0, 0, 0.08])
        closed = self._with_fingers(q_cmd, 0.0)
        q_above = solve_cube_ik(self._robot, self._frame, above, closed, what="pre-push")
        path = JointPath.transit(closed, self._with_fingers(q_above, 0.0), t, c.transit_speed)
        return self._to(
            m,
            t,
            Phase.REACH,
            stage="transit",
            path=path,
            X_WE_grasp=g.X_WE_pre,
            attempts=m.attempts + 1,
            push_direction=tuple(g.direction),
            X_WP_planned=scene.X_WP,
        )

    def _back_off(self, m, t, q_cmd, reason: str) -> CubeMemory:
        """Back 3 cm away from the pushed cube and 8 cm up, then perceive it and approach it
        again from where it is (``reason`` is logged)."""
        X = self._X_WE(q_cmd)
        d = np.asarray(m.push_direction)
        back = RigidTransform(X.rotation(), X.translation() + np.r_[-0.03 * d, 0.08])
        return self._to(
            m,
            t,
            stage="recover",
            path=self._line(q_cmd, back, t, 0.0),
            event=reason,
        )

    def _step_push(self, m, t, q, q_cmd, scene) -> CubeMemory:
        c = self._config
        phase = m.status.phase
        if not m.path.done(t):
            return m
        if m.stage == "transit":
            return self._to(m, t, stage="descend", path=self._line(q_cmd, m.X_WE_grasp, t, 0.0))
        if m.stage == "descend":
            return self._to(m, t, Phase.EXECUTE, stage="look")
        if m.stage == "look":
            if scene.primary_seen_at is None or scene.primary_seen_at < m.t_stage + 1e-9:
                if t - m.t_stage < LOOK_TIMEOUT:
                    return m
                # Not seen since the stroke (hidden by the hand): back off and look again.
                return self._back_off(m, t, q_cmd, "cube_hidden")
            cube = scene.X_WP.translation()
            goal = scene.X_WA.translation()
            remaining = float(np.linalg.norm((goal - cube)[:2]))
            X = self._X_WE(q_cmd)
            d = np.asarray(m.push_direction)
            if remaining < 0.02 or np.dot(goal[:2] - cube[:2], d) < 0.005:
                up = RigidTransform(X.rotation(), X.translation() + [0, 0, 0.08])
                return self._to(
                    m, t, Phase.RELEASE, stage="retreat", path=self._line(q_cmd, up, t, 0.0)
                )
            if m.strokes >= c.max_push_strokes:
                return self._to(
                    m, t, Phase.FAILED, failure="timeout: the push did not reach the goal"
                )
            if lateral_offset(cube, X, d) > c.push_lateral_tolerance:
                return self._back_off(m, t, q_cmd, "cube_turned")
            # The next stroke: toward where the cube's centre reaches the goal.
            g = push_geometry(cube, goal, c.cube_half_size, self._tcp_height(), 0.0)
            along = float(np.dot(g.X_WE_end.translation()[:2] - X.translation()[:2], d))
            step = float(np.clip(along, 0.0, c.push_stroke))
            end = RigidTransform(X.rotation(), X.translation() + np.r_[step * d, 0.0])
            return self._to(
                m, t, stage="stroke", path=self._line(q_cmd, end, t, 0.0), strokes=m.strokes + 1
            )
        if m.stage == "stroke":
            return self._to(m, t, stage="look")
        if m.stage == "recover":
            return self._to(m, t, Phase.PERCEIVE, stage="wait")
        if phase == Phase.RELEASE and m.stage == "retreat":
            return self._to(m, t, Phase.DONE)
        return m
