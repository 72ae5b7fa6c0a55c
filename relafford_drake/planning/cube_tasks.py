"""Planning for the rigid tasks: box grasps, push strokes and joint paths (pure functions).

- :func:`topdown_grasps` — a parallel-jaw grasp of a box from above: the hand's z axis down,
  its finger axis (y) along a pair of opposite faces' normal (an antipodal pair), one candidate
  per face pair and hand direction (4 for a cube), ranked by clearance from other objects.
- :func:`rank_by_reach` — the candidates' IK (pre-grasp and grasp), the reachable ones ordered
  by how little the arm must turn to get there.
- :func:`push_geometry` — where the closed fingers stand behind the cube for a push toward a
  goal, and where the stroke ends (the cube's centre on the goal).
- :class:`JointPath` — a time-parameterized joint path: min-jerk transits between two
  configurations, and straight end-effector lines as chained IK at min-jerk spaced times.

The end-effector frame E is the fingers' TCP (``scenes.robots.FINGER_TCP_Z``): at a grasp it
is the box's centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.trajectories import PiecewisePolynomial

from relafford_drake.errors import UnreachablePoseError
from relafford_drake.kinematics.manifolds import min_jerk, plan_duration
from relafford_drake.planning.grasp_ik import solve_pose_ik

# Half the closed fingers' extent along the hand's x axis (m): the pushing face is this far
# ahead of the TCP (the pybullet Panda's finger collision mesh spans x in ±0.0105).
FINGER_HALF_WIDTH = 0.0105
# The fingertips end this far beyond the TCP along the hand's z (m): 0.1122 − 0.1034.
FINGERTIP_BEYOND_TCP = 0.0088
# IK tolerances of the rigid tasks' poses (m, rad): a 4 cm cube leaves millimetres.
POSITION_TOLERANCE = 0.0005
ANGLE_TOLERANCE = 0.01


def solve_cube_ik(robot, ee_frame, X, q_seed, what: str = "pose", limit_margin: float = 0.2):
    """IK at the rigid tasks' tolerances (UnreachablePoseError naming ``what``)."""
    return solve_pose_ik(
        robot,
        ee_frame,
        X,
        q_seed,
        position_tolerance=POSITION_TOLERANCE,
        angle_tolerance=ANGLE_TOLERANCE,
        what=what,
        limit_margin=limit_margin,
    )


def hand_down(yaw: float) -> RotationMatrix:
    """A hand orientation pointing straight down (z = −z_W) with its x axis at ``yaw``."""
    x = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    z = np.array([0.0, 0.0, -1.0])
    return RotationMatrix(np.column_stack([x, np.cross(z, x), z]))


def topdown_grasps(
    X_WB: RigidTransform, half_size: float, obstacles=(), finger_clearance: float = 0.015
) -> list[RigidTransform]:
    """Top-down antipodal grasps X_WE of a cube at ``X_WB``: E at the cube's centre, the
    fingers closing along one of its face normals. Ordered by the clearance of the two
    fingers (``finger_clearance`` outside the faces) from the ``obstacles``' centres (x, y,
    z), largest first; equal ones keep the order of the yaws k·90°."""
    yaw0 = float(math.atan2(X_WB.rotation().matrix()[1, 0], X_WB.rotation().matrix()[0, 0]))
    out = []
    for k in range(4):
        R = hand_down(yaw0 + k * math.pi / 2)
        X = RigidTransform(R, X_WB.translation())
        y = R.matrix()[:, 1]
        fingers = [X.translation() + s * (half_size + finger_clearance) * y for s in (-1, 1)]
        clearance = min(
            (float(np.linalg.norm((f - np.asarray(o))[:2])) for f in fingers for o in obstacles),
            default=math.inf,
        )
        out.append((-round(clearance, 3), k, X))
    return [X for _, _, X in sorted(out, key=lambda c: (c[0], c[1]))]


@dataclass(frozen=True)
class ReachableGrasp:
    """A grasp the arm reaches: its pose, and the pre-grasp and grasp configurations."""

    X_WE: RigidTransform
    q_pre: np.ndarray
    q_grasp: np.ndarray


def rank_by_reach(
    robot, ee_frame, grasps, q_now: np.ndarray, pregrasp_height: float, weights=None
) -> list[ReachableGrasp]:
    """The ``grasps`` whose pre-grasp (``pregrasp_height`` straight above) and grasp have IK
    solutions, ordered by the weighted joint distance from ``q_now`` (the arm turns least),
    the given order breaking ties. Raises UnreachablePoseError when none is reachable."""
    out = []
    w = np.ones(len(q_now)) if weights is None else np.asarray(weights, float)
    for i, X in enumerate(grasps):
        X_pre = RigidTransform(X.rotation(), X.translation() + [0.0, 0.0, pregrasp_height])
        try:
            q_pre = solve_cube_ik(robot, ee_frame, X_pre, q_now, "pre-grasp")
            q_grasp = solve_cube_ik(robot, ee_frame, X, q_pre, "grasp")
        except UnreachablePoseError:
            continue
        cost = float(np.sum(w * np.abs(q_pre - q_now)))
        out.append((cost, i, ReachableGrasp(X, q_pre, q_grasp)))
    if not out:
        p = np.round(grasps[0].translation(), 3).tolist() if grasps else None
        raise UnreachablePoseError(f"no reachable top-down grasp of the cube at {p}")
    return [g for _, _, g in sorted(out, key=lambda c: (c[0], c[1]))]


