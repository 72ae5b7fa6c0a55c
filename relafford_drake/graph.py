"""Value types of the relational 6D affordance graph (RelAfford6D §3).

Plain frozen dataclasses that cross module and port boundaries: the knowledge base produces
:class:`KinematicRelation` and :class:`Topology`, perception produces :class:`PartObservation`
and :class:`RelationalGraph`, the tracker :class:`TrackedPoses`, the replanner
:class:`ManifoldPlan`, and an episode ends in an :class:`EpisodeResult`. No Drake systems live
here; poses are ``pydrake.math.RigidTransform`` in monogram notation (``X_WP``: pose of the
primary part P in world W; ``X_WA``: anchor A; ``X_WE``: end effector E).
"""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RigidTransform


class SharedWhenCopied:
    """A value that is never changed once made (a frozen dataclass whose containers are
    tuples or arrays no one writes to), so a copy may be the value itself.

    Drake copies a system's abstract state, a Python object, with ``copy.deepcopy`` whenever
    it prepares an unrestricted update (every control step, for every system that has one);
    the states below hold point clouds, plans and pose logs, and copying them deeply was about
    a twentieth of an episode's CPU time. Updates replace these values
    (``dataclasses.replace``), never edit them, which is what makes sharing them safe."""

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self


class JointType(str, enum.Enum):
    """The kinematic edge between primary and anchor.

    ``REVOLUTE``, ``PRISMATIC`` and ``HELICAL`` are the 1-DoF joints of articulated objects
    (the knowledge base K). ``FIXED`` and ``PLANAR`` are object-level relations between two
    rigid bodies (knowledge/rigid_tasks.py): a fixed SE(3) target of the primary relative to
    the anchor (pick to a goal, stack on a cube), and a planar SE(2) motion along the support
    (push to a goal on the table).
    """

    REVOLUTE = "revolute"
    PRISMATIC = "prismatic"
    HELICAL = "helical"
    FIXED = "fixed"
    PLANAR = "planar"


class Action(str, enum.Enum):
    """Action tokens: how the primary is driven along its joint.

    The articulated tokens are those of the knowledge base; ``PICK`` (grasp and carry to a
    target) and ``PLACE`` (put down on the anchor) are object-level, and so is ``PUSH`` when
    the joint is ``PLANAR``.
    """

    PULL = "pull"
    PUSH = "push"
    ROTATE = "rotate"
    LIFT = "lift"
    PRESS = "press"
    SLIDE = "slide"
    TWIST = "twist"
    PICK = "pick"
    PLACE = "place"


class Direction(str, enum.Enum):
    """Whether the instruction opens (increases the joint coordinate) or closes it."""

    OPEN = "open"
    CLOSE = "close"


class AxisRule(str, enum.Enum):
    """How the joint axis is read off the two parts' poses and boxes (docs/architecture.md).

    ``NONE``: the relation has no joint axis (the object-level relations of
    knowledge/rigid_tasks.py); no axis rule applies to it.
    """

    FRONT_NORMAL = "front_normal"
    FAR_EDGE_OF_FRONT = "far_edge_of_front"
    SHARED_EDGE = "shared_edge"
    OWN_AXIS = "own_axis"
    NONE = "none"


@dataclass(frozen=True)
class KinematicRelation:
    """One entry (primary part, anchor part, action token) of the knowledge base K."""

    category: str
    primary: str
    anchor: str
    action: Action
    joint: JointType
    axis_rule: AxisRule
    # Default joint targets (rad for revolute/helical, m for prismatic), measured from closed.
    open_target: float
    close_target: float = 0.0
    # Words that name this category or part in instructions ("fridge", "tap").
    synonyms: tuple[str, ...] = ()
    # Which edge of its front a door hinges on, where K knows ("vertical": a side edge, as a
    # fridge's; "bottom": a drop-down door, as an oven's); "" where it may be any.
    hinge: str = ""


