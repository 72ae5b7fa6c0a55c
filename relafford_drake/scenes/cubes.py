"""The rigid tasks' scenes: ManiSkill3's PickCube, StackCube and PushCube, in Drake.

Each task is sampled from the scenario's seed as ManiSkill3 defines it (docs/architecture.md,
Rigid tasks), around ``CubeTaskConfig.workspace_centre`` on our table (the arm's base is at
the world origin, the table top at z = 0):

- ``pick_cube``: a 4 cm cube in ±0.1 m with a random yaw; a goal point with xy in ±0.1 m and
  z = the cube's half-size + U(0, 0.3) m, drawn as a small sphere the camera sees.
- ``stack_cube``: a red and a green cube in ±0.1 m, random yaws, apart enough not to overlap.
- ``push_cube``: a cube in ±0.1 m, square to the table's axes (as in ManiSkill3), and a goal
  disc of radius 0.1 m, 0.2 m ahead of it along +x.

The station (:func:`make_cube_station`) is the articulated station's table, arm and cameras,
with the arm's parallel-jaw fingers as the end effector and the cubes as free bodies. The
goal marker is visual only (no collision), so it shows in the images, not in contact.
``CubeGroundTruth`` holds what the simulator knows, for evaluation only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from relafford_drake.config import CubeTaskConfig
from relafford_drake.errors import ScenarioError
from relafford_drake.knowledge.rigid_tasks import RIGID_TASKS
from relafford_drake.scenes.distractors import add_distractors
from relafford_drake.scenes.hardware import GravityCompensation
from relafford_drake.scenes.render_meshes import lighten_perception_meshes
from relafford_drake.scenes.robots import add_robot, home_positions, make_robot_plant, robot_spec
from relafford_drake.scenes.sdf import Link, Shape, model_text

# The rigid tasks, by the name ``Scenario.task`` and ``relafford run --task`` use (the
# knowledge base's object-level relations name them).
TASKS = RIGID_TASKS

# ManiSkill3's constants: spawn square half-width, PickCube's highest goal above the cube's
# resting centre, PushCube's goal's distance ahead of the cube (its radius, and the marker's,
# are CubeTaskConfig's: perception registers them).
SPAWN_HALF_WIDTH = 0.1
MAX_GOAL_HEIGHT = 0.3
PUSH_GOAL_AHEAD = 0.2

RED = (0.85, 0.12, 0.1, 1.0)
GREEN = (0.1, 0.7, 0.2, 1.0)
# Part names the segmenter is prompted with (the topology's primary and anchor).
CUBE_PARTS = {"red_cube": "red cube", "green_cube": "green cube", "goal": "goal"}


@dataclass(frozen=True)
class CubeTask:
    """One sampled task: the cubes' start poses (x, y, yaw) and the goal.

    ``goal`` is PickCube's goal point (the cube's centre there) or PushCube's disc centre on
    the table; None for StackCube (its goal is the other cube).
    """

    task: str
    half_size: float
    cubes: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    goal: tuple[float, float, float] | None = None
    goal_radius: float = 0.1

    def X_WCube(self, name: str) -> RigidTransform:
        x, y, yaw = self.cubes[name]
        return RigidTransform(RollPitchYaw(0.0, 0.0, yaw), [x, y, self.half_size])


def sample_cube_task(task: str, seed: int, config: CubeTaskConfig | None = None) -> CubeTask:
    """The task ``task`` for ``seed``, sampled as ManiSkill3 does (see the module docstring)."""
    config = config or CubeTaskConfig()
    if task not in TASKS:
        raise ScenarioError(f"unknown task {task!r}; use one of {', '.join(TASKS)}")
    rng = np.random.default_rng([int(seed), 0xC0BE])
    cx, cy = config.workspace_centre
    h = config.cube_half_size

    def spot():
        return cx + rng.uniform(-1, 1) * SPAWN_HALF_WIDTH, cy + rng.uniform(
            -1, 1
        ) * SPAWN_HALF_WIDTH

    if task == "pick_cube":
        x, y = spot()
        yaw = rng.uniform(0.0, 2 * math.pi)
        gx, gy = spot()
        gz = h + rng.uniform(0.0, MAX_GOAL_HEIGHT)
        return CubeTask(task, h, {"red_cube": (x, y, yaw)}, goal=(gx, gy, gz))
    if task == "stack_cube":
        # Apart by at least two half-diagonals and a margin, so that the cubes never overlap.
        min_distance = 2.0 * math.sqrt(2.0) * h + 0.01
        x, y = spot()
        while True:
            gx, gy = spot()
            if math.hypot(gx - x, gy - y) >= min_distance:
                break
        yaws = rng.uniform(0.0, 2 * math.pi, 2)
        return CubeTask(task, h, {"red_cube": (x, y, yaws[0]), "green_cube": (gx, gy, yaws[1])})
    x, y = spot()
    return CubeTask(
        task,
        h,
        {"red_cube": (x, y, 0.0)},
        goal=(x + PUSH_GOAL_AHEAD, y, 0.0),
        goal_radius=config.goal_disc_radius,
    )


# Contact: hydroelastic, not point contact. Drake's point contact between two boxes reports
# one deepest point, and SAP then rests a 4 cm cube ≈ 4 mm inside the table (and a stacked
# cube 12 mm inside the one below), whatever the stiffness; a box on a half-space or a sphere
# rests within 0.1 mm. With compliant hydroelastic cubes on a rigid hydroelastic table they
# rest within 0.1 mm and stack 0.04 m apart. The finger pads are made compliant too
# (``_compliant_fingers``), so that the grip is a pressure patch, not one point.
CUBE_HYDROELASTIC_MODULUS = 1.0e7
FINGER_HYDROELASTIC_MODULUS = 1.0e7


def _cube_sdf(name: str, config: CubeTaskConfig, rgba) -> str:
    size = (2 * config.cube_half_size,) * 3
    shape = Shape(
        "box",
        "box",
        size,
        rgba=rgba,
        mu=config.mu,
        hydroelastic="compliant",
        hydroelastic_modulus=CUBE_HYDROELASTIC_MODULUS,
    )
    return model_text(name, [Link(name, config.cube_mass, size, shapes=[shape])], [])


def _compliant_fingers(plant: MultibodyPlant, scene_graph, robot, mu: float) -> None:
    """Give the finger links' collision geometry compliant hydroelastic properties and the
    cubes' friction (the pybullet URDF declares neither)."""
    from pydrake.geometry import (
        AddCompliantHydroelasticProperties,
        AddContactMaterial,
        ProximityProperties,
        RoleAssign,
    )
    from pydrake.multibody.plant import CoulombFriction

    for name in ("panda_leftfinger", "panda_rightfinger"):
        body = plant.GetBodyByName(name, robot.instance)
        for gid in plant.GetCollisionGeometriesForBody(body):
            props = ProximityProperties()
            AddContactMaterial(props, 10.0, None, CoulombFriction(mu, mu))
            AddCompliantHydroelasticProperties(0.01, FINGER_HYDROELASTIC_MODULUS, props)
            scene_graph.AssignRole(plant.get_source_id(), gid, props, RoleAssign.kReplace)


