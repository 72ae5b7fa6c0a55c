"""Robot arms for the station and for the controller's own model.

The Franka Panda comes from the ``pybullet`` wheel (``pybullet_data/franka_panda``, Apache-2.0);
its URDF declares no transmissions, so Drake creates no actuators and we add one per joint with
the Panda's effort limits. A suction tool (a rod, and a cup whose disc collides) is welded to
the hand; its tip frame is the end-effector frame E of the controller.

The Realman RM75-B is the project's own model (``scenes/rm75.py``, ``models/rm75/rm75.urdf``),
written from its DH table; the suction cup sits on its flange. Any other arm comes from a file:
``robot_spec("path/to/arm.urdf#tool_frame")`` reads its joints, limits and efforts, and the cup
mounts on the named frame.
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
from relafford_drake.scenes import rm75
from relafford_drake.scenes.sdf import Link, Shape, model_text

# Distance from the hand frame to the suction cup's tip along the hand's z axis (m). The closed
# fingertips end ≈ 0.112 m out, so the tip clears them.
SUCTION_TIP_Z = 0.13
# Distance from the Panda's hand frame to the centre of its finger pads (m): Franka's own TCP
# (0.1034); the pads span ≈ 0.092–0.112 of the hand's z.
FINGER_TCP_Z = 0.1034
# The end effectors a scenario may pick (``Scenario.end_effector``).
END_EFFECTORS = ("suction", "fingers")


@dataclass(frozen=True)
class RobotSpec:
    """How to load one arm and drive it."""

    # The model instance name the file declares (the wrist camera mounts on "{name}::{hand}").
    name: str
    # Model URL inside a registered package, or a path to a URDF/SDF file.
    url: str
    base_link: str
    # The frame the suction cup mounts on (hand, flange or tool frame).
    hand_link: str
    arm_joints: tuple[str, ...]
    # Gripper finger joints, actuated but held still by the controller; () for none.
    finger_joints: tuple[str, ...]
    # Per actuated joint (arm, then fingers): effort limit, PD gains, home, speed limit.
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
    q_home=(0.0, -1.0, 0.0, -2.6, 0.0, 1.6, 0.785, 0.04, 0.04),
    velocity_limits=(2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61, 0.2, 0.2),
)

# Cup tip at (0.38, 0, 0.40) m, pointing forward and 17° down; the arm in its x–z plane.
RM75_HOME = (0.0, -0.3698, 0.0, 1.944, 0.0, 0.287, 0.0)

RM75 = RobotSpec(
    name="rm75",
    url=rm75.URL,
    base_link="rm75_base_link",
    hand_link="rm75_link7",
    arm_joints=tuple(f"rm75_joint{i}" for i in range(1, 8)),
    finger_joints=(),
    efforts=rm75.EFFORTS,
    kp=(400.0, 400.0, 250.0, 250.0, 80.0, 80.0, 40.0),
    kd=(40.0, 40.0, 30.0, 30.0, 12.0, 12.0, 6.0),
    q_home=RM75_HOME,
    velocity_limits=(rm75.VELOCITY,) * 7,
)

_ROBOTS = {"panda": PANDA, "rm75": RM75}


def robot_spec(name: str) -> RobotSpec:
    """A known robot by name, or ``"path/to/arm.urdf#hand_frame"`` for a user's arm."""
    if "#" in name or name.endswith((".urdf", ".sdf")):
        path, _, frame = name.partition("#")
        return robot_spec_from_file(path, frame)
    key = name.strip().lower()
    if key not in _ROBOTS:
        raise UnknownObjectError(
            f"unknown robot {name!r}; known: {', '.join(sorted(_ROBOTS))}, "
            "or PATH.urdf#HAND_FRAME for your own arm"
        )
    return _ROBOTS[key]


