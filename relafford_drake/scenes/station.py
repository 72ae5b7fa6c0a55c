"""The simulated station: table, arm with suction cup, an articulated object, two RGB-D cameras.

Built in a fixed order, after ``manipulation.station.MakeHardwareStation``: DiagramBuilder →
MultibodyPlant (discrete, SAP) → Parser with our packages → models → actuators → Finalize →
hardware systems (gravity compensation, the compliant suction cup and the applied-force
concatenator) → cameras → visualization → exported ports named ``{thing}.{port}``.

Exported ports (what the robot's software may use; the hardware station has the same):
  inputs:  ``robot.desired_state``, ``suction.command``
  outputs: ``robot.state_estimated``, ``suction.vacuum``,
           ``{camera}.{color_image,depth_image_32f,label_image}`` for each scenario camera
  simulation only: ``object.applied_spatial_force`` (the disturbance harness), and the ground
  truth for evaluation, ``body_poses`` and ``query_object``
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    RenderEngineVtkParams,
    Role,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import BodyIndex, JacobianWrtVariable
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource
from pydrake.systems.sensors import ApplyCameraConfig

from relafford_drake.errors import ModelLoadError
from relafford_drake.scenes.cameras import camera_config
from relafford_drake.scenes.depth_sensor import DepthSensorModel, perturb_calibration
from relafford_drake.scenes.distractors import add_distractors
from relafford_drake.scenes.hardware import (
    GravityCompensation,
    SealableBody,
    SuctionCup,
)
from relafford_drake.scenes.objects import GeneratedObject, load_object
from relafford_drake.scenes.objects.base import counter_margins
from relafford_drake.scenes.render_meshes import lighten_perception_meshes
from relafford_drake.scenes.robots import (
    RobotHandles,
    RobotSpec,
    add_robot,
    home_positions,
    make_robot_plant,
    robot_spec,
)
from relafford_drake.scenes.scenario import Scenario
from relafford_drake.scenes.sdf import Link, Shape, model_text
from relafford_drake.sensors import CameraCalibration

# The image ports of every camera, named as Drake's RgbdSensor names them.
CAMERA_PORTS = ("color_image", "depth_image_32f", "label_image")

TABLE_SIZE = (1.3, 1.5, 0.05)
TABLE_CENTRE = (0.45, 0.0, -0.025)


def table_sdf(hydroelastic: str = "") -> str:
    """The table; ``hydroelastic="rigid"`` gives it a rigid hydroelastic top (the rigid tasks'
    compliant cubes rest on it without the point-contact box–box sinking)."""
    top = Shape(
        "top", "box", TABLE_SIZE, rgba=(0.55, 0.42, 0.3, 1.0), mu=0.8, hydroelastic=hydroelastic
    )
    return model_text("table", [Link("table", 20.0, TABLE_SIZE, shapes=[top])], [])


@dataclass
class GroundTruth:
    """What the simulator knows about the object: for evaluation and the harness only.

    Nothing in the pipeline receives this; ``evaluation.py`` (the result) and the disturbance
    harness read it.
    """

    plant: MultibodyPlant
    object: GeneratedObject
    object_instance: object

    def joint_position(self, root_context, truth=None) -> float:
        """The task joint's coordinate (or ``truth``'s, one of :attr:`joints`), signed so
        that positive opens."""
        truth = truth or self.object.joint
        plant_context = self.plant.GetMyContextFromRoot(root_context)
        joint = self.plant.GetJointByName(truth.name, self.object_instance)
        return float(joint.GetOnePosition(plant_context)) * truth.sign

    @property
    def joints(self) -> tuple:
        """The joints that can satisfy the instruction: the task joint first, then the
        object's ``equivalent_joints``."""
        return (self.object.joint, *self.object.equivalent_joints)

    def joint_positions(self, root_context) -> np.ndarray:
        """:meth:`joint_position` of each of :attr:`joints`."""
        return np.array([self.joint_position(root_context, j) for j in self.joints])

    def root_body(self):
        return self.plant.GetBodyByName(self.object.root_link, self.object_instance)

    def root_pose(self, root_context) -> RigidTransform:
        """X_WO of the object's root link."""
        plant_context = self.plant.GetMyContextFromRoot(root_context)
        return self.plant.EvalBodyPoseInWorld(plant_context, self.root_body())

    def mass(self) -> float:
        return sum(
            self.plant.get_body(b).default_mass()
            for b in self.plant.GetBodyIndices(self.object_instance)
        )


