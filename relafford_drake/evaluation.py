"""Measuring an episode against the simulator's ground truth.

The only code outside ``scenes/`` that reads ground truth (through ``Station.ground_truth``):
the true joint change, the estimated axis's error against the true joint axis, how far the
object itself moved, and the :class:`~relafford_drake.graph.EpisodeResult` record. On a
hardware station there is no ground truth: the result then carries the pipeline's own
estimate of the joint change and says so (``ground_truth: false``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform

from relafford_drake.graph import (
    Action,
    Direction,
    EpisodeResult,
    JointType,
    Phase,
    RelationalGraph,
    ScrewAxis,
    SequencerStatus,
    Topology,
)

# The paper's success threshold (rad or m in the asked direction), and the stricter
# "reached the target" tolerances.
SUCCESS_THRESHOLD = 0.1
REVOLUTE_TOLERANCE = np.radians(5.0)
PRISMATIC_TOLERANCE = 0.05


@dataclass(frozen=True)
class InitialTruth:
    """The object's true root pose and joint coordinate when the episode starts."""

    X_WO: RigidTransform
    q: float
    # The coordinate of each joint that can satisfy the instruction (GroundTruth.joints).
    q_joints: tuple[float, ...] = ()


class HeldMotion:
    """The true joint coordinate's change while the robot executes (the part held by the
    sealed cup), summed over every EXECUTE phase of the episode (a regrasp continues the
    motion), observed by the simulator's monitor: a joint that moved by itself (gravity, a
    knock, a door swinging on after it was let go) outside them is no success of the robot."""

    def __init__(self, station):
        self._gt = station.ground_truth
        self._total = 0.0 if self._gt is None else np.zeros(len(self._gt.joints))
        self._q_in = None  # the coordinates where the current EXECUTE began
        self.executed = False

    def observe(self, phase, root_context) -> None:
        if self._gt is None:
            return
        if phase == Phase.EXECUTE and self._q_in is None:
            self._q_in = self._gt.joint_positions(root_context)
            self.executed = True
        elif phase != Phase.EXECUTE and self._q_in is not None:
            self._total = self._total + self._gt.joint_positions(root_context) - self._q_in
            self._q_in = None

    def deltas(self, root_context) -> np.ndarray | None:
        """The change while held of each of the ground truth's ``joints``; None when
        execution never began."""
        if not self.executed:
            return None
        if self._q_in is None:
            return np.asarray(self._total)
        return self._total + self._gt.joint_positions(root_context) - self._q_in

    def delta(self, root_context) -> float | None:
        """The task joint's change while held; None when execution never began."""
        deltas = self.deltas(root_context)
        return None if deltas is None else float(deltas[0])


def probe_record(probe) -> dict | None:
    """The probe's finding, for the result (None: no probe ran)."""
    if probe is None:
        return None
    return {
        "joint": probe.joint.value,
        "source": probe.source,
        "motion_cm": round(100.0 * probe.motion, 2),
        "turn_deg": round(probe.turn_deg, 2),
    }


class RefinedTruth:
    """The object's true root pose when the replanner last refined (or switched) its axis,
    observed by the simulator's monitor: the refined axis is in the anchor frame tracked
    then, so it is judged against the joint where the object was then (a lid pulled on a
    wrong hinge drags and turns its box before the switch)."""

    def __init__(self, station):
        self._gt = station.ground_truth
        self._count = 0
        self.X_WO: RigidTransform | None = None

    def observe(self, planner, root_context) -> None:
        if self._gt is None or planner is None:
            return
        count = int(planner.refinements) + int(planner.axis_switches) + int(planner.probes)
        if count != self._count:
            self._count = count
            self.X_WO = self._gt.root_pose(root_context)