def robot_spec_from_file(path: str, hand_frame: str, q_home=None) -> RobotSpec:
    """A RobotSpec for any fixed-base arm in a URDF/SDF file, the cup on ``hand_frame``.

    Every revolute/prismatic joint is an arm joint (in the file's joint order); effort and
    speed limits come from the file (50 N·m and 2 rad/s where it gives none); PD gains scale
    with the effort limit; home is the middle of each joint's range unless given.
    """
    file = Path(path).expanduser()
    if not file.exists():
        raise UnknownObjectError(f"robot model {str(file)!r} does not exist")
    plant = MultibodyPlant(0.0)
    try:
        (instance,) = Parser(plant).AddModels(str(file))
    except Exception as e:
        raise ModelLoadError(f"cannot parse the robot model {str(file)!r}: {e}") from e
    if not hand_frame or not plant.HasFrameNamed(hand_frame, instance):
        frames = sorted(
            plant.get_frame(i).name()
            for i in plant.GetFrameIndices(instance)
            if plant.get_frame(i).name()
        )
        raise UnknownObjectError(
            f"give the end-effector frame as PATH#FRAME; {str(file)!r} has: {', '.join(frames)}"
        )
    joints = [
        plant.get_joint(j)
        for j in plant.GetJointIndices(instance)
        if plant.get_joint(j).num_positions() == 1
        and plant.get_joint(j).type_name() in ("revolute", "prismatic")
    ]
    if not joints:
        raise ModelLoadError(f"{str(file)!r} has no revolute or prismatic joints")
    file_efforts = effort_limits_in_file(file)
    efforts, speeds, home = [], [], []
    for j in joints:
        effort = file_efforts.get(j.name(), 0.0)
        efforts.append(effort if effort > 0 else 50.0)
        speed = float(j.velocity_upper_limits()[0])
        speeds.append(speed if np.isfinite(speed) and speed > 0 else 2.0)
        lo, hi = j.position_lower_limits()[0], j.position_upper_limits()[0]
        home.append(0.0 if not (np.isfinite(lo) and np.isfinite(hi)) else (lo + hi) / 2.0)
    base = plant.get_body(plant.GetBodyIndices(instance)[0]).name()
    kp = tuple(float(np.clip(8.0 * e, 20.0, 600.0)) for e in efforts)
    return RobotSpec(
        name=plant.GetModelInstanceName(instance),
        url=str(file.resolve()),
        base_link=base,
        hand_link=hand_frame,
        arm_joints=tuple(j.name() for j in joints),
        finger_joints=(),
        efforts=tuple(efforts),
        kp=kp,
        kd=tuple(2.0 * np.sqrt(k) for k in kp),
        q_home=tuple(float(x) for x in (home if q_home is None else q_home)),
        velocity_limits=tuple(speeds),
    )


def effort_limits_in_file(path: Path) -> dict[str, float]:
    """Joint name → effort limit as written in a URDF (``<limit effort>``) or SDF
    (``<limit><effort>``) file; Drake keeps effort limits only on actuators, which a URDF
    without transmissions does not get."""
    import xml.etree.ElementTree as ET

    out = {}
    for joint in ET.parse(path).getroot().iter("joint"):
        limit = joint.find("limit")
        if limit is None:
            limit = joint.find("axis/limit")
        if limit is None:
            continue
        text = limit.get("effort") or limit.findtext("effort")
        if text is not None and joint.get("name"):
            out[joint.get("name")] = float(text)
    return out


def register_robot_packages(parser: Parser, spec: RobotSpec | None = None) -> None:
    """Make ``package://relafford_drake`` resolvable and, for a model from the Panda's
    package (or when ``spec`` is None), ``package://franka_panda`` and the Panda URDF's
    ``package://meshes``. Only the Panda needs ``pybullet_data``."""
    pm = parser.package_map()
    if not pm.Contains("relafford_drake"):
        pm.Add("relafford_drake", str(Path(__file__).resolve().parents[1]))
    if spec is not None and not spec.url.startswith("package://franka_panda/"):
        return
    franka = _pybullet_franka_dir()
    if not pm.Contains("franka_panda"):
        pm.Add("franka_panda", str(franka))
    if not pm.Contains("meshes"):
        pm.Add("meshes", str(franka / "meshes"))