@dataclass(frozen=True)
class PushGeometry:
    """A push of a cube toward a goal: the direction (unit, in the table's plane), the hand's
    pose with its pushing face ``standoff`` behind the cube, and at the end of the stroke (the
    cube's centre on the goal)."""

    direction: np.ndarray
    X_WE_pre: RigidTransform
    X_WE_end: RigidTransform
    distance: float


def push_geometry(
    cube_xy, goal_xy, half_size: float, tcp_height: float, standoff: float
) -> PushGeometry:
    """The push from the cube at ``cube_xy`` to ``goal_xy``, the hand's TCP at ``tcp_height``
    and its x axis (the closed fingers' pushing face) along the push."""
    cube_xy, goal_xy = np.asarray(cube_xy, float)[:2], np.asarray(goal_xy, float)[:2]
    delta = goal_xy - cube_xy
    distance = float(np.linalg.norm(delta))
    d = delta / distance if distance > 1e-9 else np.array([1.0, 0.0])
    R = hand_down(float(math.atan2(d[1], d[0])))
    behind = half_size + FINGER_HALF_WIDTH
    pre = cube_xy - d * (behind + standoff)
    end = goal_xy - d * behind
    return PushGeometry(
        direction=d,
        X_WE_pre=RigidTransform(R, [pre[0], pre[1], tcp_height]),
        X_WE_end=RigidTransform(R, [end[0], end[1], tcp_height]),
        distance=distance,
    )


def lateral_offset(cube_xy, X_WE: RigidTransform, direction) -> float:
    """How far (m) the cube's centre is off the push line through the hand's TCP."""
    d = np.asarray(direction, float)[:2]
    r = np.asarray(cube_xy, float)[:2] - X_WE.translation()[:2]
    return float(abs(d[0] * r[1] - d[1] * r[0]))


class JointPath:
    """Joint positions over time: ``value(t)`` (clamped to the path's ends)."""

    def __init__(self, times, qs):
        times = np.asarray(times, float)
        qs = np.asarray(qs, float)
        self.t_start, self.t_end = float(times[0]), float(times[-1])
        self.times, self.qs = times.copy(), qs.copy()
        if len(times) == 1:
            times = np.array([times[0], times[0] + 1e-6])
            qs = np.vstack([qs, qs])
        self._pp = PiecewisePolynomial.FirstOrderHold(times, qs.T)

    def value(self, t: float) -> np.ndarray:
        return self._pp.value(float(np.clip(t, self.t_start, self.t_end))).ravel()

    def done(self, t: float) -> bool:
        return t >= self.t_end

    @staticmethod
    def hold(q, t: float) -> JointPath:
        return JointPath([t], [q])

    @staticmethod
    def transit(q0, q1, t0: float, speed: float, min_time: float = 0.5, n: int = 25) -> JointPath:
        """Min-jerk from ``q0`` to ``q1`` starting at ``t0``, peak joint speed ≤ ``speed``."""
        q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
        T = plan_duration(float(np.max(np.abs(q1 - q0))), speed, min_time)
        s = np.linspace(0.0, 1.0, n)
        return JointPath(t0 + s * T, q0 + np.outer(min_jerk(s), q1 - q0))

    @staticmethod
    def line(
        robot,
        ee_frame,
        q0,
        X0: RigidTransform,
        X1: RigidTransform,
        t0: float,
        speed: float,
        min_time: float = 0.4,
        step: float = 0.01,
    ) -> JointPath:
        """The end effector along the straight line from ``X0`` to ``X1`` (orientation
        interpolated), from ``q0`` at ``t0``, peak speed ≤ ``speed`` m/s: IK chained from
        ``q0`` at points every ~``step`` m, at min-jerk spaced times. Raises
        UnreachablePoseError (naming the point) where a point has no solution."""
        p0, p1 = X0.translation(), X1.translation()
        length = float(np.linalg.norm(p1 - p0))
        angle = float(X0.rotation().inverse().multiply(X1.rotation()).ToAngleAxis().angle())
        n = max(2, int(math.ceil(max(length / step, angle / 0.1))) + 1)
        T = max(plan_duration(length, speed, min_time), plan_duration(angle, 1.0, min_time))
        s = np.linspace(0.0, 1.0, n)
        a = min_jerk(s)
        R0 = X0.rotation().ToQuaternion()
        R1 = X1.rotation().ToQuaternion()
        qs, q = [np.asarray(q0, float)], np.asarray(q0, float)
        for ai in a[1:]:
            X = RigidTransform(
                RotationMatrix(R0.slerp(float(ai), R1)) if angle > 1e-6 else X0.rotation(),
                p0 + ai * (p1 - p0),
            )
            q = solve_cube_ik(robot, ee_frame, X, q, "straight move", limit_margin=0.05)
            qs.append(q)
        return JointPath(t0 + s * T, qs)