class ReachContacts:
    """Contacts of the arm with the object and with the table during the reach (evaluation
    only: the simulator's contact results), sampled every ``period`` s by the monitor.

    ``object_s`` and ``table_s`` are how long (s) some arm link touched the object or the
    table in the REACH phase; the suction cup's own contact (its lip meeting the face at the
    end of the approach) is the grasp, not counted."""

    def __init__(self, station, period: float = 0.02):
        self._station = station
        self._period = period
        self._next = 0.0
        self.object_s = 0.0
        self.table_s = 0.0
        # The hardware station has no ground truth, and no robot or plant of the scene either.
        gt = station.ground_truth
        robot, plant = getattr(station, "robot", None), getattr(station, "plant", None)
        self._ok = gt is not None and robot is not None and plant is not None
        if self._ok:
            cup = getattr(robot, "cup_instance", None)
            self._robot = {
                int(plant.get_body(b).index())
                for m in robot.instances
                if m != cup
                for b in plant.GetBodyIndices(m)
            }
            self._cup = {int(b) for b in plant.GetBodyIndices(cup)} if cup is not None else set()
            self._object = {int(b) for b in plant.GetBodyIndices(gt.object_instance)}

    def observe(self, phase, root_context) -> None:
        t = root_context.get_time()
        if not self._ok or phase != Phase.REACH or t < self._next:
            return
        self._next = t + self._period
        pairs = contact_body_pairs(self._station, root_context)
        kinds = [
            {self._classify(a), self._classify(b)}
            for a, b in pairs
            if int(a.index()) not in self._cup and int(b.index()) not in self._cup
        ]
        touched_object = {"robot", "object"} in kinds
        touched_table = {"robot", "other"} in kinds
        self.object_s += self._period * touched_object
        self.table_s += self._period * touched_table

    def _classify(self, body) -> str:
        i = int(body.index())
        if i in self._robot:
            return "robot"
        return "object" if i in self._object else "other"


def contact_body_pairs(station, root_context) -> list[tuple]:
    """The pairs of bodies in contact now (hydroelastic and point contacts), from the
    simulated plant's contact results (evaluation only)."""
    plant = station.plant
    results = plant.get_contact_results_output_port().Eval(plant.GetMyContextFromRoot(root_context))
    inspector = station.scene_graph.model_inspector()
    pairs = []
    for k in range(results.num_hydroelastic_contacts()):
        surface = results.hydroelastic_contact_info(k).contact_surface()
        pairs.append(
            tuple(
                plant.GetBodyFromFrameId(inspector.GetFrameId(g))
                for g in (surface.id_M(), surface.id_N())
            )
        )
    for k in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(k)
        pairs.append((plant.get_body(info.bodyA_index()), plant.get_body(info.bodyB_index())))
    return pairs


def capture_initial_truth(station, root_context) -> InitialTruth | None:
    gt = station.ground_truth
    if gt is None:
        return None
    q_joints = tuple(float(q) for q in gt.joint_positions(root_context))
    return InitialTruth(X_WO=gt.root_pose(root_context), q=q_joints[0], q_joints=q_joints)


def judged_joint(
    gt, initial: InitialTruth, root_context, held: HeldMotion | None, topology: Topology
) -> int:
    """Which of ``gt.joints`` the episode is judged on: the task joint, unless another joint
    the instruction names as well (a double oven's other door) moved further the asked way
    while held (over the episode where nothing was held)."""
    if len(gt.joints) < 2 or len(initial.q_joints) != len(gt.joints):
        return 0
    if held is None:
        held_deltas = gt.joint_positions(root_context) - np.asarray(initial.q_joints)
    else:
        held_deltas = held.deltas(root_context)
        if held_deltas is None:  # never executed: nothing to tell the joints apart by
            return 0
    way = 1.0 if topology.direction == Direction.OPEN else -1.0
    moved = [
        abs(d) if truth.either_way else way * d
        for d, truth in zip(held_deltas, gt.joints, strict=True)
    ]
    k = int(np.argmax(moved))
    return k if moved[k] > moved[0] else 0


