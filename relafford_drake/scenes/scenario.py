"""Scenario configuration: plain dataclasses read with ``pydrake.common.yaml.yaml_load_typed``.

The scenario is the only place an episode's settings live. Named scenarios are in
``scenarios.yaml`` next to this file; :func:`load_scenario` picks one and lays YAML overrides
on top (``--scenario_text '{...}'`` on the command line, as Drake's ``hardware_sim`` does), and
:func:`dump_scenario` prints the resolved scenario as YAML that loads back to the same episode.
One seed (``random_seed``) drives every random choice: object dimensions, placement and
colours, distractors and sensor noise.
"""

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

from relafford_drake.config import (
    SEGMENTERS,
    ComplianceConfig,
    CubeTaskConfig,
    DifferentialIKConfig,
    PerceptionConfig,
    ReplannerConfig,
    SequencerConfig,
    TrackerConfig,
    TrajectoryConfig,
)
from relafford_drake.errors import ScenarioError, UnknownObjectError
from relafford_drake.scenes.depth_sensor import CalibrationError, DepthNoise

__all__ = [
    "CalibrationError",
    "CameraMount",
    "DepthNoise",
    "DifferentialIKConfig",
    "Disturbance",
    "HardwareConfig",
    "PerceptionConfig",
    "ReplannerConfig",
    "Scenario",
    "SequencerConfig",
    "SuctionConfig",
    "TrackerConfig",
    "TrajectoryConfig",
    "dump_scenario",
    "load_scenario",
    "validate_scenario",
]

SCENARIOS_FILE = Path(__file__).with_name("scenarios.yaml")

# The camera the pipeline perceives and tracks with, and the one on the hand.
STATIC_CAMERA = "static_camera"
WRIST_CAMERA = "wrist_camera"


# The steepest tilt the scenario may ask for (the support-plane fit finds planes to 15°).
MAX_OBJECT_TILT_DEG = 10.0


@dataclass
class CameraMount:
    """An RGB-D camera looking from ``position`` at ``target``."""

    # "world" for a fixed camera, "hand" for one mounted on the robot's hand.
    parent: str = "world"
    # Camera centre in the parent frame (m).
    position: list[float] = field(default_factory=lambda: [0.05, -0.7, 1.15])
    # Point the optical axis passes through, in the parent frame (m).
    target: list[float] = field(default_factory=lambda: [0.7, 0.0, 0.5])
    width: int = 640
    height: int = 480
    # Vertical field of view, degrees.
    fov_y_deg: float = 50.0
    # Render rate, Hz (the RgbdSensor is only rendered when a system evaluates it).
    fps: float = 10.0


def _default_cameras() -> dict[str, CameraMount]:
    return {
        STATIC_CAMERA: CameraMount(),
        WRIST_CAMERA: CameraMount(
            parent="hand",
            position=[0.07, 0.0, 0.03],
            target=[0.0, 0.0, 0.35],
            width=320,
            height=240,
            fov_y_deg=60.0,
        ),
    }


@dataclass
class Disturbance:
    """A disturbance of the object during execution, to exercise tracking and replanning (an
    evaluation harness: the pipeline never knows it).

    ``mode``:
    - ``knock``: a constant force on the object's root body for ``duration`` s, sized to
      cover ``distance`` if unopposed (a shove; what the arm holds drags on it);
    - ``base``: the object stands on a movable base that an external wrench drives ``distance``
      along ``direction`` and ``turn_deg`` about the vertical through its centre of mass, on a
      min-jerk profile over ``duration`` s, then holds it there (a PD wrench on the true pose).
    With ``randomize`` the distance, the turn (either sense) and the direction are drawn from
    ``distance_range``, ``turn_range_deg`` and the scenario's seed; the direction is sideways
    to the robot (the world's ±y, up to 30° off), see ``disturbance.resolve``.
    """

    mode: str = "knock"
    # Seconds after the execute phase begins.
    delay: float = 1.0
    # Displacement the disturbance aims for (m).
    distance: float = 0.08
    # Direction in world (normalised; the vertical part is dropped); the default is sideways.
    direction: list[float] = field(default_factory=lambda: [0.0, 1.0, 0.0])
    # Turn about the vertical (deg; ``base`` only).
    turn_deg: float = 0.0
    # Duration of the shove or of the base's move (s).
    duration: float = 0.25
    randomize: bool = False
    distance_range: list[float] = field(default_factory=lambda: [0.05, 0.15])
    turn_range_deg: list[float] = field(default_factory=lambda: [10.0, 25.0])