@dataclass
class Station:
    """The built station: the diagram, what the robot's software may know, and (simulation
    only) the plant and the ground truth, kept apart.

    ``robot_spec`` and ``calibrations`` are all the pipeline gets; ``part_labels`` (the
    scene's part names and their render labels) is ground truth that only the label-image
    oracle reads (``--segmenter label``). The hardware station (``scenes/hardware_station.py``)
    provides the same, its part labels only when the label segmenter is asked for, and no
    ground truth.
    """

    diagram: Diagram
    robot_spec: RobotSpec
    calibrations: dict[str, CameraCalibration]
    # Part name -> render labels: the vocabulary of the label-image oracle (ground truth).
    part_labels: dict[str, tuple[int, ...]]
    # Simulation only (None on hardware).
    ground_truth: GroundTruth | None = None
    plant: MultibodyPlant | None = None
    scene_graph: SceneGraph | None = None
    robot: RobotHandles | None = None
    suction: SuctionCup | None = None
    # The rigid tasks' cubes (scenes/cubes.py), for evaluation only; None otherwise.
    cubes: object | None = None
    # Render labels of the link the task part is grasped by (scene set-up, evaluation), and
    # the fraction of the task part an occluder hides in the first frame (None: no occluder).
    grasp_labels: tuple[int, ...] = ()
    occlusion: float | None = None

    # -- ground truth, for evaluation only ---------------------------------------------------
    @property
    def object(self) -> GeneratedObject:
        return self.ground_truth.object

    def object_joint_position(self, root_context) -> float:
        """The task joint's coordinate, signed so that positive opens (evaluation only)."""
        return self.ground_truth.joint_position(root_context)

    def object_root_pose(self, root_context) -> RigidTransform:
        """X_WO of the object's root link (evaluation only)."""
        return self.ground_truth.root_pose(root_context)


def make_station(
    scenario: Scenario, meshcat: Meshcat | None = None, hardware: bool | None = None
) -> Station:
    """The station for ``scenario``: simulated, or (``hardware``, default
    ``scenario.hardware``) the LCM drivers of a real robot. The object is the scenario's."""
    if scenario.hardware if hardware is None else hardware:
        from relafford_drake.scenes.hardware_station import make_hardware_station

        return make_hardware_station(scenario, meshcat)
    if scenario.task:
        from relafford_drake.scenes.cubes import make_cube_station

        build = lambda occluder=None, meshcat=None: make_cube_station(  # noqa: E731
            scenario, meshcat, occluder=occluder
        )
        part = lambda station: station.part_labels["red cube"]  # noqa: E731
    else:
        obj = load_object(scenario)
        build = lambda occluder=None, meshcat=None: make_simulated_station(  # noqa: E731
            scenario, obj, meshcat, occluder=occluder
        )
        part = lambda station: station.grasp_labels  # noqa: E731
    if scenario.occlusion <= 0.0:
        return build(meshcat=meshcat)
    return _with_occluder(scenario, build, part, meshcat)


def _with_occluder(scenario: Scenario, build, part, meshcat) -> Station:
    """The station with a panel hiding ``scenario.occlusion`` of the task part from the
    perception camera (scenes/occluder.py), placed from a probe render without it; the
    fraction it actually hides in the first frame is recorded in ``Station.occlusion``."""
    from relafford_drake.scenes.occluder import occluder_pose, part_mask

    camera = scenario.perception.camera
    probe = build()
    mask, depth = part_mask(probe, camera, part(probe))
    mount, target = scenario.cameras[camera], scenario.occlusion
    asked = target
    for attempt in range(2):  # placed once, then corrected by what the first one hid
        occluder = occluder_pose(mask, depth, mount, min(0.95, asked))
        station = build(occluder=occluder, meshcat=meshcat if attempt else None)
        seen, _ = part_mask(station, camera, part(station))
        hidden = 1.0 - float(seen.sum()) / max(1.0, float(mask.sum()))
        if occluder is None or abs(hidden - target) <= OCCLUSION_TOLERANCE:
            break
        asked += target - hidden
    if attempt == 0 and meshcat is not None:
        station = build(occluder=occluder, meshcat=meshcat)
    station.occlusion = hidden
    return station


