"""Scenario configuration: plain dataclasses read with ``pydrake.common.yaml.yaml_load_typed``.

Named scenarios live in ``scenarios.yaml`` next to this file; ``load_scenario`` picks one and
applies command-line overrides (seed, object, robot, instruction, reasoner). One seed
(``random_seed``) drives every random choice of an episode: object dimensions, placement and
colours, and sensor noise.
"""

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig

from relafford_drake.errors import UnknownObjectError

SCENARIOS_FILE = Path(__file__).with_name("scenarios.yaml")


@dataclass
class CameraMount:
    """A camera looking from ``position`` at ``target`` (world frame, metres)."""

    # Camera centre in the world (or, for a wrist camera, in the parent frame).
    position: list[float] = field(default_factory=lambda: [0.05, -0.7, 1.15])
    # Point the optical axis passes through.
    target: list[float] = field(default_factory=lambda: [0.7, 0.0, 0.5])
    width: int = 640
    height: int = 480
    # Vertical field of view, degrees.
    fov_y_deg: float = 50.0
    # Render rate, Hz (the RgbdSensor is only rendered when a system evaluates it).
    fps: float = 10.0
    # Standard deviation of additive Gaussian depth noise (m); 0 disables it.
    depth_noise_std: float = 0.0


@dataclass
class Disturbance:
    """A push on the anchor part during execution, to exercise tracking and replanning."""

    # Seconds after the execute phase begins.
    delay: float = 1.0
    # Displacement the push aims for (m), applied as a force impulse on the object's root body.
    distance: float = 0.08
    # Push direction in world (normalised); the default pushes sideways.
    direction: list[float] = field(default_factory=lambda: [0.0, 1.0, 0.0])
    # Duration of the push (s).
    duration: float = 0.25


@dataclass
class Scenario:
    """Everything one episode needs; every field has a working default."""

    # Seed of every random choice in the episode.
    random_seed: int = 0
    # The free-form instruction.
    instruction: str = "open the microwave door"
    # Object category (see `relafford objects`), or a PartNet-Mobility folder path.
    object: str = "microwave"
    # How the object starts: "closed", or "open" (its generator's partly-open state), e.g. for
    # "close the door" tasks.
    object_state: str = "closed"
    # Robot: "panda", "rm75", or "PATH.urdf#HAND_FRAME" for another arm.
    robot: str = "panda"
    # Number of random boxes, cylinders and mugs scattered on the table around the object.
    distractors: int = 0
    # Topology reasoner ("rules", "smollm", "openai"); empty picks the default.
    reasoner: str = ""
    # Drake plant settings: discrete SAP plant at 2 ms.
    plant_config: MultibodyPlantConfig = field(
        default_factory=lambda: MultibodyPlantConfig(
            time_step=0.002, discrete_contact_approximation="sap"
        )
    )
    # Render engine: "vtk" (RenderEngineVtk) or "gl" (RenderEngineGl, needs a display).
    renderer: str = "vtk"
    # The static RGB-D camera that perception and tracking use.
    static_camera: CameraMount = field(default_factory=CameraMount)
    # The wrist camera, mounted on the hand, looking along the approach axis.
    wrist_camera: CameraMount = field(
        default_factory=lambda: CameraMount(
            position=[0.07, 0.0, 0.03],
            target=[0.0, 0.0, 0.35],
            width=320,
            height=240,
            fov_y_deg=60.0,
        )
    )
    # Controller period (s): sequencer, differential IK and the joint command.
    control_period: float = 0.01
    # Tracker period (s); 0.1 s is 10 Hz.
    tracker_period: float = 0.1
    # Replan the manifold from live poses (when the anchor moves, or a traversal ends short);
    # false: the "no replanning" ablation, which executes the first plan open loop.
    replanning: bool = True
    # Replan when the anchor has moved this far (m) or turned this much (deg) since the plan.
    replan_translation: float = 0.05
    replan_rotation_deg: float = 10.0
    # Peak joint rate along the manifold: rad/s (revolute) and m/s (prismatic).
    revolute_rate: float = 0.45
    prismatic_rate: float = 0.08
    # Stand-off of the pre-grasp pose along the approach axis (m).
    pregrasp_distance: float = 0.10
    # Give up when the simulated time exceeds this (s).
    max_sim_time: float = 30.0
    # An optional push on the object during execution.
    disturbance: Optional[Disturbance] = None  # noqa: UP045 (yaml_load_typed needs typing)


def load_scenario(
    name: str = "microwave",
    filename: str | Path | None = None,
    *,
    seed: int | None = None,
    object: str | None = None,
    robot: str | None = None,
    instruction: str | None = None,
    reasoner: str | None = None,
    disturbance: float | None = None,
    object_state: str | None = None,
    distractors: int | None = None,
) -> Scenario:
    """The named scenario from ``filename`` (default: the package's scenarios.yaml), overridden."""
    path = Path(filename) if filename else SCENARIOS_FILE
    if not path.exists():
        raise UnknownObjectError(f"scenario file {str(path)!r} does not exist")
    try:
        scenario = yaml_load_typed(
            schema=Scenario, filename=str(path), child_name=name, defaults=Scenario()
        )
    except (RuntimeError, KeyError, ValueError) as e:
        raise UnknownObjectError(f"cannot load scenario {name!r} from {path}: {e}") from e
    overrides = {}
    if seed is not None:
        overrides["random_seed"] = int(seed)
    if object is not None:
        overrides["object"] = object
    if robot is not None:
        overrides["robot"] = robot
    if instruction is not None:
        overrides["instruction"] = instruction
    if reasoner is not None:
        overrides["reasoner"] = reasoner
    if object_state is not None:
        overrides["object_state"] = object_state
    if distractors is not None:
        overrides["distractors"] = int(distractors)
    if disturbance is not None:
        overrides["disturbance"] = Disturbance(distance=float(disturbance))
    return dataclasses.replace(scenario, **overrides)
