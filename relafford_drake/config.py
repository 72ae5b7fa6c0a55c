"""Settings of the pipeline's systems: plain dataclasses, one per system, a comment per field.

They are part of the scenario (``scenes/scenario.py`` composes them into ``Scenario``), but live
outside ``scenes/`` so that the pipeline (``systems/``, ``planning/``) depends on its own
settings and never on the simulated station.
"""

from dataclasses import dataclass, field
from typing import Optional

# The part segmenters a scenario may name (perception/segmentation.py: make_segmenter).
SEGMENTERS = ("label", "geometric")


@dataclass
class PerceptionConfig:
    """The PerceptionSystem: one relational graph from the static camera."""

    # The camera (a key of ``Scenario.cameras``) that perception and tracking read.
    camera: str = "static_camera"
    # Retry period (s) until the graph is found.
    period: float = 0.05
    # Give up (``perception_failed``) after this many attempts.
    max_attempts: int = 5
    # Part masks from: "geometric" (RGB-D geometry and priors, no ground truth; the default,
    # perception/geometric_segmentation.py) or "label" (the simulator's label image: an
    # oracle standing in for a text-prompted segmentation model, a named benchmark condition).
    segmenter: str = "geometric"


@dataclass
class TrackerConfig:
    """The PoseTracker: ICP of each frame's part points onto their first view."""

    # Tracker period (s); 0.1 s is 10 Hz.
    period: float = 0.1
    # Register the anchor in every frame; false is the "anchor-free" ablation, in which the
    # anchor is assumed to stay where perception first saw it.
    track_anchor: bool = True
    # Fewest points of a part needed to register it.
    min_anchor_points: int = 200
    min_primary_points: int = 30
    # A registration counts when its inlier RMSE (m) is below this and fitness above 0.3.
    max_rmse: float = 0.01
    # The anchor is declared lost after this long (s) without a registration.
    lost_after: float = 1.0
    # A registration that moves a part's centre further than this (m) or turns it more than
    # this (deg) in one update is implausible (ICP slid off, or latched onto something
    # else): it is not taken, and the part counts as unseen in that frame. The coarse ICP
    # pass reaches 9 cm; a 0.25 s shove moves the microwave about 6 cm a frame at 10 Hz.
    max_jump: float = 0.12
    max_jump_deg: float = 30.0
    # Before the hand holds the part, the object is registered whole, and only when the robot
    # leaves at least this fraction of its template in view: what the arm leaves of a box at
    # the end of an approach (its front wall, a strip of its lid) let ICP sink it 2 cm and
    # turn it 7 deg, and the reach was planned again after the drift.
    min_seen_before_hold: float = 0.5
    # While held, whether the primary moves with the hand is asked of the frame once the hand
    # has carried the part's centre this far (m) from where the cup sealed, and the cup is
    # judged on something else after this many frames in a row show the part where it was.
    held_test_motion: float = 0.04
    held_doubts: int = 2
    # The question is asked of the part's points within this radius (m) of where the cup
    # sealed: a mask that merged a static surface with the part (a sash and its frame's
    # coplanar front) would otherwise answer "stayed" from the static surface.
    held_test_radius: float = 0.15


