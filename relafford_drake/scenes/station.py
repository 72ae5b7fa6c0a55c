"""The simulated station: table, arm with suction cup, an articulated object, two RGB-D cameras.

Built in a fixed order, after ``manipulation.station.MakeHardwareStation``: DiagramBuilder →
MultibodyPlant (discrete, SAP) → Parser with our packages → models → actuators → Finalize →
hardware systems (gravity compensation, the compliant suction cup and the applied-force
concatenator) → cameras → visualization → exported ports named ``{thing}.{port}``.

Exported ports (what the robot's software may use):
  inputs:  ``robot.desired_state``, ``suction.command``, ``object.applied_spatial_force``
  outputs: ``robot.state_estimated``, ``suction.vacuum``,
           ``{static,wrist}_camera.{color_image,depth_image_32f,label_image}``
  ground truth, for evaluation only: ``body_poses``, ``query_object``
"""

from __future__ import annotations

import logging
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
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.sensors import ApplyCameraConfig

from relafford_drake.errors import ModelLoadError
from relafford_drake.scenes.cameras import CameraCalibration, camera_config
from relafford_drake.scenes.distractors import add_distractors
from relafford_drake.scenes.objects import GeneratedObject
from relafford_drake.scenes.objects.base import COUNTER_MARGIN_X, COUNTER_MARGIN_Y
from relafford_drake.scenes.robots import RobotHandles, add_robot, make_robot_plant, robot_spec
from relafford_drake.scenes.scenario import Scenario
from relafford_drake.scenes.sdf import Link, Shape, model_text
from relafford_drake.systems.hardware import (
    GravityCompensation,
    SpatialForceConcatenator,
    SuctionCup,
)

TABLE_SIZE = (1.3, 1.5, 0.05)
TABLE_CENTRE = (0.45, 0.0, -0.025)


def table_sdf() -> str:
    top = Shape("top", "box", TABLE_SIZE, rgba=(0.55, 0.42, 0.3, 1.0), mu=0.8)
    return model_text("table", [Link("table", 20.0, TABLE_SIZE, shapes=[top])], [])


@dataclass
class Station:
    """The built station and the handles an episode needs (ground truth kept apart)."""

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    robot: RobotHandles
    object: GeneratedObject
    object_instance: object
    suction: SuctionCup
    calibrations: dict[str, CameraCalibration]
    # Part name -> render labels: the vocabulary of the simulated segmentation model.
    part_labels: dict[str, tuple[int, ...]]

    def set_default_context(self, root_context) -> None:
        """Robot at home, object as generated (the suction cup starts off)."""
        plant_context = self.plant.GetMyMutableContextFromRoot(root_context)
        self.plant.SetPositions(
            plant_context, self.robot.instance, np.array(self.robot.spec.q_home, float)
        )

    # -- ground truth, for evaluation only ---------------------------------------------------
    def object_joint_position(self, root_context) -> float:
        """The task joint's coordinate, signed so that positive opens (evaluation only)."""
        plant_context = self.plant.GetMyContextFromRoot(root_context)
        joint = self.plant.GetJointByName(self.object.joint.name, self.object_instance)
        return float(joint.GetOnePosition(plant_context)) * self.object.joint.sign

    def object_root_pose(self, root_context) -> RigidTransform:
        """X_WO of the object's root link (evaluation only)."""
        plant_context = self.plant.GetMyContextFromRoot(root_context)
        body = self.plant.GetBodyByName(self.object.root_link, self.object_instance)
        return self.plant.EvalBodyPoseInWorld(plant_context, body)