def _goal_sdf(task: CubeTask, config: CubeTaskConfig) -> str:
    if task.task == "push_cube":
        # A thin disc on the table, red-and-white as ManiSkill3 draws it (one colour here).
        shapes = [
            Shape(
                "disc",
                "cylinder",
                (task.goal_radius, 0.002),
                (0.0, 0.0, 0.001),
                rgba=(0.95, 0.95, 0.98, 1.0),
                collision=False,
            )
        ]
    else:
        shapes = [
            Shape(
                "marker",
                "sphere",
                (config.goal_marker_radius,),
                rgba=(0.15, 0.35, 0.95, 1.0),
                collision=False,
            )
        ]
    return model_text("goal", [Link("goal", 0.01, (0.01, 0.01, 0.01), shapes=shapes)], [])


@dataclass(frozen=True)
class Workspace:
    """The cubes' spawn square (with the fingers' margin) as the keep-out a distractor must
    stay clear of (``scenes/distractors.py`` reads ``X_WO`` and ``footprint``; the area in
    front of it, +x, holds PushCube's goal)."""

    X_WO: RigidTransform
    footprint: tuple[float, float]


def workspace(config: CubeTaskConfig) -> Workspace:
    side = 2.0 * (SPAWN_HALF_WIDTH + 3.0 * config.cube_half_size)
    cx, cy = config.workspace_centre
    return Workspace(RigidTransform([cx, cy, 0.0]), (side, side))