@dataclass
class ReplannerConfig:
    """The Replanner: re-instantiates the manifold from live poses."""

    # Replan when the anchor moves and when a traversal ends short; false is the
    # "no replanning" ablation, which executes the first plan open loop.
    enabled: bool = True
    # Replan when the anchor has moved this far (m) or turned this much (deg) since the plan.
    max_translation: float = 0.05
    max_rotation_deg: float = 10.0
    # More anchor replans than this in one episode is a failure ("unstable"): the arm is
    # pushing the object around, or the anchor's tracking slides; release rather than chase.
    max_anchor_replans: int = 6
    # A traversal that ends further than this from the target (deg / m) is planned again...
    revolute_tolerance_deg: float = 2.0
    prismatic_tolerance: float = 0.01
    # ... at most this many times.
    max_completions: int = 2
    # The hand stalls when it lags its manifold command by more than this (m) for longer than
    # ``stall_time`` (s); the replanner then plans once more from where it is, and a second
    # stall fails the episode (``stalled``).
    stall_distance: float = 0.04
    stall_time: float = 1.0
    # A stall before the part has moved this far (deg / m) from the grasp is a push the wrong
    # way (a knob's or lever's turning sense is not in its shape): the stall replan then
    # tries the opposite sense, as a person does.
    reverse_below_deg: float = 1.0
    reverse_below: float = 0.005
    # Regrasping (beyond the paper): a long arc often leaves the arm's reach from one grasp
    # (a wrist joint reaches its limit half-way round a door). When the hand stalls with an
    # arm joint within ``limit_fraction`` of its range from a limit, or after its stall
    # replan, and the part has moved at least this much (deg / m) since the grasp, the
    # sequencer releases, grasps the part again where it now is and goes on, at most
    # ``max_regrasps`` times (none when ``enabled`` is false).
    max_regrasps: int = 2
    regrasp_min_rotation_deg: float = 5.0
    regrasp_min_translation: float = 0.02
    limit_fraction: float = 0.02
    # Online screw refinement (beyond the paper): while the part is held, fit the joint's
    # screw to the hand's own motion relative to the tracked anchor and replan the remainder
    # on it, at most this many times (none when ``enabled`` is false).
    max_refinements: int = 2
    # Fit once the hand has turned this much (deg; revolute) or slid this far (m; prismatic)
    # since the grasp (the n-th refinement waits for n times as much, so that later ones use
    # a longer arc)...
    refine_min_rotation_deg: float = 8.0
    refine_min_translation: float = 0.03
    # ... and replan on the fit when its direction is this far (deg) from the plan's, or
    # (revolute) its line passes this far (m) from the plan's at the grasp.
    refine_angle_deg: float = 3.0
    refine_distance: float = 0.015
    # ... in this many consecutive fits (one a tracker period), so that one fit's wobble on
    # a short arc does not move a right axis.
    refine_confirmations: int = 3
    # How far (deg) the hand's orientation may lag the part's (the suction cup twists by
    # degrees where it moves by millimetres): the fit weighs the hand's rotations against
    # 1 mm position errors by this, so that on a longer arc the positions decide the hinge.
    refine_twist_deg: float = 3.0
    # Distrust a fit whose observed positions lie further than this (m, RMS) from its arc or
    # line (the hand slipped, the anchor track jumped).
    refine_max_residual: float = 0.01
    # ... and only when the hand's path lies this far (m, RMS) from the plan's own arc or line,
    # and twice as far as from the fit's: a hand that already follows the plan says nothing
    # against it (on the suction cup's compliance a fit of a few degrees' arc wanders off a
    # right axis by more than refine_angle_deg). 0 turns the check off.
    refine_plan_residual: float = 0.004
    # Hand poses are recorded for the fit only while the tracked anchor is within this (m) of
    # where the plan has it; a knock restarts the record (it would fit the knock, not the joint).
    refine_anchor_quiet: float = 0.01
    # Axis hypotheses (beyond the paper): where perception could not decide the joint among a
    # few axes (a lid with no hinge cue: which top edge carries it), the replanner watches the
    # held part turn; once the hand has turned at least ``hypothesis_min_rotation_deg`` since
    # the grasp about another hypothesis (within ``hypothesis_max_angle_deg`` of it), in
    # ``refine_confirmations`` consecutive updates, it plans the rest on that one, at most
    # ``max_axis_switches`` times (none when ``enabled`` is false).
    hypothesis_min_rotation_deg: float = 3.0
    hypothesis_max_angle_deg: float = 30.0
    max_axis_switches: int = 2
    # The hand's turn is summed over updates; one in which the anchor's track turned more
    # than this (deg) or moved more than ``hypothesis_track_jump`` (m) is left out (a jump of
    # the track, not a motion of the part: a laptop base's registration jumped 15 degrees and
    # 2-3 cm in one update as its screen rose).
    hypothesis_track_jump_deg: float = 3.0
    hypothesis_track_jump: float = 0.01
    # ... and the switch waits until the tracked anchor has moved this far (m) since the
    # grasp, summed over the same updates: pulled on a wrong hinge, the part drags its body
    # along (a box slid 2-4 cm); on the right one the body stays.
    hypothesis_anchor_moved: float = 0.015
    # ... and the hand must be within this (m) of where turning about that hypothesis would
    # have carried it (a laptop base's track slid 1.5 cm in small steps: the hand seemed to
    # turn about another edge, but its position followed no edge's arc).
    hypothesis_max_residual: float = 0.01
    # Probing (beyond the paper): for a door, a lid or a drawer being opened, the first
    # ``probe_distance`` (m) of the motion is a straight pull back along the cup's axis
    # under the compliant arm (the initial tangent of any of them); the direction the hand
    # turned about then decides which of the perceived axis and its hypotheses the part
    # hinges on (``planning.replanning.probe_axis``: within ``probe_max_angle_deg``; a slide
    # when it turned less than ``probe_revolute_above_deg``). The probe ends early when the
    # hand stalls. Off when ``enabled`` is false.
    probe: bool = True
    probe_distance: float = 0.04
    probe_revolute_above_deg: float = 2.0
    probe_max_angle_deg: float = 25.0
    # A probe whose pull moved the tracked anchor more than this (m, deg) (a light box tips
    # up on the lid held level) returns the hand to where it began before the motion, so
    # that the body settles and the motion starts from the closed part.
    probe_return_moved: float = 0.01
    probe_return_moved_deg: float = 2.0