def axis_errors(
    graph: RelationalGraph | None, joint, X_WO: RigidTransform
) -> tuple[float | None, float | None]:
    """Angle (deg) and line distance (cm) between the estimated axis and the true joint
    ``joint`` (a JointGroundTruth in the object frame O at ``X_WO``). The distance is taken
    at the point of the estimated axis nearest the primary part; None for prismatic joints."""
    if graph is None:
        return None, None
    return screw_axis_errors(graph.axis, graph.X_WA, graph.X_WP.translation(), joint, X_WO)


def screw_axis_errors(
    axis: ScrewAxis | None, X_WA: RigidTransform | None, near_W: np.ndarray, joint, X_WO
) -> tuple[float | None, float | None]:
    """Angle (deg) and line distance (cm) of ``axis`` (in the anchor frame at ``X_WA``) from
    the true joint, the distance at the point of ``axis`` nearest ``near_W`` (the primary
    part); (None, None) without an axis, and no distance for a prismatic joint."""
    if axis is None or X_WA is None:
        return None, None
    u_true = X_WO.rotation() @ joint.axis_O
    u_est = X_WA.rotation() @ (axis.u_A / np.linalg.norm(axis.u_A))
    angle = float(np.degrees(np.arccos(np.clip(u_est @ u_true, -1.0, 1.0))))
    if joint.joint == JointType.PRISMATIC:
        return angle, None
    p_true = X_WO @ joint.point_O
    p_est = X_WA @ axis.p_A
    p_near = p_est + ((near_W - p_est) @ u_est) * u_est
    d = np.linalg.norm(np.cross(p_near - p_true, u_true))
    return angle, float(100.0 * d)


def judge(delta: float, topology: Topology, held_delta: float | None = None) -> tuple[bool, bool]:
    """(success, reached). Success: the joint moved ≥ 0.1 in the asked direction over the
    episode and, when ``held_delta`` is given (simulation), also while the robot held the part
    (sealed, in execution). Reached: a success that ended within 5° / 5 cm of the target (a
    part pushed there in the reach, or that swung there by itself, reached nothing); for a
    lift (a lid, a seat), at least the target less the tolerance: a lid let go short of its
    vertical falls shut, so it is left open past it, resting on its stop."""

    def moved(d):
        return bool(d >= SUCCESS_THRESHOLD) if want_open else bool(d <= -SUCCESS_THRESHOLD)

    want_open = topology.direction == Direction.OPEN
    success = moved(delta) and (held_delta is None or moved(held_delta))
    tol = PRISMATIC_TOLERANCE if topology.joint == JointType.PRISMATIC else REVOLUTE_TOLERANCE
    error = delta - topology.q_target
    if topology.action == Action.LIFT:
        error = min(error, 0.0) if topology.q_target > 0 else max(error, 0.0)
    return success, bool(success and abs(error) <= tol)