def make_station(
    scenario: Scenario, obj: GeneratedObject, meshcat: Meshcat | None = None
) -> Station:
    """Build the station diagram for ``scenario`` with object ``obj``."""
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
    add_distractors(plant, parser, scenario.distractors, scenario.random_seed, obj)

    cup_body = plant.GetBodyByName("cup", robot.cup_instance)
    X_CupTip = robot.ee_frame(plant).GetFixedPoseInBodyFrame()
    part_body = plant.GetBodyByName(obj.grasp_link, obj_instance)
    plant.Finalize()

    control_plant, _ = make_robot_plant(robot.spec)
    gravity = builder.AddSystem(GravityCompensation(control_plant))
    gravity.set_name("gravity_compensation")
    builder.Connect(plant.get_state_output_port(robot.instance), gravity.get_input_port())
    builder.Connect(gravity.get_output_port(), plant.get_actuation_input_port(robot.instance))

    suction = builder.AddSystem(
        SuctionCup(
            cup_body.index(), X_CupTip, part_body.index(), obj.X_LG, period=scenario.control_period
        )
    )
    suction.set_name("suction_cup")
    builder.Connect(plant.get_body_poses_output_port(), suction.GetInputPort("body_poses"))
    builder.Connect(
        plant.get_body_spatial_velocities_output_port(),
        suction.GetInputPort("body_spatial_velocities"),
    )
    forces = builder.AddSystem(SpatialForceConcatenator(2))
    forces.set_name("applied_forces")
    builder.Connect(suction.GetOutputPort("spatial_forces"), forces.GetInputPort("forces_0"))
    builder.Connect(forces.get_output_port(), plant.get_applied_spatial_force_input_port())

    _add_renderer(scene_graph, scenario.renderer)
    calibrations = {}
    for name, mount, parent in (
        ("static_camera", scenario.static_camera, "world"),
        ("wrist_camera", scenario.wrist_camera, f"{robot.spec.name}::{robot.spec.hand_link}"),
    ):
        config, calib = camera_config(name, mount, scenario.renderer, parent)
        ApplyCameraConfig(config=config, builder=builder, plant=plant, scene_graph=scene_graph)
        sensor = builder.GetSubsystemByName(f"rgbd_sensor_{name}")
        for port in ("color_image", "depth_image_32f", "label_image"):
            builder.ExportOutput(sensor.GetOutputPort(port), f"{name}.{port}")
        calibrations[name] = calib

    if meshcat is not None:
        MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat, MeshcatVisualizerParams(role=Role.kIllustration)
        )

    builder.ExportInput(plant.get_desired_state_input_port(robot.instance), "robot.desired_state")
    builder.ExportInput(suction.GetInputPort("command"), "suction.command")
    builder.ExportInput(forces.GetInputPort("forces_1"), "object.applied_spatial_force")
    builder.ExportOutput(plant.get_state_output_port(robot.instance), "robot.state_estimated")
    builder.ExportOutput(suction.GetOutputPort("vacuum"), "suction.vacuum")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    diagram = builder.Build()
    diagram.set_name("station")

    part_labels = {
        part: tuple(int(plant.GetBodyByName(link, obj_instance).index()) for link in links)
        for part, links in obj.parts.items()
    }
    return Station(
        diagram=diagram,
        plant=plant,
        scene_graph=scene_graph,
        robot=robot,
        object=obj,
        object_instance=obj_instance,
        suction=suction,
        calibrations=calibrations,
        part_labels=part_labels,
    )


def _add_counter(plant: MultibodyPlant, parser: Parser, obj: GeneratedObject) -> None:
    """A block on the table under an object that stands above it (a kitchen counter)."""
    height = float(obj.X_WO.translation()[2])
    if height < 0.005:
        return
    length, width = obj.footprint
    size = (length + 2 * COUNTER_MARGIN_X, width + 2 * COUNTER_MARGIN_Y, height)
    top = Shape("top", "box", size, rgba=(0.82, 0.8, 0.76, 1.0), mu=0.8)
    (instance,) = parser.AddModelsFromString(
        model_text("counter", [Link("counter", 30.0, size, shapes=[top])], []), "sdf"
    )
    X_WC = RigidTransform(obj.X_WO.rotation(), obj.X_WO.translation() - [0, 0, height / 2])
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


def quiet_drake_parser_warnings() -> None:
    """The Panda URDF triggers harmless warnings (massless dummy links, safety_controller)."""
    logging.getLogger("drake").setLevel(logging.ERROR)