@dataclass
class SuctionConfig:
    """The simulated compliant suction cup (hardware model, see scenes/hardware.py)."""

    # Seal when the cup's lip touches a face of any body (the part, its body, the table):
    # within this distance (m) of the face and this well aligned with it (deg), anywhere on it
    # (scenes/hardware.py).
    contact_distance: float = 0.005
    # A bellows cup seals on surfaces up to this far from square (deg).
    max_tilt_deg: float = 30.0
    # A tip pushed this far (m) into a face square to it (the cup's contact is compliant, and
    # a hard press sinks it into a thin part) seals on that face, as a lip does on meeting it.
    max_press_depth: float = 0.03
    # Translational (N/m, N·s/m) and rotational (N·m/rad, N·m·s/rad) bellows stiffness, damping.
    k: float = 15000.0
    d: float = 150.0
    k_rot: float = 250.0
    d_rot: float = 2.5
    # The seal tears off above this pull (N), as a real cup's vacuum does.
    max_force: float = 150.0


@dataclass
class HardwareConfig:
    """Where a real robot (or a simulated driver) is reached, when ``Scenario.hardware``."""

    # LCM URL; "memq://" is in-process (tests), "udpm://239.255.76.67:7667?ttl=0" a network.
    lcm_url: str = "udpm://239.255.76.67:7667?ttl=0"
    # LCM channels of the Panda driver and of the vacuum gripper.
    command_channel: str = "PANDA_COMMAND"
    status_channel: str = "PANDA_STATUS"
    suction_command_channel: str = "SUCTION_COMMAND"
    suction_status_channel: str = "SUCTION_STATUS"
    # Camera image arrays (``lcmt_image_array``) arrive on "{prefix}{camera name}".
    camera_channel_prefix: str = "DRAKE_RGBD_CAMERA_IMAGES_"
    # Part name → label values of the segmentation images that arrive with the cameras (the
    # stand-in for a segmentation model, as in simulation).
    part_labels: dict[str, list[int]] = field(default_factory=dict)


def _by_value(value):
    """Drake's bound config structs (MultibodyPlantConfig, SimulatorConfig) compare by
    identity; this compares them by their fields (``__fields__``, which yaml_load_typed reads)."""
    fields = getattr(type(value), "__fields__", None)
    if fields is None or dataclasses.is_dataclass(value):
        return value
    return (type(value).__name__, tuple((f.name, getattr(value, f.name)) for f in fields))