# How close to the asked fraction the occluder's first placement must hide the part before
# it is placed again (the panel's pixel edges and perspective make the first one approximate).
OCCLUSION_TOLERANCE = 0.03


def make_simulated_station(
    scenario: Scenario, obj: GeneratedObject, meshcat: Meshcat | None = None, occluder=None
) -> Station:
    """Build the simulated station diagram for ``scenario`` with object ``obj`` (and the
    visual-only panel ``occluder``, scenes/occluder.py, when given)."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    plant.set_name("plant")
    parser = Parser(plant)
    parser.AddModelsFromString(table_sdf(), "sdf")
    plant.WeldFrames(
        plant.world_frame(),
        plant.GetFrameByName("table"),
        RigidTransform(np.array(TABLE_CENTRE)),
    )
    _add_counter(plant, parser, obj)
    robot = add_robot(plant, parser, robot_spec(scenario.robot))
    # The cameras see lighter copies of the arm's meshes (rendering them was most of a render).
    lighten_perception_meshes(
        plant, scene_graph, robot.instances, scenario.robot_camera_mesh_fraction
    )
    try:
        (obj_instance,) = parser.AddModelsFromString(obj.sdf, obj.model_format)
    except Exception as e:  # Drake raises RuntimeError/ValueError with the parser's message
        raise ModelLoadError(f"cannot parse the model of {obj.category!r}: {e}") from e
    root = plant.GetBodyByName(obj.root_link, obj_instance)
    if obj.fixed_base:
        plant.WeldFrames(plant.world_frame(), root.body_frame(), obj.X_WO)
    else:
        plant.SetDefaultFloatingBaseBodyPose(root, obj.X_WO)
    joint = plant.GetJointByName(obj.joint.name, obj_instance)
    joint.set_default_positions([obj.q0])
    add_distractors(
        plant, parser, scenario.distractors, scenario.random_seed, obj, perception_view(scenario)
    )
    add_occluder(plant, parser, occluder)

    cup_body = plant.GetBodyByName("cup", robot.cup_instance)
    X_CupTip = robot.ee_frame(plant).GetFixedPoseInBodyFrame()
    # Ground truth, for scene set-up and evaluation only (the occluder, the graders).
    part_body = plant.GetBodyByName(obj.grasp_link, obj_instance)
    plant.Finalize()
    # The robot starts at its home configuration.
    plant.SetDefaultPositions(robot.instance, home_positions(robot.spec))

    control_plant, _ = make_robot_plant(robot.spec)
    gravity = builder.AddSystem(GravityCompensation(control_plant))
    gravity.set_name("gravity_compensation")
    builder.Connect(plant.get_state_output_port(robot.instance), gravity.get_input_port())
    builder.Connect(gravity.get_output_port(), plant.get_actuation_input_port(robot.instance))
    # The object's PD-controlled actuators are its joint friction (scenes/partnet.py): gains
    # (0, Kd) and an effort limit, armed by a zero desired velocity. Left unconnected they
    # would be disarmed, and Drake 1.51's SAP driver then aborts on the robot's armed ones.
    if n := plant.num_actuators(obj_instance):
        still = builder.AddSystem(ConstantVectorSource(np.zeros(2 * n)))
        still.set_name("object_joint_friction")
        builder.Connect(still.get_output_port(), plant.get_desired_state_input_port(obj_instance))

    # The cup seals on whatever it touches: every body but the robot's own.
    suction = builder.AddSystem(
        SuctionCup(
            cup_body.index(),
            X_CupTip,
            sealable_bodies(plant, scene_graph, scenario.suction, exclude=robot.instances),
            period=scenario.control_period,
            params=scenario.suction,
        )
    )
    suction.set_name("suction_cup")
    builder.Connect(plant.get_body_poses_output_port(), suction.GetInputPort("body_poses"))
    builder.Connect(
        plant.get_body_spatial_velocities_output_port(),
        suction.GetInputPort("body_spatial_velocities"),
    )
    builder.Connect(
        suction.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port()
    )

    calibrations = add_cameras(builder, plant, scene_graph, scenario, robot)

    if meshcat is not None:
        MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat, MeshcatVisualizerParams(role=Role.kIllustration)
        )

    builder.ExportInput(plant.get_desired_state_input_port(robot.instance), "robot.desired_state")
    builder.ExportInput(suction.GetInputPort("command"), "suction.command")
    builder.ExportInput(suction.GetInputPort("other_forces"), "object.applied_spatial_force")
    builder.ExportOutput(plant.get_state_output_port(robot.instance), "robot.state_estimated")
    builder.ExportOutput(suction.GetOutputPort("vacuum"), "suction.vacuum")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    # Ground truth for the evaluation harness (the disturbance's movable base), never the pipeline.
    builder.ExportOutput(plant.get_body_spatial_velocities_output_port(), "body_spatial_velocities")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    diagram = builder.Build()
    diagram.set_name("station")

    part_labels = {
        part: tuple(int(plant.GetBodyByName(link, obj_instance).index()) for link in links)
        for part, links in obj.parts.items()
    }
    return Station(
        diagram=diagram,
        robot_spec=robot.spec,
        calibrations=calibrations,
        part_labels=part_labels,
        ground_truth=GroundTruth(plant=plant, object=obj, object_instance=obj_instance),
        plant=plant,
        scene_graph=scene_graph,
        robot=robot,
        suction=suction,
        grasp_labels=(int(part_body.index()),),
    )


def add_occluder(plant: MultibodyPlant, parser: Parser, occluder) -> None:
    """Weld the occluder panel (scenes/occluder.py) into the world, if there is one."""
    if occluder is None:
        return
    from relafford_drake.scenes.occluder import occluder_sdf

    (instance,) = parser.AddModelsFromString(occluder_sdf(occluder), "sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("occluder", instance), occluder.X_WB)


def add_cameras(
    builder: DiagramBuilder,
    plant: MultibodyPlant,
    scene_graph: SceneGraph,
    scenario: Scenario,
    robot: RobotHandles,
) -> dict[str, CameraCalibration]:
    """The scenario's renderer and RGB-D cameras (with the depth sensor model when enabled),
    their images exported as ``{camera}.{port}``; returns what the robot's software believes
    about each camera (its calibration, perturbed by the scenario's calibration error)."""
    _add_renderer(scene_graph, scenario.renderer)
    calibrations = {}
    for index, (name, mount) in enumerate(sorted(scenario.cameras.items())):
        parent = "world" if mount.parent == "world" else hand_frame_name(robot.spec)
        config, calib = camera_config(name, mount, scenario.renderer, parent)
        sensor = _add_camera_sensor(builder, plant, scene_graph, config)
        ports = {port: sensor.GetOutputPort(port) for port in CAMERA_PORTS}
        if scenario.depth_noise.enabled:
            # The real sensor's noise and dropouts, between the renderer and the robot.
            model = builder.AddNamedSystem(
                f"depth_sensor_model_{name}",
                DepthSensorModel(
                    scenario.depth_noise, scenario.random_seed, index, calib.width, calib.height
                ),
            )
            builder.Connect(ports["depth_image_32f"], model.GetInputPort("depth_image_32f"))
            builder.Connect(ports["color_image"], model.GetInputPort("color_image"))
            ports["depth_image_32f"] = model.GetOutputPort("depth_image_32f")
        for port, output in ports.items():
            builder.ExportOutput(output, f"{name}.{port}")
        # What the robot's software believes about the camera: the true mount, or one off by
        # the scenario's calibration error (seeded per camera).
        rng = np.random.default_rng([scenario.random_seed, index, 0xCA1B])
        calibrations[name] = perturb_calibration(calib, scenario.calibration_error, rng)
    return calibrations


def _add_camera_sensor(builder, plant, scene_graph, config):
    """The camera's ``RgbdSensor``, as ``ApplyCameraConfig`` builds it, without the LCM image
    publisher it adds beside it. That publisher renders the camera's colour, depth and label
    images at its frame rate whether or not anything reads them (both cameras, all episode
    long: about a third of a microwave episode's CPU time, 28.4 → 18.5 s without it);
    nothing in the simulated station reads LCM, and the hardware-station driver
    (``scenes/hardware_station.py``) adds its own publishers. Without it, an image is
    rendered only when a consumer evaluates its port."""
    before = {system.get_name() for system in builder.GetSystems()}
    ApplyCameraConfig(config=config, builder=builder, plant=plant, scene_graph=scene_graph)
    sensor = builder.GetSubsystemByName(f"rgbd_sensor_{config.name}")
    keep = before | {sensor.get_name()}
    for system in builder.GetSystems():
        if system.get_name() not in keep:
            builder.RemoveSystem(system)
    return sensor


# Fractions of the explicit-integration stability bounds (damping d < 2 m / h, stiffness
# k < 4 m / h^2 for an undamped one) that the cup's bellows may use on a part of effective mass m.
SUCTION_DAMPING_FRACTION = 0.25
SUCTION_STIFFNESS_FRACTION = 0.125


def perception_view(scenario: Scenario):
    """The calibration of the camera perception reads, when it is fixed in the world (where
    distractors are put in its view); None for a hand-mounted one."""
    mount = scenario.cameras.get(scenario.perception.camera)
    if mount is None or mount.parent != "world":
        return None
    return camera_config(scenario.perception.camera, mount, scenario.renderer)[1]


def sealable_bodies(plant: MultibodyPlant, scene_graph: SceneGraph, config, exclude=()) -> list:
    """Every body of ``plant`` with collision hulls, less those of the model instances in
    ``exclude`` (the robot's), as :class:`SealableBody`: its facets, a bounding sphere and the
    bellows' gains that stay stable on it (``stable_suction_config``, at the most mobile of
    its hull's corners). What a real cup seals on is whatever its lip meets."""
    inspector = scene_graph.model_inspector()
    context = plant.CreateDefaultContext()
    skip = set(exclude)
    out = []
    for i in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(i))
        if body.model_instance() in skip or i == 0:
            continue
        faces, corners = hull_faces(inspector, plant, body, with_vertices=True)
        if not faces:
            continue
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        centre = 0.5 * (lo + hi)
        points = [centre] + [
            np.array([x, y, z])
            for x in (lo[0], hi[0])
            for y in (lo[1], hi[1])
            for z in (lo[2], hi[2])
        ]
        params = stable_suction_config(
            config, plant, body.model_instance(), body, points, context=context
        )
        out.append(
            SealableBody(
                body=i,
                faces=tuple(faces),
                centre=centre,
                radius=float(0.5 * np.linalg.norm(hi - lo)),
                params=params,
            )
        )
    return out


