"""What the pipeline thought, drawn into Meshcat beside the simulated scene.

Under ``/relafford`` (each folder a layer that Meshcat's control panel shows and hides):

- ``primary`` and ``anchor``: triads at the tracked X_WP and X_WA (they move with the track);
- ``anchor/axis``: the perceived joint axis, an orange arrow in the anchor frame (so it moves
  with the tracked anchor); ``anchor/refined_axis`` in magenta once screw refinement replans;
- ``truth/axis``: the simulator's joint axis in green, only when asked (evaluation);
- ``points/primary`` and ``points/anchor``: the parts' perceived points, coloured by mask;
- ``plan/v0``: the planned end-effector path in blue; ``plan/vN``: each replanned remainder
  in green, shown from the time it was planned (as in the paper's closed-loop figure);
- ``reach/tT``: the sequencer's reach planned at T s (RRT-Connect's collision-free transit,
  or the straight joint-space move when that is free, then the approach), in grey: the
  joint-space path mapped to end-effector positions by the controller model's forward
  kinematics;
- ``text/k``: the phase, the topology and the latest latency figures, as a textured panel
  (below), each version shown from the time it was written;
- for the rigid tasks (:class:`CubeTaskOverlay`): ``cubes/primary`` and ``cubes/anchor``,
  triads at the perceived cube and at its goal (the goal marker, the cube it is stacked on,
  the goal disc), ``cubes/path/tT``: each joint path the task's sequencer planned (at T s),
  in blue, and the same ``text`` panel.

Meshcat has no text primitive (Drake 1.51's ``Meshcat`` draws shapes, meshes, lines, point
clouds and sliders; a slider's or button's name shows only in the live control panel, never
in a recording). The panel is therefore a mesh: :func:`text_mesh` renders the lines with
OpenCV's built-in Hershey font into a PNG and wraps it in a one-quad OBJ with an MTL that maps
it (``InMemoryMesh``), which Meshcat embeds in the scene, so it needs no network, no font
files, and plays back in a saved recording. Meshcat cannot change a mesh over time in a
recording, only poses and properties, so each new text is a new object whose ``visible``
property is switched at its simulation time; the text is rewritten when the phase changes
and at most every ``text_period`` s otherwise (an episode keeps a few dozen small PNGs).

The drawing functions are plain (they take a Meshcat and values); :class:`MeshcatOverlay`
is the thin LeafSystem that calls them at a fixed period from the pipeline's monitor ports.
With a recording running, poses and visibility go into it at their simulation time.
"""

from __future__ import annotations

import numpy as np
from pydrake.common import MemoryFile
from pydrake.common.value import AbstractValue
from pydrake.geometry import Cylinder, InMemoryMesh, Mesh, Meshcat, MeshcatCone, Rgba
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import EventStatus, LeafSystem

from relafford_drake.graph import (
    JointType,
    ManifoldPlan,
    PlannedJointPath,
    ScrewAxis,
    SequencerStatus,
    Topology,
)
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
# The text panel: its width (m), where its centre stands (W) and how often (s) at most it is
# rewritten between phase changes.
TEXT_WIDTH = 0.8
TEXT_CENTER = (0.45, 0.25, 0.95)
TEXT_PERIOD = 1.0
# Latency stages shown on the panel, in this order, when the episode has measured them.
TEXT_STAGES = ("perception", "tracking", "plan", "replan", "reach_planning", "control")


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


def joint_path_W(robot, ee_frame, qs: np.ndarray, context=None) -> np.ndarray:
    """The end-effector positions (3 × k) of the joint configurations ``qs`` (k × n) by the
    forward kinematics of ``robot`` (the controller's model) at ``ee_frame``."""
    context = context or robot.CreateDefaultContext()
    out = []
    for q in np.atleast_2d(qs):
        robot.SetPositions(context, q)
        out.append(ee_frame.CalcPoseInWorld(context).translation())
    return np.column_stack(out)


