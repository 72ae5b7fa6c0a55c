"""What the pipeline thought, drawn into Meshcat beside the simulated scene.

Under ``/relafford`` (each folder a layer that Meshcat's control panel shows and hides):

- ``primary`` and ``anchor``: triads at the tracked X_WP and X_WA (they move with the track);
- ``anchor/axis``: the perceived joint axis, an orange arrow in the anchor frame (so it moves
  with the tracked anchor); ``anchor/refined_axis`` in magenta once screw refinement replans;
- ``truth/axis``: the simulator's joint axis in green, only when asked (evaluation);
- ``points/primary`` and ``points/anchor``: the parts' perceived points, coloured by mask;
- ``plan/v0``: the planned end-effector path in blue; ``plan/vN``: each replanned remainder
  in green, shown from the time it was planned (as in the paper's closed-loop figure).

The drawing functions are plain (they take a Meshcat and values); :class:`MeshcatOverlay`
is the thin LeafSystem that calls them at a fixed period from the pipeline's monitor ports.
With a recording running, poses and visibility go into it at their simulation time.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Cylinder, Meshcat, MeshcatCone, Rgba
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import EventStatus, LeafSystem

from relafford_drake.graph import JointType, ManifoldPlan, ScrewAxis
from relafford_drake.kinematics.manifolds import manifold_pose

ROOT = "/relafford"
AXIS_RGBA = Rgba(1.0, 0.55, 0.0, 1.0)
REFINED_RGBA = Rgba(0.85, 0.1, 0.85, 1.0)
TRUTH_RGBA = Rgba(0.1, 0.75, 0.2, 1.0)
PLAN_RGBA = Rgba(0.1, 0.3, 1.0, 1.0)
REPLAN_RGBA = Rgba(0.1, 0.8, 0.3, 1.0)
REACH_RGBA = Rgba(0.3, 0.3, 0.3, 1.0)
POINTS_RGBA = {"primary": Rgba(1.0, 0.2, 0.2, 1.0), "anchor": Rgba(0.2, 0.5, 1.0, 1.0)}
# Meshcat's camera (world frame, m): beside and in front of the robot, looking at the object.
CAMERA_POSITION, CAMERA_TARGET = (0.1, -1.3, 0.9), (0.62, 0.0, 0.3)
# Samples along a drawn manifold, and how long (m) an axis arrow is drawn.
PATH_SAMPLES = 40
AXIS_LENGTH = 0.5


def _z_to(u: np.ndarray) -> RotationMatrix:
    """A rotation taking +z to the unit vector ``u``."""
    u = np.asarray(u, float) / np.linalg.norm(u)
    return RotationMatrix.MakeFromOneVector(u, 2)


def draw_triad(meshcat: Meshcat, path: str, length: float = 0.1, radius: float = 0.004) -> None:
    """Red, green and blue cylinders along x, y, z of the frame at ``path``."""
    for k, rgba in enumerate((Rgba(1, 0, 0, 1), Rgba(0, 1, 0, 1), Rgba(0, 0, 1, 1))):
        axis = np.eye(3)[k]
        meshcat.SetObject(f"{path}/{'xyz'[k]}", Cylinder(radius, length), rgba)
        meshcat.SetTransform(f"{path}/{'xyz'[k]}", RigidTransform(_z_to(axis), axis * length / 2))


def draw_arrow(
    meshcat: Meshcat, path: str, start: np.ndarray, u: np.ndarray, length: float, rgba: Rgba
) -> None:
    """An arrow from ``start`` along ``u`` (in the frame of ``path``'s parent)."""
    R = _z_to(u)
    u = np.asarray(u, float) / np.linalg.norm(u)
    shaft = 0.85 * length
    meshcat.SetObject(f"{path}/shaft", Cylinder(0.006, shaft), rgba)
    meshcat.SetTransform(f"{path}/shaft", RigidTransform(R, np.asarray(start) + u * shaft / 2))
    meshcat.SetObject(f"{path}/head", MeshcatCone(length - shaft, 0.018, 0.018), rgba)
    # MeshcatCone's apex is at its origin, opening along +z: turn it to point along u.
    tip = np.asarray(start) + u * length
    meshcat.SetTransform(f"{path}/head", RigidTransform(_z_to(-u), tip))


def draw_axis(
    meshcat: Meshcat, path: str, axis: ScrewAxis, near_A: np.ndarray, rgba: Rgba = AXIS_RGBA
) -> None:
    """``axis`` (in the frame of ``path``'s parent, the anchor's): a revolute axis as an arrow
    along its line centred at the point nearest ``near_A`` (the primary); a prismatic one as
    an arrow from the primary along the slide."""
    u = np.asarray(axis.u_A, float) / np.linalg.norm(axis.u_A)
    near_A = np.asarray(near_A, float)
    if axis.joint == JointType.PRISMATIC:
        start = near_A
    else:
        p = np.asarray(axis.p_A, float)
        start = p + ((near_A - p) @ u) * u - u * AXIS_LENGTH / 2
    draw_arrow(meshcat, path, start, u, AXIS_LENGTH if axis.joint != JointType.PRISMATIC else 0.25,
               rgba)  # fmt: skip


def plan_path_W(plan: ManifoldPlan, samples: int = PATH_SAMPLES) -> np.ndarray:
    """The end-effector positions along ``plan`` from its start to its goal (3 × samples)."""
    qs = np.linspace(0.0, plan.q_goal, samples)
    return np.column_stack(
        [manifold_pose(plan.X_WA, plan.axis, plan.X_WE0, q).translation() for q in qs]
    )


def draw_points(meshcat: Meshcat, path: str, points_W: np.ndarray, rgba: Rgba) -> None:
    from pydrake.perception import PointCloud

    pts = np.asarray(points_W, float)
    if len(pts) > 3000:  # enough to see the part
        pts = pts[:: int(np.ceil(len(pts) / 3000))]
    cloud = PointCloud(len(pts))
    cloud.mutable_xyzs()[:] = pts.T
    meshcat.SetObject(path, cloud, point_size=0.004, rgba=rgba)


class MeshcatOverlay(LeafSystem):
    """Draws the relational graph, the axes, the planned and replanned paths and the part
    points into ``meshcat`` every ``period`` s (see the module docstring). ``truth`` (an
    optional (point, direction) of the true joint axis in W) is drawn only when given: it is
    evaluation, never the pipeline's.

    .. pydrake_system::

        name: MeshcatOverlay
        input_ports:
        - perception
        - tracked_poses
        - manifold_plan
        - replanner_status
    """

    def __init__(self, meshcat: Meshcat, period: float = 0.1, truth=None):
        super().__init__()
        self._meshcat = meshcat
        self._truth = truth
        self._perception = self.DeclareAbstractInputPort("perception", AbstractValue.Make(None))
        self._tracked = self.DeclareAbstractInputPort("tracked_poses", AbstractValue.Make(None))
        self._plan = self.DeclareAbstractInputPort("manifold_plan", AbstractValue.Make(None))
        self._status = self.DeclareAbstractInputPort("replanner_status", AbstractValue.Make(None))
        self.DeclarePeriodicPublishEvent(period, 0.0, self._draw)
        # What has been drawn already (drawing state, not simulation state).
        self._graph_time = None
        self._plans: set[int] = set()
        self._refined = False
        meshcat.Delete(ROOT)
        meshcat.SetCameraPose(np.array(CAMERA_POSITION), np.array(CAMERA_TARGET))
        if truth is not None:
            point, direction = truth
            u = np.asarray(direction, float) / np.linalg.norm(direction)
            draw_arrow(meshcat, f"{ROOT}/truth/axis", np.asarray(point) - u * AXIS_LENGTH / 2, u,
                       AXIS_LENGTH, TRUTH_RGBA)  # fmt: skip

    def _draw(self, context) -> EventStatus:
        m, t = self._meshcat, context.get_time()
        perception = self._perception.Eval(context)
        graph = getattr(perception, "graph", None)
        if graph is None:
            return EventStatus.Succeeded()
        if self._graph_time != graph.time:
            self._graph_time = graph.time
            for name in ("primary", "anchor"):
                draw_triad(m, f"{ROOT}/{name}/triad")
                part = getattr(graph, name)
                if len(part.points_W):
                    draw_points(m, f"{ROOT}/points/{name}", part.points_W, POINTS_RGBA[name])
            near_A = graph.X_WA.inverse() @ graph.X_WP.translation()
            draw_axis(m, f"{ROOT}/anchor/axis", graph.axis, near_A)
        tracked = self._tracked.Eval(context)
        poses = getattr(tracked, "poses", None)
        X_WP = poses.X_WP if poses is not None else graph.X_WP
        X_WA = poses.X_WA if poses is not None else graph.X_WA
        m.SetTransform(f"{ROOT}/primary", X_WP, t)
        m.SetTransform(f"{ROOT}/anchor", X_WA, t)
        plan = self._plan.Eval(context)
        if isinstance(plan, ManifoldPlan) and plan.version not in self._plans:
            self._plans.add(plan.version)
            path = f"{ROOT}/plan/v{plan.version}"
            rgba = PLAN_RGBA if len(self._plans) == 1 else REPLAN_RGBA  # the first is the plan
            m.SetLine(path, plan_path_W(plan), 3.0, rgba)
            m.SetProperty(path, "visible", True, t)
        status = self._status.Eval(context)
        refined = getattr(status, "refined_axis", None)
        if refined is not None and not self._refined:
            self._refined = True
            X_WA_r = getattr(status, "X_WA_refined", None)
            X_WA_r = X_WA if X_WA_r is None else X_WA_r
            near_A = X_WA_r.inverse() @ X_WP.translation()
            draw_axis(m, f"{ROOT}/anchor/refined_axis", refined, near_A, REFINED_RGBA)
            m.SetProperty(f"{ROOT}/anchor/refined_axis", "visible", True, t)
        return EventStatus.Succeeded()