def part_effective_inertia(
    plant: MultibodyPlant, instance, body, X_BG: RigidTransform, context=None
) -> tuple[float, float]:
    """The least translational mass (kg) and rotational inertia (kg·m²) of ``instance``'s
    articulated bodies felt at the point G of ``body`` (its operational-space inertia,
    (J M⁻¹ Jᵀ)⁻¹, over the instance's own velocities), at ``context`` (default: the plant's
    default state, i.e. the station's start). ``inf`` where the instance cannot move that way."""
    context = context or plant.CreateDefaultContext()
    J = plant.CalcJacobianSpatialVelocity(
        context,
        JacobianWrtVariable.kV,
        body.body_frame(),
        X_BG.translation(),
        plant.world_frame(),
        plant.world_frame(),
    )
    idx = []
    for j in plant.GetJointIndices(instance):
        joint = plant.get_joint(j)
        idx += range(joint.velocity_start(), joint.velocity_start() + joint.num_velocities())
    if not idx:
        return float("inf"), float("inf")
    M = plant.CalcMassMatrix(context)[np.ix_(idx, idx)]
    J = J[:, idx]
    W = J @ np.linalg.solve(M, J.T)  # the inverse operational-space inertia (6×6: ω, v)

    def least(block):
        top = float(np.max(np.linalg.eigvalsh(0.5 * (block + block.T))))
        return float("inf") if top <= 1e-12 else 1.0 / top

    return least(W[3:, 3:]), least(W[:3, :3])