@dataclass
class TrajectoryConfig:
    """The ManifoldTrajectorySource: min-jerk traversal of the manifold coordinate."""

    # Peak joint rate along the manifold: rad/s (revolute, helical) and m/s (prismatic).
    revolute_rate: float = 0.45
    prismatic_rate: float = 0.08
    # Shortest traversal (s).
    min_duration: float = 1.0


@dataclass
class DifferentialIKConfig:
    """Differential IK on the manifold (Drake's DoDifferentialInverseKinematics)."""

    # Fraction of each arm joint's speed limit (from the robot model) it may use.
    joint_velocity_scale: float = 1.0
    # Joint acceleration limit (rad/s², m/s²); none when omitted.
    joint_acceleration_limit: Optional[float] = None  # noqa: UP045 (yaml_load_typed needs typing)
    # End-effector angular speed limit (rad/s) and translational speed limit (m/s).
    angular_speed_limit: float = 2.0
    translational_speed_limit: float = 0.6
    # Null-space pull towards the planned joint path.
    joint_centering_gain: float = 1.0


@dataclass
class ComplianceConfig:
    """Joint-space admittance while the part is held (``systems/compliance.py``): the arm
    yields to a part that is pushed or pulled instead of tearing the seal."""

    # Off is a stiff arm throughout (the joint PD alone).
    enabled: bool = True
    # Fraction of the hand's measured joint deflection the command gives way to: the
    # position stiffness while held is (1 - ratio) of the PD's.
    ratio: float = 0.9
    # Time constant (s) of the give (a first-order lag at the control period).
    time_constant: float = 0.01
    # Within a deadband the command stays stiff, so the arm still pushes a door against its
    # friction or a lid against its weight: up to this fraction of each joint's effort limit
    # (the deadband is fraction · effort / kp).
    stiff_torque_fraction: float = 0.1


@dataclass
class ReachPlannerConfig:
    """The collision-free transit to the pre-grasp (``planning/collision_free.py``): OMPL's
    RRT-Connect in joint space, each state and edge checked by Drake's
    SceneGraphCollisionChecker against the perceived part boxes and the robot's table."""

    enabled: bool = True
    # RRT-Connect's extension range (joint-space distance, rad), time limit (s) and random
    # seed (the same seed gives the same path).
    range: float = 0.5
    time_limit: float = 2.0
    seed: int = 0
    # Edge collision-check step (rad) and the clearance kept from perceived obstacles (m).
    edge_step: float = 0.05
    padding: float = 0.01
    # Joint acceleration limit (rad/s²) of the planned path's time parameterization; its
    # speed limit is SequencerConfig.transit_speed, capped by the arm's own limits.
    acceleration_limit: float = 2.0