@dataclass(frozen=True)
class Topology:
    """The relational topology the reasoner outputs for one instruction.

    ``q_target`` is the *change* of the joint coordinate the motion should achieve, signed in
    the opening sense (positive opens); a close instruction has a negative ``q_target``. For
    an object-level relation (joint ``FIXED`` or ``PLANAR``, axis rule ``NONE``) it is the
    height (m) of the primary's target centre above the anchor's centre: 0.04 for stacking one
    4 cm cube on another, 0 for a pick or push goal.
    """

    category: str
    primary: str
    anchor: str
    action: Action
    joint: JointType
    axis_rule: AxisRule
    direction: Direction
    q_target: float
    # Where the topology came from ("rules", "smollm", ...) and its confidence in [0, 1].
    source: str = "rules"
    confidence: float = 1.0
    # K's hinge prior for a door (KinematicRelation.hinge): "vertical", "bottom" or "".
    hinge: str = ""

    def to_dict(self) -> dict:
        """Plain JSON-ready values (enums as their strings)."""
        return {
            k: v.value if isinstance(v, enum.Enum) else v
            for k, v in dataclasses.asdict(self).items()
        }


@dataclass(frozen=True)
class OrientedBox:
    """An oriented bounding box: ``X_WB`` (centre and axes) and full ``extents`` along B's axes."""

    X_WB: RigidTransform
    extents: np.ndarray


@dataclass(frozen=True)
class PartObservation:
    """One part as perceived: its SE(3) pose, its box and the world-frame points it came from."""

    name: str
    # Pose of the part's frame B in W (for the anchor part, its frame is A: see
    # RelationalGraph.X_WA).
    X_WB: RigidTransform
    box: OrientedBox
    points_W: np.ndarray  # (N, 3)
    # Unit vector along the part's longest visible dimension (e.g. a handle's bar), in W.
    long_axis_W: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))


@dataclass(frozen=True)
class ScrewAxis:
    """A joint axis expressed in the anchor frame A.

    Revolute: unit direction ``u_A`` through point ``p_A`` (pitch 0). Prismatic: unit direction
    ``u_A`` (``p_A`` unused). Helical: ``u_A``, ``p_A`` and ``pitch`` (m per rad).
    The sign of ``u_A`` is chosen so that a positive joint coordinate opens.
    """

    joint: JointType
    u_A: np.ndarray
    p_A: np.ndarray
    pitch: float = 0.0


@dataclass(frozen=True)
class RelationalGraph:
    """Ψ: the topology instantiated with metric poses of its two parts and the joint axis."""

    topology: Topology
    primary: PartObservation
    anchor: PartObservation
    axis: ScrewAxis
    # Grasp target of the end effector at the primary part, in W.
    X_WG: RigidTransform
    time: float = 0.0
    # Other grasp targets on the primary's face, tried when X_WG cannot be followed along the
    # manifold or does not seal (in W, best first).
    grasp_alternatives: tuple[RigidTransform, ...] = ()
    # Other joint axes (in A, oriented to open) that perception could not rule out, e.g. the
    # other top edges of a lid that shows no hinge cue; the Replanner tells them apart by the
    # held part's own motion (``planning.replanning.turning_axis``).
    axis_hypotheses: tuple[ScrewAxis, ...] = ()

    @property
    def grasps(self) -> tuple[RigidTransform, ...]:
        """Every grasp candidate: X_WG, then the alternatives."""
        return (self.X_WG, *self.grasp_alternatives)

    @property
    def X_WP(self) -> RigidTransform:
        """Pose of the primary part P."""
        return self.primary.X_WB

    @property
    def X_WA(self) -> RigidTransform:
        """Pose of the anchor part A (the frame the joint axis is expressed in)."""
        return self.anchor.X_WB


