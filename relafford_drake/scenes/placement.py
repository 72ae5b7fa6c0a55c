"""Reach-aware placement: set a loaded object up where the arm can do its task.

A person setting up a robot's workspace puts the object with its front towards the robot, on
the table or on a counter of the right height, so that the part to be moved stays within the
arm's comfortable reach for the whole motion. PartNet-Mobility models come with no placement,
so :func:`place_for_reach` does that: it keeps the object's seeded yaw and sideways offset,
and searches the distance of its front from the robot and the height of the counter under it.

This is scene set-up, not perception: it reads the model (the task joint, the nominal grasp
frame on the part) as a person looking at the object would, never the pipeline. For each
candidate it takes the nominal grasp frame along the joint's opening motion and asks the
robot's own inverse kinematics (``planning.grasp_ik``, its links kept off the table) to follow
it, as the pipeline's reach does (a drop-down door held low is set on a higher counter); the
static camera must see that path. Candidates are tried nearest-first to the hand's home
position; the first that the arm follows all the way wins, else the one it follows furthest.
:class:`Placement` says where the object went and why.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex

from relafford_drake.config import SequencerConfig
from relafford_drake.errors import UnreachablePoseError
from relafford_drake.graph import JointType
from relafford_drake.scenes.objects.base import GeneratedObject

# Front-face distances from the robot base (m) and counter heights (m) that are tried.
DISTANCES = (0.40, 0.45, 0.50, 0.55, 0.60, 0.65, 0.70)
HEIGHTS = (0.0, 0.1, 0.2, 0.3, 0.4)
# How far along its joint the task part is followed (rad for a hinge, m for a slider): the
# object's ``params["opening"]`` (the task's, from the knowledge base) with some slack, else
# these.
MAX_OPENING = {JointType.REVOLUTE: 1.4, JointType.PRISMATIC: 0.3}
OPENING_SLACK = 1.1
# The arm's comfortable zone for its hand (m): horizontal distance from the base, height.
# Candidates are ranked by how little their grasp path leaves it, then IK decides.
REACH_RING = (0.35, 0.70)
REACH_HEIGHT = (0.05, 0.75)
# Path samples checked by IK, and how many candidates get the (slower) IK check at most.
SAMPLES = 6
MAX_IK_CHECKS = 12
# IK random restarts per candidate (after the home configuration), and the pre-grasp standoff
# (m) whose IK must also solve, as in the pipeline's reach.
IK_STARTS = 4
# A path point must project this far (fraction of the image size) inside the static camera's
# image.
IMAGE_MARGIN = 0.05
# How far (m) the object's box must stay from the arm at its home configuration (the origins
# of the links above the table and the cup's tip: a link's surface is up to ~6 cm from its
# origin). An object set under the waiting hand is struck by the arm's first move.
HOME_CLEARANCE = 0.10


@dataclass(frozen=True)
class Placement:
    """Where a loaded object was set up, and why."""

    X_WO: RigidTransform
    front_distance: float  # m from the robot base to the object's front face
    height: float  # m, the counter under the object (0: on the table)
    followed: float  # fraction of the grasp path the arm's IK followed
    checked: int  # candidates checked by IK
    reason: str

    def as_dict(self) -> dict:
        return {
            "xyz": np.round(self.X_WO.translation(), 3).tolist(),
            "front_distance": self.front_distance,
            "height": self.height,
            "followed": round(self.followed, 3),
            "checked": self.checked,
            "reason": self.reason,
        }


def grasp_path_O(obj: GeneratedObject, samples: int = SAMPLES) -> list[RigidTransform]:
    """The nominal grasp frame in the object's frame O, from closed to the task's opening (or
    the joint's range) along the task joint: what the hand must follow."""
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    parser.SetAutoRenaming(True)
    (instance,) = parser.AddModelsFromString(obj.sdf, obj.model_format)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(obj.root_link, instance))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    joint = plant.GetJointByName(obj.joint.name, instance)
    q = plant.GetPositions(context)
    q[joint.position_start()] = obj.q0
    plant.SetPositions(context, q)
    X_OL = plant.GetFrameByName(obj.grasp_link, instance).CalcPoseInWorld(context)
    X_OG0 = X_OL @ obj.X_LG

    gt = obj.joint
    opening = obj.params.get("opening", MAX_OPENING.get(gt.joint, 0.3)) * OPENING_SLACK
    opening = min(opening, gt.upper - gt.lower)
    path = []
    for s in np.linspace(0.0, 1.0, samples + 1):
        theta = s * opening
        if gt.joint == JointType.PRISMATIC:
            motion = RigidTransform(theta * np.asarray(gt.axis_O, float))
        else:
            p = np.asarray(gt.point_O, float)
            R = RotationMatrix(_axis_angle(np.asarray(gt.axis_O, float), theta))
            motion = RigidTransform(p) @ RigidTransform(R) @ RigidTransform(-p)
        path.append(motion @ X_OG0)
    return path