@dataclass
class SequencerConfig:
    """The Sequencer's phase timings and distances."""

    # Stand-off of the pre-grasp pose along the approach axis (m).
    pregrasp_distance: float = 0.10
    # Joint speed (rad/s) of the transit to the pre-grasp, and its shortest duration (s).
    transit_speed: float = 1.2
    min_transit_time: float = 1.5
    # Duration of the approach from pre-grasp to grasp (s).
    approach_time: float = 1.2
    # The reach is planned again when the part moved this far (m) since it was planned, at
    # most ``max_rereaches`` times in one reach.
    regrasp_distance: float = 0.02
    max_rereaches: int = 3
    # Hold the grasp at least this long (s) after the seal before moving, and fail after
    # ``grasp_timeout`` without one.
    grasp_hold_time: float = 0.2
    grasp_timeout: float = 2.0
    # With no seal ``seal_settle`` (s) after reaching the grasp, press on along the cup's axis
    # at ``seal_advance_speed`` (m/s), up to ``seal_advance`` (m), until the vacuum reads a
    # seal (the perceived face can be a few mm off; 0 turns it off).
    seal_settle: float = 0.2
    seal_advance: float = 0.02
    seal_advance_speed: float = 0.02
    # Stay at the end of the traversal this long (s) before releasing.
    settle_time: float = 0.3
    # Back off this far (m) along the approach axis, in this long (s), after releasing.
    release_distance: float = 0.08
    release_time: float = 1.0
    # A grasp that did not take the part (the camera saw it stay where it was while the hand
    # moved; or the hand stalled, or the seal tore, before the part had moved this far, deg /
    # m): the cup sealed on something else. Let go, back off, and try the next perceived
    # grasp candidate; with none left, fail (``wrong_part``).
    retry_below_deg: float = 3.0
    retry_below: float = 0.015
    # A seal that tore before the part had gone this fraction of the way to its target is
    # retried on the next candidate too (corrected by the part's tracked motion): the motion
    # is far from done, and failing now would end it there.
    retry_torn_below_fraction: float = 0.5
    # The transit's collision-free planner.
    planner: ReachPlannerConfig = field(default_factory=ReachPlannerConfig)


@dataclass
class CubeTaskConfig:
    """The rigid tasks (PickCube, StackCube, PushCube): the cubes, the fingers' grip and the
    task controller's distances and timings (``systems/cube_controller.py``)."""

    # Cube half-size (m) and mass (kg): ManiSkill3's 4 cm cube, 50–100 g.
    cube_half_size: float = 0.02
    cube_mass: float = 0.08
    # Friction of cubes and finger pads.
    mu: float = 1.0
    # PickCube's goal marker (a sphere) and PushCube's goal disc radii (m): the scene draws
    # them, and perception registers these known models (as a model-based pose estimator is
    # given its object's mesh). ManiSkill3's disc is 0.1 m; its marker is hidden from the
    # policy's camera, ours is seen.
    goal_marker_radius: float = 0.012
    goal_disc_radius: float = 0.1
    # Where the tasks' cubes are spawned around (m, world): the ±0.1 m square's centre.
    workspace_centre: list[float] = field(default_factory=lambda: [0.45, 0.0])
    # Perception of the cubes and the goal: its period (s) and the smallest masks it trusts.
    perception_period: float = 0.1
    min_points: int = 30
    # The finger command when grasping: this far (m) inside the cube's faces per finger, so the
    # position-controlled fingers squeeze (kp · depth N each, within the effort limit).
    squeeze_depth: float = 0.015
    # The grasp is taken as held when the fingers stop within this of the cube's width (m);
    # narrower means nothing is between them (missed or dropped).
    grip_tolerance: float = 0.008
    # Heights (m) of the pre-grasp above the grasp and of the lift after it.
    pregrasp_height: float = 0.10
    lift_height: float = 0.08
    # End-effector speed along straight segments (m/s) and joint speed of transits (rad/s).
    linear_speed: float = 0.15
    transit_speed: float = 1.0
    # Time the fingers take to close or open (s).
    finger_time: float = 0.6
    # Grasps tried before failing with "grasp missed".
    max_grasp_attempts: int = 3
    # The cube's approach is planned again when it moved this far (m) since it was planned.
    replan_distance: float = 0.01
    # Stack: release the top cube this far (m) above its resting height.
    release_clearance: float = 0.003
    # Push: the hand's fingertips' height above the table (m), the stand-off behind the cube
    # before a push (m), the longest push stroke between looks (m), and how far the cube may
    # stray sideways off the push line (m) before the hand backs off and re-approaches.
    push_height: float = 0.015
    push_standoff: float = 0.04
    push_stroke: float = 0.04
    push_lateral_tolerance: float = 0.012
    max_push_strokes: int = 12