@dataclass
class Scenario:
    """Everything one episode needs; every field has a working default.

    Two scenarios are equal when every field is, Drake's config structs compared by value.
    """

    # Seed of every random choice in the episode.
    random_seed: int = 0
    # The free-form instruction.
    instruction: str = "open the microwave door"
    # Object category (see `relafford objects`), or a PartNet-Mobility folder path.
    object: str = "microwave"
    # How the object starts: "closed", or "open" (its generator's partly-open state), e.g. for
    # "close the door" tasks.
    object_state: str = "closed"
    # Where a procedural object is set up: "reach" moves it (keeping its seeded yaw and
    # sideways offset) to where the arm follows its task part's whole opening motion, in the
    # camera's view, as a person sets up a workspace (scenes/placement.py; loaded PartNet
    # models always are); "generated" keeps its generator's seeded distance and counter.
    placement: str = "reach"
    # Shift (m, world frame) added to the object's generated placement, e.g. to put it out of
    # reach; its counter moves with it.
    object_offset: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Tilt the object by a seeded roll and pitch, each uniform in ±object_tilt_deg (≤ 10°), as
    # if it stood on a wedge: it stands on a counter block tilted with it. 0 keeps it level.
    object_tilt_deg: float = 0.0
    # A rigid task instead of an articulated object: "pick_cube", "stack_cube" or
    # "push_cube" (scenes/cubes.py; ``object`` is then unused); empty for articulated.
    task: str = ""
    # The rigid tasks' cubes, grip and controller (config.CubeTaskConfig).
    cube_task: CubeTaskConfig = field(default_factory=CubeTaskConfig)
    # Robot: "panda", "rm75", or "PATH.urdf#HAND_FRAME" for another arm.
    robot: str = "panda"
    # Number of random boxes, cylinders and mugs scattered on the table around the object.
    distractors: int = 0
    # Hide this fraction (0–0.9) of the task part from the perception camera behind a real,
    # visual-only panel (scenes/occluder.py; the robustness suite's 30 %); 0: none.
    occlusion: float = 0.0
    # Topology reasoner ("rules", "smollm", "openai"); empty picks the default.
    reasoner: str = ""
    # Build the station from LCM drivers (a real robot) instead of the simulated plant.
    hardware: bool = False
    hardware_config: HardwareConfig = field(default_factory=HardwareConfig)
    # Drake plant settings: discrete SAP plant at 2 ms.
    plant_config: MultibodyPlantConfig = field(
        default_factory=lambda: MultibodyPlantConfig(
            time_step=0.002, discrete_contact_approximation="sap"
        )
    )
    # Drake simulator settings (ApplySimulatorConfig); 0 runs as fast as possible.
    simulator_config: SimulatorConfig = field(
        default_factory=lambda: SimulatorConfig(
            target_realtime_rate=0.0, publish_every_time_step=False
        )
    )
    # Render engine: "vtk" (RenderEngineVtk) or "gl" (RenderEngineGl, needs a display).
    renderer: str = "vtk"
    # The share of triangles the cameras see of the robot's large visual meshes
    # (scenes/render_meshes.py: decimated copies in the perception role; Meshcat keeps the
    # full meshes). 1.0 renders the visual meshes themselves.
    robot_camera_mesh_fraction: float = 0.1
    # The RGB-D cameras by name: the static one perception uses and the wrist camera.
    cameras: dict[str, CameraMount] = field(default_factory=_default_cameras)
    # Controller period (s): sequencer, differential IK and the joint command.
    control_period: float = 0.01
    perception: PerceptionConfig = field(default_factory=PerceptionConfig)
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    replanner: ReplannerConfig = field(default_factory=ReplannerConfig)
    trajectory: TrajectoryConfig = field(default_factory=TrajectoryConfig)
    differential_ik: DifferentialIKConfig = field(default_factory=DifferentialIKConfig)
    compliance: ComplianceConfig = field(default_factory=ComplianceConfig)
    sequencer: SequencerConfig = field(default_factory=SequencerConfig)
    suction: SuctionConfig = field(default_factory=SuctionConfig)
    # Give up (``timeout``) when the simulated time exceeds this (s).
    max_sim_time: float = 30.0
    # After done or failed, let the object settle this long (s) before measuring.
    settle_time: float = 0.5
    # The depth cameras' noise and dropouts (scenes/depth_sensor.py; ``enabled`` switches it).
    depth_noise: DepthNoise = field(default_factory=DepthNoise)
    # The error of the camera calibrations the pipeline is given (the cameras stay put).
    calibration_error: CalibrationError = field(default_factory=CalibrationError)
    # An optional push on the object during execution (evaluation harness).
    disturbance: Optional[Disturbance] = None  # noqa: UP045 (yaml_load_typed needs typing)
    # Evaluation only, never the real pipeline: hand the executor the simulator's part poses
    # and joint axis instead of perception's (the benchmark's ``oracle`` suite, the upper
    # bound of what the executor does with perfect perception; bench/oracle.py says exactly
    # what is ground truth and what is not). Simulated articulated objects only.
    oracle: bool = False

    def __eq__(self, other):
        if not isinstance(other, Scenario):
            return NotImplemented
        return all(
            _by_value(getattr(self, f.name)) == _by_value(getattr(other, f.name))
            for f in dataclasses.fields(Scenario)
        )