def stable_suction_config(config, plant, instance, body, points_B, context=None):
    """``config`` with the bellows' gains capped so that the explicit spring-damper stays
    stable on ``body``, wherever on it (``points_B``, in its frame) the cup seals. The cup's
    wrench is an externally applied force, evaluated from the state at the start of each plant
    step (explicit), so a body whose effective mass m (or inertia I) at the seal is below
    ~d·h/2 (d_rot·h/2) makes the seal's force grow step after step until it tears the seal: a
    faucet lever or a box lid of a few tens of grams (PartNet objects) against
    d = 150 N·s/m at h = 2 ms. Heavier bodies, and those welded to the world, keep the
    configured gains."""
    import dataclasses

    h = plant.time_step()
    if h <= 0.0:
        return config
    m = inertia = float("inf")
    for p in points_B:
        mi, ii = part_effective_inertia(plant, instance, body, RigidTransform(p), context)
        m, inertia = min(m, mi), min(inertia, ii)
    return dataclasses.replace(
        config,
        k=min(config.k, SUCTION_STIFFNESS_FRACTION * 4.0 * m / h**2),
        d=min(config.d, SUCTION_DAMPING_FRACTION * 2.0 * m / h),
        k_rot=min(config.k_rot, SUCTION_STIFFNESS_FRACTION * 4.0 * inertia / h**2),
        d_rot=min(config.d_rot, SUCTION_DAMPING_FRACTION * 2.0 * inertia / h),
    )