def suction_cup_sdf() -> str:
    """A 13 cm suction tool: a rod (visual only) and a cup whose core collides: the lip meets
    a face instead of passing through it (a tip sagging 2 cm below its target went through a
    laptop's screen). The seal itself is SuctionCup's wrench."""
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
    # What collides: the cup's stiff core, 1 cm in radius and 3 mm behind the lip, so that
    # the lip meets a face it is tilted to by up to 30 degrees within SuctionConfig's 5 mm
    # contact distance (a rigid 1.6 cm disc's rim held it 8 mm off at 30 degrees).
    core = Shape(
        "cup_core",
        "cylinder",
        (0.010, 0.009),
        (0, 0, SUCTION_TIP_Z - 0.003 - 0.0045),
        rgba=(0.1, 0.35, 0.8, 1.0),
    )
    return model_text(
        "suction_cup", [Link("cup", 0.05, (0.02, 0.02, 0.1), shapes=[rod, cup, core])], []
    )


@dataclass(frozen=True)
class RobotHandles:
    spec: RobotSpec
    instance: ModelInstanceIndex
    # The suction tool's model instance; None with the parallel-jaw fingers.
    cup_instance: ModelInstanceIndex | None
    end_effector: str = "suction"

    @property
    def instances(self) -> tuple[ModelInstanceIndex, ...]:
        """Every model instance of the robot (the arm, and its suction tool if any)."""
        return (self.instance,) if self.cup_instance is None else (self.instance, self.cup_instance)

    def ee_frame(self, plant: MultibodyPlant):
        """The controller's end-effector frame E: the cup's tip, or the fingers' TCP."""
        if self.cup_instance is None:
            return plant.GetFrameByName("finger_tcp", self.instance)
        return plant.GetFrameByName("suction_tip", self.cup_instance)


def add_robot(
    plant: MultibodyPlant,
    parser: Parser,
    spec: RobotSpec,
    X_WBase: RigidTransform | None = None,
    actuate: bool = True,
    end_effector: str = "suction",
) -> RobotHandles:
    """Add the arm, its end effector and (when ``actuate``) PD-controlled actuators to ``plant``.

    ``end_effector`` is ``"suction"`` (the cup welded to the hand; the articulated tasks) or
    ``"fingers"`` (the arm's own parallel-jaw fingers, E at their pads; the rigid tasks)."""
    if end_effector not in END_EFFECTORS:
        raise UnknownObjectError(
            f"unknown end effector {end_effector!r}; use one of {', '.join(END_EFFECTORS)}"
        )
    if end_effector == "fingers" and not spec.finger_joints:
        raise UnknownObjectError(f"the {spec.name} has no fingers; use end_effector: suction")
    register_robot_packages(parser, spec)
    if "://" in spec.url:
        (instance,) = parser.AddModels(url=spec.url)
    else:
        (instance,) = parser.AddModels(spec.url)
    plant.WeldFrames(
        plant.world_frame(),
        plant.GetFrameByName(spec.base_link, instance),
        X_WBase or RigidTransform(),
    )
    cup = None
    if end_effector == "fingers":
        plant.AddFrame(
            FixedOffsetFrame(
                "finger_tcp",
                plant.GetFrameByName(spec.hand_link, instance),
                RigidTransform([0, 0, FINGER_TCP_Z]),
            )
        )
    else:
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
    return RobotHandles(spec=spec, instance=instance, cup_instance=cup, end_effector=end_effector)


def make_robot_plant(
    spec: RobotSpec, end_effector: str = "suction"
) -> tuple[MultibodyPlant, RobotHandles]:
    """The controller's own model: the arm and its end effector alone, continuous, finalized.

    Used for gravity compensation, forward kinematics, IK and differential IK: what a real
    robot's controller knows about itself.
    """
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    handles = add_robot(plant, parser, spec, actuate=False, end_effector=end_effector)
    plant.Finalize()
    return plant, handles


def home_positions(spec: RobotSpec) -> np.ndarray:
    return np.array(spec.q_home, float)
