"""Robot arms for the station and for the controller's own model.

The Franka Panda comes from the ``pybullet`` wheel (``pybullet_data/franka_panda``, Apache-2.0);
its URDF declares no transmissions, so Drake creates no actuators and we add one per joint with
the Panda's effort limits. A suction cup (a rod with a tip frame, visual only) is welded to the
hand; its tip frame is the end-effector frame E of the controller.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, ModelInstanceIndex, PdControllerGains

from relafford_drake.errors import ModelLoadError, UnknownObjectError
from relafford_drake.scenes.sdf import Link, Shape, model_text

# Distance from the hand frame to the suction cup's tip along the hand's z axis (m). The closed
# fingertips end ≈ 0.112 m out, so the tip clears them.
SUCTION_TIP_Z = 0.13


@dataclass(frozen=True)
class RobotSpec:
    """How to load one arm and drive it."""

    name: str
    # Model URL inside a registered package.
    url: str
    base_link: str
    hand_link: str
    arm_joints: tuple[str, ...]
    finger_joints: tuple[str, ...]
    efforts: tuple[float, ...]
    kp: tuple[float, ...]
    kd: tuple[float, ...]
    q_home: tuple[float, ...]
    # Joint speed limits (rad/s, m/s) for differential IK.
    velocity_limits: tuple[float, ...]

    @property
    def num_actuated(self) -> int:
        return len(self.arm_joints) + len(self.finger_joints)


def _pybullet_franka_dir() -> Path:
    try:
        import pybullet_data
    except ImportError as e:  # pragma: no cover - pybullet is a hard dependency
        raise ModelLoadError("the Panda model needs the 'pybullet' package") from e
    path = Path(pybullet_data.getDataPath()) / "franka_panda"
    if not (path / "panda.urdf").exists():
        raise ModelLoadError(f"pybullet_data has no franka_panda/panda.urdf under {path}")
    return path


PANDA = RobotSpec(
    name="panda",
    url="package://franka_panda/panda.urdf",
    base_link="panda_link0",
    hand_link="panda_hand",
    arm_joints=tuple(f"panda_joint{i}" for i in range(1, 8)),
    finger_joints=("panda_finger_joint1", "panda_finger_joint2"),
    efforts=(87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0, 20.0, 20.0),
    kp=(600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0, 200.0, 200.0),
    kd=(50.0, 50.0, 50.0, 50.0, 30.0, 25.0, 15.0, 5.0, 5.0),
    q_home=(0.0, -0.5, 0.0, -2.3, 0.0, 1.8, 0.785, 0.04, 0.04),
    velocity_limits=(2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61, 0.2, 0.2),
)

_ROBOTS = {"panda": PANDA}


def robot_spec(name: str) -> RobotSpec:
    key = name.strip().lower()
    if key not in _ROBOTS:
        raise UnknownObjectError(f"unknown robot {name!r}; known: {', '.join(sorted(_ROBOTS))}")
    return _ROBOTS[key]


def register_robot_packages(parser: Parser) -> None:
    """Make ``package://franka_panda`` and the URDF's ``package://meshes`` resolvable."""
    franka = _pybullet_franka_dir()
    pm = parser.package_map()
    if not pm.Contains("franka_panda"):
        pm.Add("franka_panda", str(franka))
    if not pm.Contains("meshes"):
        pm.Add("meshes", str(franka / "meshes"))


def suction_cup_sdf() -> str:
    """A 13 cm suction tool: a rod and a cup, visual only (the weld constraint does the holding)."""
    rod = Shape(
        "rod",
        "cylinder",
        (0.008, SUCTION_TIP_Z - 0.01),
        (0, 0, (SUCTION_TIP_Z - 0.01) / 2),
        rgba=(0.3, 0.3, 0.32, 1.0),
        collision=False,
    )
    cup = Shape(
        "cup",
        "cylinder",
        (0.016, 0.012),
        (0, 0, SUCTION_TIP_Z - 0.006),
        rgba=(0.1, 0.35, 0.8, 1.0),
        collision=False,
    )
    return model_text("suction_cup", [Link("cup", 0.05, (0.02, 0.02, 0.1), shapes=[rod, cup])], [])


@dataclass(frozen=True)
class RobotHandles:
    spec: RobotSpec
    instance: ModelInstanceIndex
    cup_instance: ModelInstanceIndex

    def ee_frame(self, plant: MultibodyPlant):
        return plant.GetFrameByName("suction_tip", self.cup_instance)


def add_robot(
    plant: MultibodyPlant,
    parser: Parser,
    spec: RobotSpec,
    X_WBase: RigidTransform | None = None,
    actuate: bool = True,
) -> RobotHandles:
    """Add the arm, its suction cup and (when ``actuate``) PD-controlled actuators to ``plant``."""
    register_robot_packages(parser)
    (instance,) = parser.AddModels(url=spec.url)
    plant.WeldFrames(
        plant.world_frame(),
        plant.GetFrameByName(spec.base_link, instance),
        X_WBase or RigidTransform(),
    )
    (cup,) = parser.AddModelsFromString(suction_cup_sdf(), "sdf")
    cup_body = plant.GetBodyByName("cup", cup)
    plant.WeldFrames(plant.GetFrameByName(spec.hand_link, instance), cup_body.body_frame())
    plant.AddFrame(
        FixedOffsetFrame(
            "suction_tip", cup_body.body_frame(), RigidTransform([0, 0, SUCTION_TIP_Z])
        )
    )
    if actuate:
        for name, effort, kp, kd in zip(
            spec.arm_joints + spec.finger_joints, spec.efforts, spec.kp, spec.kd, strict=True
        ):
            joint = plant.GetJointByName(name, instance)
            actuator = plant.AddJointActuator(f"{name}_actuator", joint, effort)
            actuator.set_controller_gains(PdControllerGains(p=kp, d=kd))
    return RobotHandles(spec=spec, instance=instance, cup_instance=cup)


def make_robot_plant(spec: RobotSpec) -> tuple[MultibodyPlant, RobotHandles]:
    """The controller's own model: the arm and cup alone, continuous, finalized.

    Used for gravity compensation, forward kinematics, IK and differential IK: what a real
    robot's controller knows about itself.
    """
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    handles = add_robot(plant, parser, spec, actuate=False)
    plant.Finalize()
    return plant, handles


def home_positions(spec: RobotSpec) -> np.ndarray:
    return np.array(spec.q_home, float)