def load_scenario(
    name: str = "microwave",
    filename: str | Path | None = None,
    scenario_text: str = "{}",
    *,
    seed: int | None = None,
    object: str | None = None,
    robot: str | None = None,
    instruction: str | None = None,
    reasoner: str | None = None,
    disturbance: float | None = None,
    object_state: str | None = None,
    distractors: int | None = None,
    task: str | None = None,
) -> Scenario:
    """The named scenario from ``filename`` (default: the package's scenarios.yaml), with the
    YAML mapping ``scenario_text`` laid on top, then the keyword overrides (the CLI's flags).

    ``name`` may be empty to start from the defaults. Raises ScenarioError (or
    UnknownObjectError for a missing file) with what went wrong; the result is validated.
    """
    path = Path(filename) if filename else SCENARIOS_FILE
    if not path.exists():
        raise UnknownObjectError(f"scenario file {str(path)!r} does not exist")
    scenario = Scenario()
    if name:
        try:
            scenario = yaml_load_typed(
                schema=Scenario, filename=str(path), child_name=name, defaults=scenario
            )
        except (RuntimeError, KeyError, ValueError, yaml.YAMLError) as e:
            raise UnknownObjectError(f"cannot load scenario {name!r} from {path}: {e}") from e
        except TypeError as e:  # Drake indexes the document by name: a list, text or nothing
            raise ScenarioError(
                f"scenario file {path} is not a YAML mapping of named scenarios "
                f"('{name}: {{object: microwave, ...}}')"
            ) from e
    if scenario_text and scenario_text.strip() not in ("", "{}"):
        try:
            scenario = yaml_load_typed(schema=Scenario, data=scenario_text, defaults=scenario)
        except (RuntimeError, KeyError, ValueError, TypeError, yaml.YAMLError) as e:
            first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise ScenarioError(f"cannot apply --scenario_text: {first}") from e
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
    if task is not None:
        overrides["task"] = task
    if disturbance is not None:
        # Only the distance: a disturbance from the named scenario or the text keeps the rest.
        overrides["disturbance"] = dataclasses.replace(
            scenario.disturbance or Disturbance(), distance=float(disturbance)
        )
    scenario = dataclasses.replace(scenario, **overrides)
    validate_scenario(scenario)
    return scenario


def dump_scenario(scenario: Scenario) -> str:
    """The scenario as YAML (every field), which :func:`load_scenario` reads back unchanged:
    ``load_scenario("", scenario_text=dump_scenario(s)) == s``. An unset optional field is
    written as ``null`` (yaml_dump_typed leaves it out), so that the text also clears it when
    laid over a named scenario that sets it (e.g. ``microwave_disturbed``'s disturbance)."""
    text = yaml_dump_typed(scenario)
    for f in dataclasses.fields(Scenario):
        if getattr(scenario, f.name) is None:
            text += f"{f.name}: null\n"
    return text