@dataclass
class CubeGroundTruth:
    """What the simulator knows about the cubes: for evaluation only, never the pipeline."""

    plant: MultibodyPlant
    task: CubeTask
    bodies: dict  # cube name -> Body

    def pose(self, root_context, name: str) -> RigidTransform:
        plant_context = self.plant.GetMyContextFromRoot(root_context)
        return self.plant.EvalBodyPoseInWorld(plant_context, self.bodies[name])

    def velocity(self, root_context, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(angular, translational) velocity of cube ``name`` in the world."""
        plant_context = self.plant.GetMyContextFromRoot(root_context)
        V = self.plant.EvalBodySpatialVelocityInWorld(plant_context, self.bodies[name])
        return V.rotational().copy(), V.translational().copy()


def make_cube_station(scenario, meshcat: Meshcat | None = None, occluder=None):
    """The simulated station for the rigid task ``scenario.task``: table, arm with its fingers,
    the task's cubes and goal marker, and the scenario's cameras. Exports the articulated
    station's ports but the suction ones (``robot.desired_state`` drives the fingers too)."""
    from relafford_drake.scenes.station import (
        TABLE_CENTRE,
        Station,
        add_cameras,
        add_occluder,
        perception_view,
        table_sdf,
    )

    config: CubeTaskConfig = scenario.cube_task
    task = sample_cube_task(scenario.task, scenario.random_seed, config)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    plant.set_name("plant")
    parser = Parser(plant)
    parser.AddModelsFromString(table_sdf(hydroelastic="rigid"), "sdf")
    plant.WeldFrames(
        plant.world_frame(), plant.GetFrameByName("table"), RigidTransform(np.array(TABLE_CENTRE))
    )
    spec = robot_spec(scenario.robot)
    robot = add_robot(plant, parser, spec, end_effector="fingers")
    lighten_perception_meshes(
        plant, scene_graph, robot.instances, scenario.robot_camera_mesh_fraction
    )
    _compliant_fingers(plant, scene_graph, robot, config.mu)
    bodies = {}
    for name in task.cubes:
        rgba = GREEN if name == "green_cube" else RED
        (instance,) = parser.AddModelsFromString(_cube_sdf(name, config, rgba), "sdf")
        body = plant.GetBodyByName(name, instance)
        plant.SetDefaultFloatingBaseBodyPose(body, task.X_WCube(name))
        bodies[name] = body
    if task.goal is not None:
        (goal,) = parser.AddModelsFromString(_goal_sdf(task, config), "sdf")
        plant.WeldFrames(
            plant.world_frame(), plant.GetFrameByName("goal", goal), RigidTransform(task.goal)
        )
        bodies_goal = plant.GetBodyByName("goal", goal)
    else:
        bodies_goal = None
    add_occluder(plant, parser, occluder)
    add_distractors(
        plant,
        parser,
        scenario.distractors,
        scenario.random_seed,
        workspace(config),
        perception_view(scenario),
    )
    plant.Finalize()
    plant.SetDefaultPositions(robot.instance, home_positions(spec))

    control_plant, _ = make_robot_plant(spec, end_effector="fingers")
    gravity = builder.AddNamedSystem("gravity_compensation", GravityCompensation(control_plant))
    builder.Connect(plant.get_state_output_port(robot.instance), gravity.get_input_port())
    builder.Connect(gravity.get_output_port(), plant.get_actuation_input_port(robot.instance))
    calibrations = add_cameras(builder, plant, scene_graph, scenario, robot)
    if meshcat is not None:
        MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat, MeshcatVisualizerParams(role=Role.kIllustration)
        )
    builder.ExportInput(plant.get_desired_state_input_port(robot.instance), "robot.desired_state")
    builder.ExportOutput(plant.get_state_output_port(robot.instance), "robot.state_estimated")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    builder.ExportOutput(plant.get_body_spatial_velocities_output_port(), "body_spatial_velocities")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    diagram = builder.Build()
    diagram.set_name("station")
    part_labels = {CUBE_PARTS[name]: (int(body.index()),) for name, body in bodies.items()}
    if bodies_goal is not None:
        part_labels["goal"] = (int(bodies_goal.index()),)
    return Station(
        diagram=diagram,
        robot_spec=spec,
        calibrations=calibrations,
        part_labels=part_labels,
        plant=plant,
        scene_graph=scene_graph,
        robot=robot,
        cubes=CubeGroundTruth(plant=plant, task=task, bodies=bodies),
    )