def hull_faces(inspector, plant: MultibodyPlant, body, with_vertices: bool = False):
    """Per convex hull of ``body``'s collision geometries (meshes, convex meshes and boxes;
    other shapes are skipped), in the body frame: its facets' outward unit normals N and
    offsets d (N·p + d ≤ 0 inside): where the suction cup can seal. With ``with_vertices``,
    also the hulls' vertices stacked (k, 3) in the body frame."""
    from pydrake.geometry import Box
    from scipy.spatial import ConvexHull, QhullError

    out, vertices = [], [np.zeros((0, 3))]
    for gid in plant.GetCollisionGeometriesForBody(body):
        shape = inspector.GetShape(gid)
        if isinstance(shape, Box):
            h = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
            verts = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
        elif hasattr(shape, "GetConvexHull"):
            hull = shape.GetConvexHull()
            verts = np.array([hull.vertex(i) for i in range(hull.num_vertices())])
        else:
            continue
        verts = inspector.GetPoseInFrame(gid).multiply(verts.T).T
        try:
            hull = ConvexHull(verts)
        except QhullError:  # a flat or degenerate mesh: no face to press on
            continue
        out.append((hull.equations[:, :3].copy(), hull.equations[:, 3].copy()))
        vertices.append(verts)
    return (out, np.vstack(vertices)) if with_vertices else out


def hand_frame_name(spec: RobotSpec) -> str:
    """The scoped name of the frame a hand camera mounts on."""
    return f"{spec.name}::{spec.hand_link}"


def _add_counter(plant: MultibodyPlant, parser: Parser, obj: GeneratedObject) -> None:
    """A block on the table under an object that stands above it (a kitchen counter); its top
    is the object's base plane, so under a tilted object it is a wedge reaching into the
    table."""
    height = float(obj.X_WO.translation()[2])
    if height < 0.005:
        return
    length, width = obj.footprint
    margin_x, margin_y = counter_margins(obj.X_WO)
    length, width = length + 2 * margin_x, width + 2 * margin_y
    tilt = float(np.arccos(np.clip(obj.X_WO.rotation().matrix()[2, 2], -1.0, 1.0)))
    depth = height + 0.5 * (length + width) * np.sin(tilt)
    size = (length, width, depth)
    top = Shape("top", "box", size, rgba=(0.82, 0.8, 0.76, 1.0), mu=0.8)
    (instance,) = parser.AddModelsFromString(
        model_text("counter", [Link("counter", 30.0, size, shapes=[top])], []), "sdf"
    )
    X_WC = obj.X_WO @ RigidTransform([0.0, 0.0, -depth / 2])
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("counter", instance), X_WC)


def _add_renderer(scene_graph: SceneGraph, renderer: str) -> None:
    if renderer == "vtk":
        from pydrake.geometry import MakeRenderEngineVtk

        scene_graph.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams()))
    elif renderer == "gl":
        from pydrake.geometry import MakeRenderEngineGl, RenderEngineGlParams

        scene_graph.AddRenderer("gl", MakeRenderEngineGl(RenderEngineGlParams()))
    else:
        raise ModelLoadError(f"unknown renderer {renderer!r}; use 'vtk' or 'gl'")