@dataclass(frozen=True)
class TrackedPoses:
    """Live part poses from the tracker at ``time``; ``*_visible`` tells what vision saw."""

    time: float
    X_WP: RigidTransform
    X_WA: RigidTransform
    primary_visible: bool
    anchor_visible: bool
    # ICP inlier RMSE of the anchor registration (m); inf when not registered.
    anchor_rmse: float = float("inf")


@dataclass(frozen=True)
class ManifoldPlan:
    """An instantiated constraint manifold M_a(q) over [0, q_goal] (docs/architecture.md).

    ``X_WA`` is the anchor pose it was built from, ``X_WE0`` the end-effector pose at q = 0 of
    this plan, ``q_offset`` the joint coordinate already achieved before this plan began, and
    ``version`` increases with every replan.
    """

    X_WA: RigidTransform
    axis: ScrewAxis
    X_WE0: RigidTransform
    q_goal: float
    q_offset: float
    t_start: float
    version: int
    # Joint configurations along the plan at equally spaced q in [0, q_goal] (IK chained
    # from the measured arm), the null-space guide of differential IK; None if not planned.
    q_path: tuple | None = None
    # The hand's pose in the anchor frame when it grasped (q = 0 of the whole motion); the
    # achieved coordinate is measured from it, so replans do not accumulate error.
    X_AE_grasp: RigidTransform | None = None


class Phase(str, enum.Enum):
    """Sequencer phases, in order."""

    PERCEIVE = "perceive"
    REACH = "reach"
    GRASP = "grasp"
    EXECUTE = "execute"
    RELEASE = "release"
    DONE = "done"
    FAILED = "failed"


@dataclass(frozen=True)
class EpisodeResult:
    """What one episode achieved, measured against the simulator's ground truth."""

    instruction: str
    seed: int
    success: bool
    joint_type: str
    joint_delta: float
    q_target: float
    topology: dict
    phases: list
    replans: int
    latency_ms: dict
    failure_reason: str | None
    robot: str = "panda"
    category: str = ""
    reached_target: bool = False
    axis_error_deg: float | None = None
    axis_distance_cm: float | None = None
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    # Why the sequencer stopped early even when the joint moved enough (else None).
    sequencer_failure: str | None = None
    # The joint change the pipeline itself estimated (from tracked poses), for comparison.
    joint_delta_estimated: float | None = None
    # Replans because a traversal ended short of the target.
    completion_replans: int = 0
    # How far the object's root moved during the episode (m; ground truth, evaluation only).
    object_displacement_m: float | None = 0.0

    # Replans because the hand stalled behind its command.
    stall_replans: int = 0
    # The joint change while the robot held the part (sealed, in execution); ground truth.
    joint_delta_held: float | None = None
    # False on a hardware station: joint_delta is then the pipeline's own estimate.
    ground_truth: bool = True
    # The joint the deltas above are of: the task joint (``task_joint``), or another that
    # the instruction names as well and that moved further (a double oven's other door);
    # ground truth.
    judged_joint: str | None = None
    task_joint: str | None = None
    # Replans onto a screw fitted to the hand's motion, and that refined axis's angle (deg)
    # and line distance (cm) from the true joint (None without a refinement).
    refinements: int = 0
    axis_error_refined_deg: float | None = None
    axis_distance_refined_cm: float | None = None
    # Switches of the plan to another of perception's axis hypotheses, by the held part's
    # turn (the axis switched to is then the "refined" one above).
    axis_switches: int = 0
    # What the probing pull found (joint, which axis explained it, how far the hand moved
    # and turned); None when no probe ran. An axis it set is judged as the "refined" one.
    probe: dict | None = None
    # Where scene set-up placed a loaded object and why (scenes/placement.py), else None.
    placement: dict | None = None
    # How long (s) an arm link touched the object, and the table or anything else (a
    # distractor, a counter), during the reach (evaluation.ReachContacts).
    reach_contact_object_s: float | None = None
    reach_contact_table_s: float | None = None
    # A rigid task ("pick_cube", "stack_cube", "push_cube"; empty for articulated) and its own
    # measures (distance to goal, offsets, final_error_m; evaluation_cubes.py).
    task: str = ""
    task_metrics: dict | None = None
    # The fraction of the task part an occluder hid in the first frame (None: no occluder).
    occlusion: float | None = None
    # The executor was handed the simulator's part poses and joint axis instead of
    # perception's (scenario ``oracle``, bench/oracle.py; evaluation only).
    oracle: bool = False
    # What perception ran on, read from the scenario run (episode.perception_of): the
    # segmenter, whether the depth had the sensor's noise, and whether any oracle was used.
    perception: dict | None = None

    def to_dict(self) -> dict:
        """Plain JSON-ready values; a rigid task's record has its own measures instead of
        the joint fields."""
        out = dataclasses.asdict(self)
        if self.task:
            for name in JOINT_FIELDS:
                out.pop(name, None)
        else:
            out.pop("task", None)
            out.pop("task_metrics", None)
        return out