def _axis_angle(axis: np.ndarray, theta: float) -> np.ndarray:
    from pydrake.common.eigen_geometry import AngleAxis

    return AngleAxis(theta, axis / np.linalg.norm(axis)).rotation()


def _candidate(X_WO: RigidTransform, depth: float, distance: float, height: float):
    """X_WO with the object's front face ``distance`` from the robot and its base at
    ``height``, keeping its yaw and sideways offset."""
    R = X_WO.rotation()
    x_O = R.matrix()[:, 0]
    y = X_WO.translation()[1] + x_O[1] * depth / 2  # the front's sideways offset
    return RigidTransform(R, np.array([distance, y, height]) - x_O * depth / 2)


def object_corners_O(obj: GeneratedObject) -> np.ndarray | None:
    """The 8 corners of the object's box in O (its footprint, from the table up to its
    ``params["height"]``), or None when its height is not known."""
    height = obj.params.get("height")
    if height is None:
        return None
    length, width = obj.footprint
    return np.array(
        [
            [sx * length / 2, sy * width / 2, z]
            for sx in (-1.0, 1.0)
            for sy in (-1.0, 1.0)
            for z in (0.0, float(height))
        ]
    )


def home_points_W(robot: MultibodyPlant, ee_frame, q_home) -> np.ndarray:
    """Points of the arm at its home configuration (W): the end effector's tip first, then
    each link's origin above the table top (not the base's)."""
    context = robot.CreateDefaultContext()
    robot.SetPositions(context, q_home)
    points = [ee_frame.CalcPoseInWorld(context).translation()]
    for index in range(robot.num_bodies()):
        body = robot.get_body(BodyIndex(index))
        p = robot.EvalBodyPoseInWorld(context, body).translation()
        if p[2] > 0.15:
            points.append(p)
    return np.array(points)


def box_distance_O(points_O: np.ndarray, corners_O: np.ndarray) -> float:
    """The least distance (m) from ``points_O`` to the axis-aligned box spanned by
    ``corners_O`` (0 for a point inside it)."""
    lo, hi = corners_O.min(axis=0), corners_O.max(axis=0)
    outside = np.maximum(lo - points_O, 0.0) + np.maximum(points_O - hi, 0.0)
    return float(np.min(np.linalg.norm(outside, axis=1)))


def _comfort(p_W: np.ndarray, p_home: np.ndarray) -> float:
    """Lower is better: how far the path leaves the arm's comfortable zone (metres outside a
    ring ``REACH_RING`` around the base, ``REACH_HEIGHT`` high), then its farthest point from
    the hand's home position."""
    r = np.linalg.norm(p_W[:, :2], axis=1)
    z = p_W[:, 2]
    outside = (
        np.maximum(REACH_RING[0] - r, 0)
        + np.maximum(r - REACH_RING[1], 0)
        + np.maximum(REACH_HEIGHT[0] - z, 0)
        + np.maximum(z - REACH_HEIGHT[1], 0)
    )
    return 10.0 * float(np.sum(outside)) + float(np.max(np.linalg.norm(p_W - p_home, axis=1)))


def _in_view(points_W: np.ndarray, calibration) -> bool:
    X_CW = calibration.X_PC.inverse()
    p_C = (X_CW.rotation().matrix() @ points_W.T).T + X_CW.translation()
    if np.any(p_C[:, 2] <= 0.1):
        return False
    K = calibration.intrinsics()
    u = K[0, 0] * p_C[:, 0] / p_C[:, 2] + K[0, 2]
    v = K[1, 1] * p_C[:, 1] / p_C[:, 2] + K[1, 2]
    mu, mv = IMAGE_MARGIN * calibration.width, IMAGE_MARGIN * calibration.height
    return bool(
        np.all((u > mu) & (u < calibration.width - mu) & (v > mv) & (v < calibration.height - mv))
    )


def follow_fraction(robot, ee_frame, path_W: list[RigidTransform], q_home) -> float:
    """How much of ``path_W`` (grasp, then the opening motion) the arm's IK follows from the
    best of a few starts (``search_grasp_configurations``)."""
    from relafford_drake.planning.grasp_ik import search_grasp_configurations

    try:
        followed, *_ = search_grasp_configurations(
            robot,
            ee_frame,
            path_W[0],
            SequencerConfig().pregrasp_distance,
            lambda X: _rolled_path(X, path_W),
            q_home,
            candidates=IK_STARTS,
        )
    except UnreachablePoseError:
        return 0.0
    return (1 + followed) / len(path_W)