def text_lines(
    topology: Topology | None,
    status: SequencerStatus | None,
    latency=None,
    t: float = 0.0,
    planner=None,
) -> list[str]:
    """The panel's lines: the phase (and the failure), the probe (from the replanner's
    status ``planner``: probing, or what it found), the topology and the latency figures
    (the mean ms of each of ``TEXT_STAGES`` measured so far, from a ``LatencyLog``)."""
    lines = []
    if status is not None:
        line = f"t {t:5.1f} s   phase: {status.phase.value} (since {status.t_phase:.2f} s)"
        lines.append(line)
        if status.failure:
            lines.append(f"failed: {status.failure}"[:90])
    if getattr(planner, "probing", False):
        lines.append("probe: pulling straight back to see how the part moves")
    elif getattr(planner, "probe", None) is not None:
        p = planner.probe
        lines.append(
            f"probe: {p.joint.value}, axis {p.source} (hand moved {100 * p.motion:.1f} cm, "
            f"turned {p.turn_deg:.1f} deg)"
        )
    if topology is not None:
        lines.append(
            f"{topology.primary} -> {topology.anchor}: {topology.joint.value} "
            f"({topology.action.value}, q_target {topology.q_target:+.2f})"
        )
    if latency is not None:
        summary = latency.summary()
        figures = [f"{k} {summary[k]['mean']:.1f}" for k in TEXT_STAGES if k in summary]
        if figures:
            lines.append("latency ms (mean): " + ", ".join(figures))
    return lines