# EpisodeResult fields about the articulated joint, left out of a rigid task's record.
JOINT_FIELDS = (
    "joint_type",
    "joint_delta",
    "q_target",
    "joint_delta_held",
    "joint_delta_estimated",
    "axis_error_deg",
    "axis_distance_cm",
    "axis_error_refined_deg",
    "axis_distance_refined_cm",
    "completion_replans",
    "stall_replans",
    "refinements",
    "axis_switches",
    "probe",
    "placement",
    "reach_contact_object_s",
    "reach_contact_table_s",
    "object_displacement_m",
)


@dataclass(frozen=True)
class PerceptionState(SharedWhenCopied):
    """Output of the PerceptionSystem: the graph once found, or why it could not be."""

    graph: RelationalGraph | None = None
    failure: str | None = None
    attempts: int = 0


@dataclass(frozen=True)
class TrackerState(SharedWhenCopied):
    """Output of the PoseTracker; ``poses`` is None until the first frame is registered."""

    poses: TrackedPoses | None = None
    # Grasp offset X_EP captured when the suction cup sealed (primary follows the hand).
    X_EP: RigidTransform | None = None
    # Time since which the anchor has not been seen (None while it is seen).
    anchor_lost_since: float | None = None
    lost: bool = False
    # The cup has held the primary at some point (it may have moved it since).
    held_once: bool = False
    # While held: the primary where the cup sealed, whether the frames show it moving with
    # the hand (None: cannot tell yet; False: it stayed, the cup holds something else), and
    # how many frames in a row have shown it stay.
    X_WP_sealed: RigidTransform | None = None
    held_follows: bool | None = None
    held_doubts: int = 0


@dataclass(frozen=True)
class ManifoldProgress:
    """Where the ManifoldTrajectorySource is along the current plan."""

    # Total joint coordinate commanded now (the plan's offset included).
    q_commanded: float = 0.0
    # Fraction of the current plan's traversal done, in [0, 1].
    fraction: float = 0.0

    @property
    def done(self) -> bool:
        return self.fraction >= 1.0