def _rolled_path(X_WG_rolled: RigidTransform, path_W: list[RigidTransform]):
    """``path_W[1:]`` with the cup's roll about its axis that the grasp solution chose."""
    X_G0Gr = path_W[0].inverse() @ X_WG_rolled
    return [X @ X_G0Gr for X in path_W[1:]]


def placement_rank(follow: float, hidden: bool) -> tuple:
    """How a checked candidate ranks (larger is better): one the arm can grasp at all first,
    then one that shows the whole object (perception reads the hinge off the whole front: a
    refrigerator whose top is cut off gets its hinge on the wrong side), then how much of the
    motion the arm follows. A spot in full view the arm cannot even grasp is no use."""
    return (follow > 0.0, not hidden, follow)


def place_for_reach(
    obj: GeneratedObject, robot_spec, calibration=None
) -> tuple[GeneratedObject, Placement]:
    """``obj`` moved to where the arm of ``robot_spec`` follows its task part's opening
    motion, in view of ``calibration`` (the static camera) when given."""
    from relafford_drake.scenes.robots import home_positions, make_robot_plant

    robot, handles = make_robot_plant(robot_spec)
    ee_frame = handles.ee_frame(robot)
    q_home = home_positions(robot_spec)[: robot.num_positions()]
    arm_W = home_points_W(robot, ee_frame, q_home)
    p_home = arm_W[0]  # the end effector's tip

    path_O = grasp_path_O(obj)
    p_O = np.array([X.translation() for X in path_O])
    corners_O = object_corners_O(obj)
    # The box kept clear of the arm at home: the object's, or where its height is not known
    # (a toilet, a PartNet model), its footprint up to the closed part's grasp point at least.
    clear_O = corners_O
    if clear_O is None:
        length, width = obj.footprint
        top = max(float(p_O[0, 2]), 0.0)
        clear_O = np.array([[-length / 2, -width / 2, 0.0], [length / 2, width / 2, top]])
    depth = obj.footprint[0]
    candidates, near_arm = [], []
    for d in DISTANCES:
        for h in HEIGHTS:
            X_WO = _candidate(obj.X_WO, depth, d, h)
            R, p = X_WO.rotation().matrix(), X_WO.translation()
            p_W = (R @ p_O.T).T + p
            if calibration is not None and not _in_view(p_W, calibration):
                continue
            # Perception reads the hinge off the whole front (its edges, the panel the handle
            # is on): where some candidate shows the whole object, those come first.
            whole = (
                calibration is None
                or corners_O is None
                or _in_view((R @ corners_O.T).T + p, calibration)
            )
            score = _comfort(p_W, p_home) + 0.1 * h  # a counter only where it helps
            # Under the waiting arm (a yawed object's corner comes nearest): only if no spot
            # is clear of it.
            near = box_distance_O((arm_W - p) @ R, clear_O) < HOME_CLEARANCE
            (near_arm if near else candidates).append((not whole, score, d, h, X_WO))
    by_arm = not candidates and bool(near_arm)
    candidates = sorted(candidates or near_arm, key=lambda c: (c[0], c[1]))
    if not candidates:
        return obj, Placement(
            obj.X_WO,
            np.nan,
            float(obj.X_WO.translation()[2]),
            0.0,
            0,
            "no candidate keeps the task part in the camera's view",
        )
    best, checked = None, 0
    for hidden, _, d, h, X_WO in candidates[:MAX_IK_CHECKS]:
        f = follow_fraction(robot, ee_frame, [X_WO @ X for X in path_O], q_home)
        checked += 1
        if best is None or placement_rank(f, hidden) > placement_rank(best[0] + 1e-9, best[4]):
            best = (f, d, h, X_WO, hidden)
        if f >= 1.0:
            break
    f, d, h, X_WO, hidden = best
    if f >= 1.0:
        reason = "the arm follows the whole opening motion"
    else:
        reason = f"best found: the arm follows {f:.0%} of the opening motion"
    if hidden:
        reason += " (no candidate shows the whole object)"
    if by_arm:
        reason += f" (every spot is within {HOME_CLEARANCE:g} m of the arm at home)"
    placement = Placement(X_WO, d, h, f, checked, reason)
    return dataclasses.replace(obj, X_WO=X_WO), placement