def validate_scenario(s: Scenario) -> None:
    """Refuse settings no episode can run with (ScenarioError naming the field)."""

    def finite(value, what, minimum=None, strict=False):
        if value is None or not math.isfinite(float(value)):
            raise ScenarioError(f"{what} must be a finite number, got {value!r}")
        if minimum is not None and (value <= minimum if strict else value < minimum):
            op = ">" if strict else "≥"
            raise ScenarioError(f"{what} must be {op} {minimum}, got {value!r}")

    if int(s.random_seed) != s.random_seed or not 0 <= s.random_seed < 2**32:
        raise ScenarioError(f"the seed must be an integer in [0, 2^32), got {s.random_seed!r}")
    finite(s.occlusion, "occlusion", 0.0)
    if s.occlusion > 0.9:
        raise ScenarioError(f"occlusion is a fraction of the part (≤ 0.9), got {s.occlusion!r}")
    if s.distractors < 0:
        raise ScenarioError(f"the number of distractors must be ≥ 0, got {s.distractors}")
    if s.object_state not in ("closed", "open"):
        raise ScenarioError(f"object_state must be 'closed' or 'open', got {s.object_state!r}")
    if len(s.object_offset) != 3 or not all(math.isfinite(x) for x in s.object_offset):
        raise ScenarioError("object_offset must be three finite numbers (m)")
    finite(s.object_tilt_deg, "object_tilt_deg", 0.0)
    if s.object_tilt_deg > MAX_OBJECT_TILT_DEG:
        raise ScenarioError(
            f"object_tilt_deg must be ≤ {MAX_OBJECT_TILT_DEG}, got {s.object_tilt_deg!r}"
        )
    if s.task:
        from relafford_drake.scenes.cubes import TASKS

        if s.task not in TASKS:
            raise ScenarioError(f"unknown task {s.task!r}; use one of {', '.join(TASKS)}")
        if s.hardware:
            raise ScenarioError("the rigid tasks run in simulation only (hardware: false)")
        c = s.cube_task
        finite(c.cube_half_size, "cube_task.cube_half_size", 0.0, strict=True)
        finite(c.cube_mass, "cube_task.cube_mass", 0.0, strict=True)
        finite(c.perception_period, "cube_task.perception_period", 0.0, strict=True)
        if len(c.workspace_centre) != 2:
            raise ScenarioError("cube_task.workspace_centre must be two numbers (x, y in m)")
    if not 0.0 < s.robot_camera_mesh_fraction <= 1.0:
        raise ScenarioError(
            f"robot_camera_mesh_fraction must be in (0, 1], not {s.robot_camera_mesh_fraction}"
        )
    if s.oracle and (s.hardware or s.task):
        raise ScenarioError(
            "oracle: true hands the executor the simulator's ground truth, so it runs simulated "
            "articulated objects only (hardware: false, no task)"
        )
    if s.renderer not in ("vtk", "gl"):
        raise ScenarioError(f"unknown renderer {s.renderer!r}; use 'vtk' or 'gl'")
    finite(s.control_period, "control_period", 0.0, strict=True)
    finite(s.max_sim_time, "max_sim_time", 0.0, strict=True)
    finite(s.settle_time, "settle_time", 0.0)
    finite(s.tracker.period, "tracker.period", 0.0, strict=True)
    finite(s.perception.period, "perception.period", 0.0, strict=True)
    finite(s.compliance.time_constant, "compliance.time_constant", 0.0)
    finite(s.compliance.ratio, "compliance.ratio", 0.0)
    finite(s.compliance.stiff_torque_fraction, "compliance.stiff_torque_fraction", 0.0)
    if s.compliance.ratio >= 1.0:
        raise ScenarioError(
            f"compliance.ratio must be below 1 (1 leaves the arm no stiffness), "
            f"got {s.compliance.ratio!r}"
        )
    if s.perception.segmenter not in SEGMENTERS:
        raise ScenarioError(
            f"unknown perception.segmenter {s.perception.segmenter!r}; use "
            + " or ".join(repr(name) for name in SEGMENTERS)
        )
    if s.perception.camera not in s.cameras:
        raise ScenarioError(
            f"perception.camera {s.perception.camera!r} is not one of the cameras "
            f"({', '.join(sorted(s.cameras))})"
        )
    for name, cam in s.cameras.items():
        if cam.parent not in ("world", "hand"):
            raise ScenarioError(f"camera {name!r}: parent must be 'world' or 'hand'")
        if cam.width <= 0 or cam.height <= 0:
            raise ScenarioError(f"camera {name!r}: width and height must be positive")
        finite(cam.fps, f"camera {name!r} fps", 0.0, strict=True)
    n = s.depth_noise
    for what in ("sigma_at_reference", "edge_jump", "dark_below"):
        finite(getattr(n, what), f"depth_noise.{what}", 0.0)
    finite(n.reference_distance, "depth_noise.reference_distance", 0.0, strict=True)
    for what in ("edge_dropout", "dark_dropout", "random_dropout"):
        p = getattr(n, what)
        finite(p, f"depth_noise.{what}", 0.0)
        if p > 1:
            raise ScenarioError(f"depth_noise.{what} is a probability (≤ 1), got {p!r}")
    finite(s.calibration_error.translation_m, "calibration_error.translation_m", 0.0)
    finite(s.calibration_error.rotation_deg, "calibration_error.rotation_deg", 0.0)
    d = s.disturbance
    if d is not None:
        finite(d.distance, "the disturbance distance", 0.0, strict=True)
        finite(d.delay, "the disturbance delay", 0.0)
        finite(d.duration, "the disturbance duration", 0.0, strict=True)
        if len(d.direction) != 3 or not all(math.isfinite(x) for x in d.direction):
            raise ScenarioError("the disturbance direction must be three finite numbers")
        if math.hypot(*d.direction) < 1e-9:
            raise ScenarioError("the disturbance direction must not be zero")
        if d.mode not in ("knock", "base"):
            raise ScenarioError(f"unknown disturbance mode {d.mode!r}; use 'knock' or 'base'")
        finite(d.turn_deg, "the disturbance turn")
        for name, r in (("distance_range", d.distance_range), ("turn_range_deg", d.turn_range_deg)):
            if len(r) != 2 or not all(math.isfinite(x) for x in r) or not 0 <= r[0] <= r[1]:
                raise ScenarioError(f"the disturbance {name} must be [low, high], 0 <= low <= high")