def text_image(lines: list[str], width_px: int = 1024, line_px: int = 40) -> np.ndarray:
    """``lines`` in black on a white panel, an RGBA image (OpenCV's Hershey font)."""
    import cv2

    image = np.full((line_px * max(len(lines), 1) + line_px // 2, width_px, 4), 255, np.uint8)
    for k, line in enumerate(lines):
        ascii_line = line.encode("ascii", "replace").decode()  # Hershey fonts are ASCII
        cv2.putText(image, ascii_line, (14, line_px * (k + 1)), cv2.FONT_HERSHEY_SIMPLEX, 0.9,
                    (0, 0, 0, 255), 2, cv2.LINE_AA)  # fmt: skip
    return image


def text_mesh(lines: list[str], width: float = TEXT_WIDTH) -> Mesh:
    """A ``width`` m wide quad in its frame's x–y plane (facing +z, centred on the origin)
    textured with ``lines``: an in-memory OBJ + MTL + PNG that Meshcat embeds."""
    import cv2

    image = text_image(lines)
    ok, png = cv2.imencode(".png", image)
    assert ok
    w, h = width / 2, width * image.shape[0] / image.shape[1] / 2
    obj = (
        "mtllib text.mtl\n"
        f"v {-w} {-h} 0\nv {w} {-h} 0\nv {w} {h} 0\nv {-w} {h} 0\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
        "usemtl text\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n"
    )
    mtl = "newmtl text\nKa 1 1 1\nKd 1 1 1\nmap_Kd text.png\n"
    return Mesh(
        InMemoryMesh(
            mesh_file=MemoryFile(obj, ".obj", "text.obj"),
            supporting_files={
                "text.mtl": MemoryFile(mtl, ".mtl", "text.mtl"),
                "text.png": MemoryFile(png.tobytes(), ".png", "text.png"),
            },
        ),
        1.0,
    )


def text_pose(center=TEXT_CENTER, camera=CAMERA_POSITION) -> RigidTransform:
    """The panel at ``center`` facing the default camera at ``camera``, its rows level."""
    z = np.asarray(camera, float) - np.asarray(center, float)
    z /= np.linalg.norm(z)
    x = np.cross([0.0, 0.0, 1.0], z)
    x /= np.linalg.norm(x)
    return RigidTransform(RotationMatrix(np.column_stack([x, np.cross(z, x), z])), center)


def show_from(meshcat: Meshcat, path: str, t: float) -> None:
    """``path`` hidden until ``t`` and shown from then on (live, and in a recording)."""
    meshcat.SetProperty(path, "visible", False, 0.0)
    meshcat.SetProperty(path, "visible", True, t)


class TextLayer:
    """The ``text`` layer's drawing state: a new panel ``text/k`` when the phase changes or
    ``period`` s after the last one, the previous one hidden from then on."""

    def __init__(self, meshcat: Meshcat, root: str = f"{ROOT}/text", period: float = TEXT_PERIOD):
        self._meshcat, self._root, self._period = meshcat, root, period
        self.count, self._phase, self._t = 0, None, -np.inf
        meshcat.SetTransform(root, text_pose())

    def due(self, t: float, phase) -> bool:
        return phase != self._phase or t - self._t >= self._period - 1e-9

    def draw(self, lines: list[str], t: float, phase) -> None:
        m = self._meshcat
        if self.count:
            m.SetProperty(f"{self._root}/{self.count - 1}", "visible", False, t)
        path = f"{self._root}/{self.count}"
        m.SetObject(path, text_mesh(lines))
        show_from(m, path, t)
        self.count, self._phase, self._t = self.count + 1, phase, t


def draw_text_panel(
    layer: TextLayer, status_port, context, topology, latency, planner_port=None
) -> None:
    """Write the text panel from a connected sequencer status port when it is due (with the
    replanner's status from ``planner_port`` when it is connected)."""
    if not status_port.HasValue(context):
        return
    status = status_port.Eval(context)
    if not isinstance(status, SequencerStatus):
        return
    planner = None
    if planner_port is not None and planner_port.HasValue(context):
        planner = planner_port.Eval(context)
    t = context.get_time()
    if layer.due(t, status.phase):
        layer.draw(text_lines(topology, status, latency, t, planner), t, status.phase)


class MeshcatOverlay(LeafSystem):
    """Draws the relational graph, the axes, the planned and replanned paths and the part
    points into ``meshcat`` every ``period`` s (see the module docstring). ``truth`` (an
    optional (point, direction) of the true joint axis in W) is drawn only when given: it is
    evaluation, never the pipeline's.

    The optional inputs: ``sequencer_status`` (with ``topology`` and ``latency``, a
    ``LatencyLog``, the text panel) and ``reach_path`` (with ``robot`` and ``ee_frame``, the
    controller's model, the reach layer); a layer whose input is not connected is not drawn.

    .. pydrake_system::

        name: MeshcatOverlay
        input_ports:
        - perception
        - tracked_poses
        - manifold_plan
        - replanner_status
        - sequencer_status (optional)
        - reach_path (optional)
    """

    def __init__(
        self,
        meshcat: Meshcat,
        period: float = 0.1,
        truth=None,
        *,
        robot=None,
        ee_frame=None,
        topology: Topology | None = None,
        latency=None,
    ):
        super().__init__()
        self._meshcat = meshcat
        self._truth = truth
        self._perception = self.DeclareAbstractInputPort("perception", AbstractValue.Make(None))
        self._tracked = self.DeclareAbstractInputPort("tracked_poses", AbstractValue.Make(None))
        self._plan = self.DeclareAbstractInputPort("manifold_plan", AbstractValue.Make(None))
        self._status = self.DeclareAbstractInputPort("replanner_status", AbstractValue.Make(None))
        self._sequencer = self.DeclareAbstractInputPort(
            "sequencer_status", AbstractValue.Make(None)
        )
        self._reach = self.DeclareAbstractInputPort("reach_path", AbstractValue.Make(None))
        self.DeclarePeriodicPublishEvent(period, 0.0, self._draw)
        # What has been drawn already (drawing state, not simulation state).
        self._graph_time = None
        self._plans: set[int] = set()
        self._refined = False
        self._reaches: set[float] = set()
        self._robot, self._ee_frame = robot, ee_frame
        self._robot_context = robot.CreateDefaultContext() if robot is not None else None
        self._topology, self._latency = topology, latency
        meshcat.Delete(ROOT)
        meshcat.SetCameraPose(np.array(CAMERA_POSITION), np.array(CAMERA_TARGET))
        self._text = TextLayer(meshcat)
        if truth is not None:
            point, direction = truth
            u = np.asarray(direction, float) / np.linalg.norm(direction)
            draw_arrow(meshcat, f"{ROOT}/truth/axis", np.asarray(point) - u * AXIS_LENGTH / 2, u,
                       AXIS_LENGTH, TRUTH_RGBA)  # fmt: skip

    def _draw(self, context) -> EventStatus:
        m, t = self._meshcat, context.get_time()
        draw_text_panel(
            self._text, self._sequencer, context, self._topology, self._latency, self._status
        )
        if self._robot is not None and self._reach.HasValue(context):
            reach = self._reach.Eval(context)
            if isinstance(reach, PlannedJointPath) and reach.t_planned not in self._reaches:
                self._reaches.add(reach.t_planned)
                path = f"{ROOT}/reach/t{reach.t_planned:.3f}"
                points = joint_path_W(self._robot, self._ee_frame, reach.qs, self._robot_context)
                m.SetLine(path, points, 3.0, REACH_RGBA)
                show_from(m, path, t)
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
            show_from(m, path, t)
        status = self._status.Eval(context)
        refined = getattr(status, "refined_axis", None)
        if refined is not None and not self._refined:
            self._refined = True
            X_WA_r = getattr(status, "X_WA_refined", None)
            X_WA_r = X_WA if X_WA_r is None else X_WA_r
            near_A = X_WA_r.inverse() @ X_WP.translation()
            draw_axis(m, f"{ROOT}/anchor/refined_axis", refined, near_A, REFINED_RGBA)
            show_from(m, f"{ROOT}/anchor/refined_axis", t)
        return EventStatus.Succeeded()


class CubeTaskOverlay(LeafSystem):
    """What the rigid tasks' pipeline thought (PickCube, StackCube, PushCube), drawn every
    ``period`` s: triads at the perceived cube (``cubes/primary``) and at its goal
    (``cubes/anchor``: the goal marker, the cube below, the goal disc), each joint path the
    sequencer planned (``cubes/path/tT``, end-effector positions by the controller model's
    forward kinematics, in blue, from the time it was planned) and the text panel.

    .. pydrake_system::

        name: CubeTaskOverlay
        input_ports:
        - cube_scene
        - planned_path
        - sequencer_status
    """

    def __init__(
        self,
        meshcat: Meshcat,
        robot,
        ee_frame,
        period: float = 0.1,
        *,
        topology: Topology | None = None,
        latency=None,
    ):
        super().__init__()
        self._meshcat = meshcat
        self._scene = self.DeclareAbstractInputPort("cube_scene", AbstractValue.Make(None))
        self._path = self.DeclareAbstractInputPort("planned_path", AbstractValue.Make(None))
        self._sequencer = self.DeclareAbstractInputPort(
            "sequencer_status", AbstractValue.Make(None)
        )
        self.DeclarePeriodicPublishEvent(period, 0.0, self._draw)
        self._robot, self._ee_frame = robot, ee_frame
        self._robot_context = robot.CreateDefaultContext()
        self._topology, self._latency = topology, latency
        # Drawing state: the paths drawn (by planning time), the triads drawn.
        self._paths: set[float] = set()
        self._triads: set[str] = set()
        meshcat.Delete(ROOT)
        meshcat.SetCameraPose(np.array(CAMERA_POSITION), np.array(CAMERA_TARGET))
        self._text = TextLayer(meshcat)

    def _draw(self, context) -> EventStatus:
        m, t = self._meshcat, context.get_time()
        draw_text_panel(self._text, self._sequencer, context, self._topology, self._latency)
        scene = self._scene.Eval(context)
        for name in ("primary", "anchor"):
            X = getattr(scene, f"X_W{name[0].upper()}", None)
            if X is None:
                continue
            path = f"{ROOT}/cubes/{name}"
            if name not in self._triads:
                self._triads.add(name)
                draw_triad(m, path, length=0.06)
                show_from(m, path, t)
            m.SetTransform(path, X, t)
        planned = self._path.Eval(context)
        if (
            isinstance(planned, PlannedJointPath)
            and len(planned.times) > 1
            and planned.t_planned not in self._paths
        ):
            self._paths.add(planned.t_planned)
            points = joint_path_W(self._robot, self._ee_frame, planned.qs, self._robot_context)
            if np.ptp(points, axis=1).max() > 1e-3:  # the fingers alone do not move the hand
                path = f"{ROOT}/cubes/path/t{planned.t_planned:.3f}"
                m.SetLine(path, points, 3.0, PLAN_RGBA)
                show_from(m, path, t)
        return EventStatus.Succeeded()