@dataclass(frozen=True)
class ReplannerState(SharedWhenCopied):
    """Output of the Replanner: the current manifold plan and how many replans happened."""

    plan: ManifoldPlan | None = None
    # Replans because the anchor moved.
    replans: int = 0
    # Replans because a traversal ended short of the target.
    completions: int = 0
    # Replans because the hand stalled behind its command, and since when it lags (s).
    stall_replans: int = 0
    stalled_since: float | None = None
    # The joint coordinate achieved so far, as the pipeline itself estimates it (from the
    # tracked anchor and the hand's forward kinematics); None before execution.
    q_achieved: float | None = None
    # Why execution cannot go on (e.g. "stalled: ..."); the sequencer releases and fails.
    failure: str | None = None
    # Replans onto a screw fitted to the hand's own motion (online refinement), the latest
    # refined axis (in the anchor frame A, oriented so that the commanded motion is positive)
    # and the tracked anchor pose X_WA when it was fitted; None until a refinement.
    refinements: int = 0
    refined_axis: ScrewAxis | None = None
    X_WA_refined: RigidTransform | None = None
    # The hand's poses X_AE in the tracked anchor frame at each update of this execution
    # (the first at the grasp): what the screw is fitted to.
    hand_samples: tuple = ()
    # How many consecutive fits so far departed from the plan's axis (a refinement waits
    # for ``refine_confirmations`` of them).
    refine_votes: int = 0
    # Regrasping (beyond the paper): the arm cannot follow the manifold further from this
    # grasp (it stalled at its joint limits, or after its stall replan) although the part has
    # moved; ``regrasp`` asks the sequencer to release, grasp the part again where it now is
    # and go on from ``q_achieved``. ``regrasps`` counts the requests; ``t_execute`` is the
    # start (the sequencer's ``t_phase``) of the execution the current plan belongs to, and
    # ``q_at_grasp`` the coordinate achieved when that grasp began.
    regrasp: bool = False
    regrasps: int = 0
    t_execute: float | None = None
    q_at_grasp: float = 0.0
    # Whether a regrasp may follow if this grasp is lost now (regrasps left, and the part
    # moved far enough since it began): a seal that tears then is grasped again.
    regrasp_ready: bool = False
    # Axis hypotheses (``RelationalGraph.axis_hypotheses``): which one the plan is on (0 the
    # perceived axis, i the i-th hypothesis), how many times the held part's turn switched
    # the plan to another, and how many consecutive updates the latest turn voted for one.
    hypothesis: int = 0
    axis_switches: int = 0
    hypothesis_votes: int = 0
    # The hand's turn in the tracked anchor frame since this grasp (a rotation vector, rad),
    # summed over the updates in which the anchor's track did not jump (a jump turns the
    # tracked frame, not the hand), and the last update's tracked anchor and hand poses (W).
    hand_turn_A: np.ndarray | None = None
    X_WA_last: RigidTransform | None = None
    X_WE_last: RigidTransform | None = None
    # The tracked anchor's displacement since this grasp (m, in W), summed over the same
    # updates (a wrong hypothesis drags the body along; a jump of the track is no drag).
    anchor_drag_W: np.ndarray | None = None
    # Probing: whether the current plan is the probe's straight pull, and what the probe
    # found (planning.replanning.ProbeResult; None before, or without a probe); ``probes``
    # counts the probes that set the axis.
    probing: bool = False
    probe: object | None = None
    probes: int = 0
    # After a probe whose pull moved the body (a light box tips under it): the axis it found,
    # planned on once the hand is back where the probe began (the plan meanwhile the return).
    probe_found: ScrewAxis | None = None
    # The tracked anchor poses at the probe's hand samples after the first (X_WA, in W).
    probe_anchors: tuple = ()


@dataclass(frozen=True)
class SequencerStatus:
    """The sequencer's phase, when it began, the phase log and the failure reason."""

    phase: Phase = Phase.PERCEIVE
    t_phase: float = 0.0
    log: tuple = ()
    failure: str | None = None
    # In RELEASE: the part is let go to be grasped again (the replanner asked for a regrasp,
    # or the seal tore with the part well on its way and the replanner allowed one).
    regrasp: bool = False


@dataclass(frozen=True)
class PlannedJointPath(SharedWhenCopied):
    """A joint-space motion the sequencer planned and commands: configurations ``qs`` (k × n,
    the controller model's positions) at simulation times ``times`` (k), planned at
    ``t_planned`` (which names it: a new plan has a new time). ``collision_free``: the transit
    was planned around the perceived obstacles by RRT-Connect (``planning/collision_free.py``)
    rather than a straight joint-space move. For display (Meshcat) and inspection."""

    t_planned: float
    times: np.ndarray
    qs: np.ndarray
    collision_free: bool = False