def measure(
    episode,
    root_context,
    initial: InitialTruth | None,
    timed_out: bool,
    wall_time_s: float,
    held: HeldMotion | None = None,
    contacts: ReachContacts | None = None,
    refined: RefinedTruth | None = None,
) -> EpisodeResult:
    """The EpisodeResult of ``episode`` (an EpisodeDiagram) at the end of its simulation."""
    scenario = episode.scenario
    topology = episode.topology
    status: SequencerStatus = episode.pipeline_output("status", root_context)
    graph = episode.pipeline_output("perception", root_context).graph
    planner = episode.pipeline_output("replanner_status", root_context)
    gt = episode.station.ground_truth
    judged = None
    if gt is not None:
        k = judged_joint(gt, initial, root_context, held, topology)
        truth = gt.joints[k]
        judged = truth.name
        q_start = initial.q_joints[k] if initial.q_joints else initial.q
        delta = gt.joint_position(root_context, truth) - q_start
        held_deltas = held.deltas(root_context) if held is not None else None
        held_delta = None if held_deltas is None else float(held_deltas[k])
        held_delta = 0.0 if held is not None and held_delta is None else held_delta
        angle, dist = axis_errors(graph, truth, initial.X_WO)
        if truth.either_way:  # it opens either way: magnitude and line only
            delta = abs(delta)
            held_delta = None if held_delta is None else abs(held_delta)
            angle = None if angle is None else min(angle, 180.0 - angle)
        # The refined axis is in the anchor frame tracked when it was fitted; the truth is
        # the joint where the object was then (RefinedTruth), else at the episode's start.
        X_WO_refined = refined.X_WO if refined is not None and refined.X_WO else initial.X_WO
        angle_refined, dist_refined = screw_axis_errors(
            planner.refined_axis,
            planner.X_WA_refined,
            graph.X_WP.translation() if graph is not None else np.zeros(3),
            truth,
            X_WO_refined,
        )
        displacement = float(
            np.linalg.norm(gt.root_pose(root_context).translation() - initial.X_WO.translation())
        )
        category = gt.object.category
    else:
        delta = planner.q_achieved or 0.0
        held_delta = None
        angle = dist = None
        angle_refined = dist_refined = None
        displacement = None
        category = topology.category
    success, reached = judge(delta, topology, held_delta)
    failure = status.failure
    if timed_out and failure is None:
        failure = f"timeout: still in phase '{status.phase.value}' after {scenario.max_sim_time} s"
    if failure is None and not success:
        if held_delta is not None and abs(held_delta) < abs(delta):
            failure = (
                f"joint moved {delta:+.3f} but {held_delta:+.3f} while held, short of the "
                f"{SUCCESS_THRESHOLD} success threshold"
            )
        else:
            failure = (
                f"joint moved {delta:+.3f}, short of the {SUCCESS_THRESHOLD} success threshold"
            )
    latency = episode.latency
    return EpisodeResult(
        instruction=scenario.instruction,
        seed=scenario.random_seed,
        robot=episode.station.robot_spec.name,
        category=category,
        success=success,
        reached_target=reached,
        joint_type=topology.joint.value,
        joint_delta=round(float(delta), 4),
        joint_delta_held=None if held_delta is None else round(float(held_delta), 4),
        q_target=round(float(topology.q_target), 4),
        topology={
            k: v
            for k, v in topology.to_dict().items()
            if k in ("category", "primary", "anchor", "action", "joint", "axis_rule", "direction")
        },
        phases=list(status.log),
        replans=int(planner.replans),
        latency_ms={
            **{
                stage: latency.mean(stage)
                for stage in (
                    "init",
                    "first_motion",
                    "topology",
                    "perception",
                    "tracking",
                    "replan",
                    "refine",
                    "control",
                )
            },
            "tracking_hz_sim": round(1.0 / scenario.tracker.period, 2),
            "detail": latency.summary(),
        },
        failure_reason=None if success else failure,
        axis_error_deg=None if angle is None else round(angle, 3),
        axis_distance_cm=None if dist is None else round(dist, 3),
        sequencer_failure=status.failure,
        joint_delta_estimated=planner.q_achieved,
        completion_replans=int(planner.completions),
        placement=gt.object.params.get("placement") if gt is not None else None,
        reach_contact_object_s=None if contacts is None else round(contacts.object_s, 3),
        reach_contact_table_s=None if contacts is None else round(contacts.table_s, 3),
        stall_replans=int(planner.stall_replans),
        refinements=int(planner.refinements),
        axis_switches=int(planner.axis_switches),
        probe=probe_record(planner.probe),
        axis_error_refined_deg=None if angle_refined is None else round(angle_refined, 3),
        axis_distance_refined_cm=None if dist_refined is None else round(dist_refined, 3),
        object_displacement_m=None if displacement is None else round(displacement, 4),
        sim_time_s=round(root_context.get_time(), 3),
        wall_time_s=round(wall_time_s, 3),
        ground_truth=gt is not None,
        judged_joint=judged,
        task_joint=gt.object.joint.name if gt is not None else None,
        occlusion=occlusion_hidden(episode.station),
        oracle=bool(scenario.oracle),
    )


def occlusion_hidden(station) -> float | None:
    """The share of the task part the station's occluder hid in the first frame, rounded
    (None without an occluder)."""
    hidden = getattr(station, "occlusion", None)
    return None if hidden is None else round(float(hidden), 3)
