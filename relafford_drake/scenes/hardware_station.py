"""The hardware station: the simulated station's robot-side ports, served by a real robot's LCM.

manipulation's ``MakeHardwareStation(scenario, meshcat, hardware=True)`` idea: the pipeline
connects to the same port names whether the station simulates the robot or talks to it, so
:func:`relafford_drake.scenes.station.make_station` returns this station when
``scenario.hardware`` is set and nothing downstream changes.

Exported ports (exactly those of the simulated station that the pipeline uses):
  inputs:  ``robot.desired_state`` (2n: q then v), ``suction.command`` (1: > 0.5 is vacuum on)
  outputs: ``robot.state_estimated`` (2n), ``suction.vacuum`` (1: 1.0 when sealed),
           ``{camera}.{color_image,depth_image_32f,label_image}`` for each scenario camera

What travels on the LCM network (channel names from ``scenario.hardware_config``):

* ``PANDA_COMMAND``, ``lcmt_panda_command``: this station, every ``control_period``, position
  mode, the 7 arm joints;
* ``PANDA_STATUS``, ``lcmt_panda_status``: the Panda driver (drake-franka-driver);
* ``SUCTION_COMMAND``, ``lcmt_drake_signal``: this station, ``val = [1.0]`` for vacuum on;
* ``SUCTION_STATUS``, ``lcmt_drake_signal``: the vacuum gripper, ``val = [1.0]`` when sealed;
* ``DRAKE_RGBD_CAMERA_IMAGES_{camera}``, ``lcmt_image_array``: each camera, colour (RGBA8U),
  depth (32F, metres) and label (16I) images, as Drake's own camera publishers name them.

The vacuum gripper has no standard Drake message; ``lcmt_drake_signal`` (a named vector of
doubles, ``coord = ["vacuum"]``, ``timestamp`` in ms) carries one value each way, which any
small bridge to a vacuum controller's digital I/O can speak. The default segmenter reads colour
and depth only. The label image is the stand-in for a text-prompted segmentation model, as in
simulation (``perception.segmenter: label``): then ``hardware_config.part_labels`` names the
label values that each part gets, and whatever runs the cameras must publish the label image.
Camera drivers must zlib-compress the depth and label images: Drake 1.51's
``LcmImageArrayToImages`` copies an uncompressed image's pixel count in bytes, so an uncompressed
32F depth image arrives with only its first quarter (a 16I label image, its first half).

The Panda driver only knows its 7 arm joints. The station's state is the controller model's
2n-vector (n = 9 with the fingers, as in simulation): the arm from the status message and the
fingers held at home with zero velocity; of ``robot.desired_state`` only the arm positions are
sent (position mode: the desired velocities stay on this side).

:func:`make_simulated_driver` answers these messages from the simulated station (the test's
robot); :func:`make_simulated_robot_episode` and :func:`simulate_with_driver` run a whole
episode against it (``diagrams/hardware_station.py``), and :func:`run_on_robot` runs an episode
against a real one.
"""

from __future__ import annotations

import copy
import dataclasses
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from drake import (
    lcmt_drake_signal,
    lcmt_image_array,
    lcmt_panda_command,
    lcmt_panda_status,
)
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role, SceneGraph
from pydrake.lcm import DrakeLcm, DrakeLcmInterface
from pydrake.manipulation import (
    PandaCommandReceiver,
    PandaCommandSender,
    PandaControlMode,
    PandaStatusReceiver,
    PandaStatusSender,
    kPandaArmNumJoints,
)
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.lcm import LcmInterfaceSystem, LcmPublisherSystem, LcmSubscriberSystem
from pydrake.systems.primitives import (
    AffineSystem,
    ConstantVectorSource,
    MatrixGain,
    Multiplexer,
    StateInterpolatorWithDiscreteDerivative,
)
from pydrake.systems.rendering import MultibodyPositionToGeometryPose
from pydrake.systems.sensors import ImageToLcmImageArrayT, LcmImageArrayToImages

from relafford_drake.errors import ModelLoadError, ScenarioError
from relafford_drake.scenes.cameras import CameraCalibration, camera_config
from relafford_drake.scenes.robots import RobotSpec, add_robot, robot_spec
from relafford_drake.scenes.scenario import Scenario

if TYPE_CHECKING:  # station.py imports this module when it builds a hardware station
    from relafford_drake.episode import EpisodeDiagram
    from relafford_drake.graph import EpisodeResult
    from relafford_drake.scenes.station import Station

# The one coordinate of the vacuum messages, both ways.
VACUUM_COORD = ("vacuum",)
# Seconds to wait, when the station initializes, for the robot's first status and the
# perception camera's first image (the drivers may take a moment to answer).
DEFAULT_WAIT_TIMEOUT = 5.0


@dataclass
class HardwareStation:
    """The built hardware station: what the pipeline may know, as ``Station`` provides it.

    ``robot_spec``, ``calibrations`` and ``part_labels`` are all the pipeline reads; a real
    robot has no ground truth.
    """

    diagram: Diagram
    robot_spec: RobotSpec
    calibrations: dict[str, CameraCalibration]
    # Part name -> label values of the label images (hardware_config.part_labels).
    part_labels: dict[str, tuple[int, ...]]
    ground_truth: None = None
    # The LCM the station's publishers and subscribers use (kept alive with the diagram).
    lcm: DrakeLcmInterface | None = None


@dataclass
class SimulatedDriver:
    """The simulated robot behind LCM: the simulated station wrapped in the drivers' messages.

    ``station`` is the simulated ``Station`` inside ``diagram`` (named "station"); its plant
    and ground truth are the test's reference for what the robot really did.
    """

    diagram: Diagram
    station: Station
    lcm: DrakeLcmInterface


# -- robot state layout -------------------------------------------------------------------------


@dataclass(frozen=True)
class RobotStateLayout:
    """Where the arm and finger joints sit in a robot state x = [q; v], and the fingers' home.

    Read from a plant's joints rather than assumed, so the LCM side maps the driver's 7 arm
    joints onto exactly the ordering the pipeline's controller model uses.
    """

    num_positions: int
    num_velocities: int
    arm_q: tuple[int, ...]
    arm_v: tuple[int, ...]
    finger_q: tuple[int, ...]
    finger_v: tuple[int, ...]
    q_finger_home: tuple[float, ...]

    @staticmethod
    def of(plant: MultibodyPlant, instance, spec: RobotSpec) -> RobotStateLayout:
        """The layout of ``instance``'s own state (as its state output port orders it)."""
        q_global = plant.GetPositionsFromArray(
            instance, np.arange(plant.num_positions(), dtype=float)
        )
        v_global = plant.GetVelocitiesFromArray(
            instance, np.arange(plant.num_velocities(), dtype=float)
        )

        def local(names, global_index, start):
            out = []
            for name in names:
                joint = plant.GetJointByName(name, instance)
                out.append(int(np.flatnonzero(global_index == start(joint))[0]))
            return tuple(out)

        arm, fingers = spec.arm_joints, spec.finger_joints
        return RobotStateLayout(
            num_positions=len(q_global),
            num_velocities=len(v_global),
            arm_q=local(arm, q_global, lambda j: j.position_start()),
            arm_v=local(arm, v_global, lambda j: j.velocity_start()),
            finger_q=local(fingers, q_global, lambda j: j.position_start()),
            finger_v=local(fingers, v_global, lambda j: j.velocity_start()),
            q_finger_home=tuple(float(x) for x in spec.q_home[len(arm) :]),
        )

    @property
    def size(self) -> int:
        return self.num_positions + self.num_velocities

    def arm_positions_selector(self) -> np.ndarray:
        """S with ``q_arm = S x``."""
        S = np.zeros((len(self.arm_q), self.size))
        S[np.arange(len(self.arm_q)), list(self.arm_q)] = 1.0
        return S

    def arm_velocities_selector(self) -> np.ndarray:
        """S with ``v_arm = S x``."""
        S = np.zeros((len(self.arm_v), self.size))
        S[np.arange(len(self.arm_v)), [self.num_positions + i for i in self.arm_v]] = 1.0
        return S

    def from_arm(self) -> tuple[np.ndarray, np.ndarray]:
        """(D, y0) with ``x = D [q_arm; v_arm] + y0``: fingers at home, at rest."""
        k = len(self.arm_q)
        D = np.zeros((self.size, 2 * k))
        D[list(self.arm_q), np.arange(k)] = 1.0
        D[[self.num_positions + i for i in self.arm_v], k + np.arange(k)] = 1.0
        y0 = np.zeros(self.size)
        y0[list(self.finger_q)] = self.q_finger_home
        return D, y0

    def state(self, q_arm, v_arm) -> np.ndarray:
        D, y0 = self.from_arm()
        return D @ np.r_[np.asarray(q_arm, float), np.asarray(v_arm, float)] + y0


def _arm_to_state_system(layout: RobotStateLayout) -> AffineSystem:
    D, y0 = layout.from_arm()
    k = D.shape[1]
    # Stateless: y = D u + y0.
    return AffineSystem(
        np.zeros((0, 0)), np.zeros((0, k)), np.zeros(0), np.zeros((layout.size, 0)), D, y0
    )


# -- LeafSystems --------------------------------------------------------------------------------


class SignalSender(LeafSystem):
    """A vector as an ``lcmt_drake_signal`` message, one named value per element.

    .. pydrake_system::

        name: SignalSender
        input_ports:
        - value
        output_ports:
        - lcmt_drake_signal
    """

    def __init__(self, coords: tuple[str, ...]):
        super().__init__()
        self._coords = list(coords)
        self._value = self.DeclareVectorInputPort("value", len(coords))
        self.DeclareAbstractOutputPort(
            "lcmt_drake_signal", lambda: AbstractValue.Make(lcmt_drake_signal()), self._calc
        )

    def _calc(self, context, output) -> None:
        msg = lcmt_drake_signal()
        msg.dim = len(self._coords)
        msg.val = [float(x) for x in self._value.Eval(context)]
        msg.coord = list(self._coords)
        msg.timestamp = int(round(context.get_time() * 1e3))
        output.set_value(msg)


class SignalReceiver(LeafSystem):
    """The values of an ``lcmt_drake_signal`` message as a vector; ``default`` until the first
    message arrives. A message with other coordinates is a wiring error and raises.

    .. pydrake_system::

        name: SignalReceiver
        input_ports:
        - lcmt_drake_signal
        output_ports:
        - value
    """

    def __init__(self, coords: tuple[str, ...], default, channel: str = ""):
        super().__init__()
        self._coords = tuple(coords)
        self._default = np.asarray(default, float)
        self._channel = channel
        self._message = self.DeclareAbstractInputPort(
            "lcmt_drake_signal", AbstractValue.Make(lcmt_drake_signal())
        )
        self.DeclareVectorOutputPort("value", len(coords), self._calc)

    def _calc(self, context, output) -> None:
        msg = self._message.Eval(context)
        if msg.dim == 0:  # nothing received yet
            output.SetFromVector(self._default)
            return
        if tuple(msg.coord) != self._coords:
            raise ScenarioError(
                f"channel {self._channel!r} carries {list(msg.coord)}, expected "
                f"{list(self._coords)}: check hardware_config's channel names"
            )
        output.SetFromVector(np.asarray(msg.val, float))


class StateAtStartup(LeafSystem):
    """The robot state from the status path, valid from initialization on.

    Drake copies the first status message into the subscriber's state in an initialization
    event. A consumer that latches its input in its own initialization unrestricted update (the
    Sequencer holds the configuration it measures then) runs in the same batch and would read
    the receiver's zeros: on a real arm, a command to all-zero joints. Until this system's own
    initialization update has been applied, it reads the newest status message directly
    (waiting up to ``timeout`` s for one, or home when ``timeout`` is 0); afterwards it passes
    its input through.

    .. pydrake_system::

        name: StateAtStartup
        input_ports:
        - state
        output_ports:
        - state
    """

    def __init__(
        self, lcm: DrakeLcmInterface, channel: str, layout: RobotStateLayout, q_home, timeout
    ):
        super().__init__()
        self._lcm, self._channel, self._layout = lcm, channel, layout
        self._q_home = np.asarray(q_home, float)[: len(layout.arm_q)]
        self._timeout = float(timeout)
        self._raw: bytes | None = None
        lcm.Subscribe(channel, self._on_message)  # stores bytes only: handlers must not throw
        self._input = self.DeclareVectorInputPort("state", layout.size)
        self._started = self.DeclareDiscreteState(1)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._start)
        self.DeclareVectorOutputPort("state", layout.size, self._calc)

    def _on_message(self, raw: bytes) -> None:
        self._raw = raw

    def _start(self, context, state) -> None:
        state.get_mutable_discrete_state(self._started).SetAtIndex(0, 1.0)

    def _calc(self, context, output) -> None:
        if context.get_discrete_state(self._started).GetAtIndex(0) > 0.5:
            output.SetFromVector(self._input.Eval(context))
            return
        output.SetFromVector(self._newest_status())

    def _newest_status(self) -> np.ndarray:
        # Drain what is queued first: the newest status, not one from while the diagram built.
        for _ in range(10000):
            if self._lcm.HandleSubscriptions(0) == 0:
                break
        deadline = time.monotonic() + self._timeout
        while self._raw is None and time.monotonic() < deadline:
            self._lcm.HandleSubscriptions(10)
        if self._raw is None:
            if self._timeout > 0:
                raise ScenarioError(_no_status_message(self._channel, self._lcm, self._timeout))
            return self._layout.state(self._q_home, np.zeros_like(self._q_home))
        msg = lcmt_panda_status.decode(self._raw)
        return self._layout.state(msg.joint_position, msg.joint_velocity)


def _no_status_message(channel: str, lcm, timeout: float) -> str:
    url = lcm.get_lcm_url() if hasattr(lcm, "get_lcm_url") else "the LCM network"
    return (
        f"no lcmt_panda_status on {channel!r} ({url}) within {timeout:g} s: start the Panda "
        "driver (drake-franka-driver, publishing PANDA_STATUS and listening to PANDA_COMMAND) "
        "or check hardware_config.lcm_url and status_channel"
    )


# -- the hardware station -----------------------------------------------------------------------


def check_lcm_robot(spec: RobotSpec, robot: str) -> None:
    """Only the Panda has an LCM driver here (lcmt_panda_*); raise ModelLoadError otherwise."""
    if spec.name != "panda" or len(spec.arm_joints) != kPandaArmNumJoints:
        raise ModelLoadError(
            f"robot {robot!r} has no LCM driver: only the Franka Panda (drake-franka-driver, "
            "lcmt_panda_command/status) is supported with hardware: true"
        )


def _robot_model(spec: RobotSpec, scene_graph: SceneGraph | None):
    """The controller's model of the arm (and cup), registered for display when asked."""
    plant = MultibodyPlant(0.0)
    if scene_graph is not None:
        plant.RegisterAsSourceForSceneGraph(scene_graph)
    handles = add_robot(plant, Parser(plant), spec, actuate=False)
    plant.Finalize()
    return plant, handles


def make_hardware_station(
    scenario: Scenario,
    meshcat: Meshcat | None = None,
    lcm: DrakeLcmInterface | None = None,
    *,
    wait_timeout: float = DEFAULT_WAIT_TIMEOUT,
) -> HardwareStation:
    """The station for a real Panda reached over LCM (``scenario.hardware_config``).

    ``lcm`` replaces a new ``DrakeLcm(hardware_config.lcm_url)`` (a test shares one
    ``memq://`` with :func:`make_simulated_driver`). On a network URL, building first waits up
    to ``wait_timeout`` s for a status message (ScenarioError, saying what to start, if none
    comes). When the simulator initializes, the station waits as long for the robot's first
    status and the perception camera's first image, and raises if none comes; 0 waits for
    nothing and reports the home configuration until the first status arrives. With
    ``meshcat``, the robot is drawn in its measured configuration. Raises ModelLoadError for a
    robot other than the Panda.
    """
    spec = robot_spec(scenario.robot)
    check_lcm_robot(spec, scenario.robot)
    hc = scenario.hardware_config
    dt = scenario.control_period
    if lcm is None:
        lcm = DrakeLcm(hc.lcm_url)
    url = lcm.get_lcm_url() if hasattr(lcm, "get_lcm_url") else "memq://"
    if wait_timeout > 0 and not url.startswith("memq"):
        # Fail now, saying what to start, when no robot answers: a driver on a network publishes
        # all the time (an in-process memq:// driver cannot answer before it is stepped). A
        # separate DrakeLcm, so that the check's subscription ends with it.
        wait_for_robot(scenario, DrakeLcm(url), wait_timeout)
    k = len(spec.arm_joints)

    builder = DiagramBuilder()
    add = builder.AddNamedSystem
    lcm_system = add("lcm", LcmInterfaceSystem(lcm))
    scene_graph = add("scene_graph", SceneGraph()) if meshcat is not None else None
    model, handles = _robot_model(spec, scene_graph)
    layout = RobotStateLayout.of(model, handles.instance, spec)

    # Command: the arm's 7 desired positions, position mode, every control period.
    desired_arm = add("desired_arm_positions", MatrixGain(layout.arm_positions_selector()))
    command_sender = add("panda_command_sender", PandaCommandSender(k, PandaControlMode.kPosition))
    command_publisher = add(
        "panda_command_publisher",
        LcmPublisherSystem.Make(
            hc.command_channel,
            lcmt_panda_command,
            lcm_system,
            publish_period=dt,
            use_cpp_serializer=True,
        ),
    )
    builder.Connect(desired_arm.get_output_port(), command_sender.get_position_input_port())
    builder.Connect(command_sender.get_output_port(), command_publisher.get_input_port())
    builder.ExportInput(desired_arm.get_input_port(), "robot.desired_state")

    # Status: measured arm positions and velocities, the fingers at home.
    status_subscriber = add(
        "panda_status_subscriber",
        LcmSubscriberSystem.Make(
            hc.status_channel,
            lcmt_panda_status,
            lcm_system,
            use_cpp_serializer=True,
            wait_for_message_on_initialization_timeout=wait_timeout,
        ),
    )
    status_receiver = add("panda_status_receiver", PandaStatusReceiver(k))
    arm_state = add("measured_arm_state", Multiplexer([k, k]))
    to_state = add("robot_state", _arm_to_state_system(layout))
    state = add(
        "state_at_startup",
        StateAtStartup(lcm, hc.status_channel, layout, spec.q_home, wait_timeout),
    )
    builder.Connect(status_subscriber.get_output_port(), status_receiver.get_input_port())
    builder.Connect(
        status_receiver.get_position_measured_output_port(), arm_state.get_input_port(0)
    )
    builder.Connect(
        status_receiver.get_velocity_measured_output_port(), arm_state.get_input_port(1)
    )
    builder.Connect(arm_state.get_output_port(), to_state.get_input_port())
    builder.Connect(to_state.get_output_port(), state.get_input_port())
    builder.ExportOutput(state.get_output_port(), "robot.state_estimated")

    # Vacuum gripper: one value each way.
    suction_sender = add("suction_command_sender", SignalSender(VACUUM_COORD))
    suction_publisher = add(
        "suction_command_publisher",
        LcmPublisherSystem.Make(
            hc.suction_command_channel, lcmt_drake_signal, lcm_system, publish_period=dt
        ),
    )
    builder.Connect(suction_sender.get_output_port(), suction_publisher.get_input_port())
    builder.ExportInput(suction_sender.get_input_port(), "suction.command")
    suction_subscriber = add(
        "suction_status_subscriber",
        LcmSubscriberSystem.Make(hc.suction_status_channel, lcmt_drake_signal, lcm_system),
    )
    suction_receiver = add(
        "suction_status_receiver",
        SignalReceiver(VACUUM_COORD, [0.0], hc.suction_status_channel),
    )
    builder.Connect(suction_subscriber.get_output_port(), suction_receiver.get_input_port())
    builder.ExportOutput(suction_receiver.get_output_port(), "suction.vacuum")

    # Cameras: image arrays in, the three images out; the calibrations are the scenario's.
    from relafford_drake.scenes.station import hand_frame_name

    calibrations = {}
    for name, mount in scenario.cameras.items():
        parent = "world" if mount.parent == "world" else hand_frame_name(spec)
        _, calibrations[name] = camera_config(name, mount, scenario.renderer, parent)
        waits = name == scenario.perception.camera  # the pipeline's first look is at t = 0
        subscriber = add(
            f"{name}_subscriber",
            LcmSubscriberSystem.Make(
                f"{hc.camera_channel_prefix}{name}",
                lcmt_image_array,
                lcm_system,
                use_cpp_serializer=True,
                wait_for_message_on_initialization_timeout=wait_timeout if waits else 0.0,
            ),
        )
        images = add(f"{name}_images", LcmImageArrayToImages())
        builder.Connect(subscriber.get_output_port(), images.image_array_t_input_port())
        builder.ExportOutput(images.color_image_output_port(), f"{name}.color_image")
        builder.ExportOutput(images.depth_image_output_port(), f"{name}.depth_image_32f")
        builder.ExportOutput(images.label_image_output_port(), f"{name}.label_image")

    if meshcat is not None:
        to_pose = add("robot_geometry_pose", MultibodyPositionToGeometryPose(model, True))
        builder.Connect(state.get_output_port(), to_pose.get_input_port())
        builder.Connect(
            to_pose.get_output_port(), scene_graph.get_source_pose_port(model.get_source_id())
        )
        MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat, MeshcatVisualizerParams(role=Role.kIllustration)
        )

    diagram = builder.Build()
    diagram.set_name("station")
    if meshcat is not None:
        # MultibodyPositionToGeometryPose only refers to the model: keep it alive as long.
        diagram._robot_model = model
    return HardwareStation(
        diagram=diagram,
        robot_spec=spec,
        calibrations=calibrations,
        part_labels={part: tuple(int(v) for v in vs) for part, vs in hc.part_labels.items()},
        lcm=lcm,
    )


# -- the simulated driver -----------------------------------------------------------------------


def make_simulated_driver(
    scenario: Scenario, lcm: DrakeLcmInterface, meshcat: Meshcat | None = None
) -> SimulatedDriver:
    """The simulated station behind the hardware station's LCM messages.

    Stands where drake-franka-driver, the vacuum bridge and the camera drivers stand: the arm
    follows ``lcmt_panda_command`` positions (velocities from their discrete derivative, as
    Drake's ManipulationStation does for the iiwa; fingers at home) and publishes
    ``lcmt_panda_status`` every control period, the suction cup follows its
    ``lcmt_drake_signal`` command and reports its seal, and each camera publishes a
    zlib-compressed ``lcmt_image_array`` at its frame rate. Simulates whatever ``scenario``
    says, even with ``hardware: true``.
    """
    from relafford_drake.scenes.station import make_station

    spec = robot_spec(scenario.robot)
    check_lcm_robot(spec, scenario.robot)
    hc = scenario.hardware_config
    dt = scenario.control_period
    k = len(spec.arm_joints)
    station = make_station(scenario, meshcat, hardware=False)
    layout = RobotStateLayout.of(station.plant, station.robot.instance, spec)

    builder = DiagramBuilder()
    add = builder.AddNamedSystem
    st = add("station", station.diagram)
    lcm_system = add("lcm", LcmInterfaceSystem(lcm))
    measured_q = add("measured_arm_positions", MatrixGain(layout.arm_positions_selector()))
    measured_v = add("measured_arm_velocities", MatrixGain(layout.arm_velocities_selector()))
    builder.Connect(st.GetOutputPort("robot.state_estimated"), measured_q.get_input_port())
    builder.Connect(st.GetOutputPort("robot.state_estimated"), measured_v.get_input_port())

    # Command: positions in; the driver holds the measured position until the first message.
    command_subscriber = add(
        "panda_command_subscriber",
        LcmSubscriberSystem.Make(
            hc.command_channel, lcmt_panda_command, lcm_system, use_cpp_serializer=True
        ),
    )
    command_receiver = add(
        "panda_command_receiver", PandaCommandReceiver(k, PandaControlMode.kPosition)
    )
    interpolator = add("desired_arm_state", StateInterpolatorWithDiscreteDerivative(k, dt, True))
    to_state = add("desired_state", _arm_to_state_system(layout))
    builder.Connect(command_subscriber.get_output_port(), command_receiver.get_message_input_port())
    builder.Connect(
        measured_q.get_output_port(), command_receiver.get_position_measured_input_port()
    )
    builder.Connect(
        command_receiver.get_commanded_position_output_port(), interpolator.get_input_port()
    )
    builder.Connect(interpolator.get_output_port(), to_state.get_input_port())
    builder.Connect(to_state.get_output_port(), st.GetInputPort("robot.desired_state"))

    # Status: the measured arm (no joint torque sensing in this simulation: zeros).
    status_sender = add("panda_status_sender", PandaStatusSender(k))
    no_torque = add("torque_commanded", ConstantVectorSource(np.zeros(k)))
    status_publisher = add(
        "panda_status_publisher",
        LcmPublisherSystem.Make(
            hc.status_channel,
            lcmt_panda_status,
            lcm_system,
            publish_period=dt,
            use_cpp_serializer=True,
        ),
    )
    builder.Connect(measured_q.get_output_port(), status_sender.get_position_measured_input_port())
    builder.Connect(measured_v.get_output_port(), status_sender.get_velocity_measured_input_port())
    builder.Connect(
        command_receiver.get_commanded_position_output_port(),
        status_sender.get_position_commanded_input_port(),
    )
    builder.Connect(no_torque.get_output_port(), status_sender.get_torque_commanded_input_port())
    builder.Connect(status_sender.get_output_port(), status_publisher.get_input_port())

    # Vacuum gripper.
    suction_subscriber = add(
        "suction_command_subscriber",
        LcmSubscriberSystem.Make(hc.suction_command_channel, lcmt_drake_signal, lcm_system),
    )
    suction_receiver = add(
        "suction_command_receiver",
        SignalReceiver(VACUUM_COORD, [0.0], hc.suction_command_channel),
    )
    builder.Connect(suction_subscriber.get_output_port(), suction_receiver.get_input_port())
    builder.Connect(suction_receiver.get_output_port(), st.GetInputPort("suction.command"))
    suction_sender = add("suction_status_sender", SignalSender(VACUUM_COORD))
    suction_publisher = add(
        "suction_status_publisher",
        LcmPublisherSystem.Make(
            hc.suction_status_channel, lcmt_drake_signal, lcm_system, publish_period=dt
        ),
    )
    builder.Connect(st.GetOutputPort("suction.vacuum"), suction_sender.get_input_port())
    builder.Connect(suction_sender.get_output_port(), suction_publisher.get_input_port())

    # Cameras: each one's three images at its frame rate, always zlib-compressed: Drake 1.51's
    # LcmImageArrayToImages copies an uncompressed image's pixel count in bytes, so uncompressed
    # depth (4 bytes a pixel) and labels (2) would arrive truncated.
    for name, mount in scenario.cameras.items():
        to_lcm = add(
            f"{name}_to_lcm", ImageToLcmImageArrayT("rgb", "depth", "label", do_compress=True)
        )
        builder.Connect(st.GetOutputPort(f"{name}.color_image"), to_lcm.color_image_input_port())
        builder.Connect(
            st.GetOutputPort(f"{name}.depth_image_32f"), to_lcm.depth_image_input_port()
        )
        builder.Connect(st.GetOutputPort(f"{name}.label_image"), to_lcm.label_image_input_port())
        publisher = add(
            f"{name}_publisher",
            LcmPublisherSystem.Make(
                f"{hc.camera_channel_prefix}{name}",
                lcmt_image_array,
                lcm_system,
                publish_period=1.0 / mount.fps,
                use_cpp_serializer=True,
            ),
        )
        builder.Connect(to_lcm.image_array_t_msg_output_port(), publisher.get_input_port())

    # The disturbance harness may still push the object.
    builder.ExportInput(
        st.GetInputPort("object.applied_spatial_force"), "object.applied_spatial_force"
    )
    diagram = builder.Build()
    diagram.set_name("simulated_driver")
    return SimulatedDriver(diagram=diagram, station=station, lcm=lcm)


# -- an episode against the simulated driver ----------------------------------------------------


@dataclass
class DriverRun:
    """An episode simulated against the simulated driver: the pipeline's own ``result`` (no
    ground truth: the hardware station has none), the driver's ``simulator`` at the end, and
    the simulated object's true joint change, from the driver's station (evaluation only)."""

    result: EpisodeResult
    simulator: Simulator
    joint_delta: float | None


def in_process(scenario: Scenario) -> Scenario:
    """``scenario`` on the hardware station over an in-process ``memq://`` LCM."""
    hc = dataclasses.replace(scenario.hardware_config, lcm_url="memq://")
    return dataclasses.replace(scenario, hardware=True, hardware_config=hc)


def make_simulated_robot_episode(
    scenario: Scenario, meshcat: Meshcat | None = None
) -> tuple[EpisodeDiagram, SimulatedDriver]:
    """The episode of ``scenario`` on the hardware station, and the simulated robot behind it:
    two diagrams, as two processes on a robot's network, over one in-process ``memq://`` LCM
    (whatever ``hardware_config.lcm_url`` says). The pipeline is built by the one builder
    (``make_episode_diagram``) on the hardware station; with the label-image oracle, the
    segmentation model's vocabulary (``hardware_config.part_labels``) is the label values the
    driver's cameras render, and with the default segmenter the station has no part names. With
    ``meshcat``, the driver draws the simulated scene and the episode what the pipeline
    thought (the hardware station's own robot drawing would draw the arm twice)."""
    from relafford_drake.episode import make_episode_diagram

    scenario = in_process(scenario)
    lcm = DrakeLcm("memq://")
    driver = make_simulated_driver(scenario, lcm, meshcat)
    if scenario.perception.segmenter == "label":  # the oracle's vocabulary; else none at all
        labels = {part: list(v) for part, v in driver.station.part_labels.items()}
        hc = dataclasses.replace(scenario.hardware_config, part_labels=labels)
        scenario = dataclasses.replace(scenario, hardware_config=hc)
    station = make_hardware_station(scenario, lcm=lcm)
    return make_episode_diagram(scenario, meshcat, station=station), driver


def simulate_with_driver(
    episode: EpisodeDiagram,
    driver: SimulatedDriver,
    record: str | None = None,
    step: float = 0.01,
) -> DriverRun:
    """Simulate ``episode`` (on the hardware station) with ``driver`` beside it, in turns of
    ``step`` s (``episode.simulate``'s ``alongside``), and measure the object's true joint
    change on the driver's side."""
    from relafford_drake.episode import simulate

    driver_sim = Simulator(driver.diagram)
    ApplySimulatorConfig(episode.scenario.simulator_config, driver_sim)
    gt = driver.station.ground_truth
    q0 = gt.joint_position(driver_sim.get_context()) if gt is not None else None
    result = simulate(episode, record=record, alongside=driver_sim, step=step)
    delta = None if gt is None else gt.joint_position(driver_sim.get_context()) - q0
    return DriverRun(result=result, simulator=driver_sim, joint_delta=delta)


# -- running on a real robot --------------------------------------------------------------------


def wait_for_robot(
    scenario: Scenario, lcm: DrakeLcmInterface | None = None, timeout: float = 5.0
) -> lcmt_panda_status:
    """The first ``lcmt_panda_status`` on ``hardware_config.status_channel``.

    Raises ScenarioError, saying what to start, when none arrives within ``timeout`` s or the
    driver reports other than the Panda's 7 joints.
    """
    hc = scenario.hardware_config
    lcm = lcm or DrakeLcm(hc.lcm_url)
    received: dict[str, bytes] = {}
    lcm.Subscribe(hc.status_channel, lambda raw: received.update(newest=raw))
    deadline = time.monotonic() + timeout
    while not received and time.monotonic() < deadline:
        lcm.HandleSubscriptions(50)
    if not received:
        raise ScenarioError(_no_status_message(hc.status_channel, lcm, timeout))
    msg = lcmt_panda_status.decode(received["newest"])
    if msg.num_joints != kPandaArmNumJoints:
        raise ScenarioError(
            f"{hc.status_channel!r} reports {msg.num_joints} joints; the Panda has "
            f"{kPandaArmNumJoints}: is another robot's driver on this channel?"
        )
    return msg


def run_on_robot(
    scenario: Scenario, meshcat: Meshcat | None = None, *, status_timeout: float = 5.0
):
    """Run one episode of ``scenario`` on a real Panda; returns its EpisodeResult.

    What must be running on ``hardware_config.lcm_url`` (for a driver on another machine use a
    multicast ``ttl=1`` URL; the default ``ttl=0`` stays on this host):

    * drake-franka-driver in position mode, publishing ``lcmt_panda_status`` on
      ``status_channel`` (PANDA_STATUS) and listening to ``lcmt_panda_command`` on
      ``command_channel`` (PANDA_COMMAND);
    * a vacuum bridge listening to ``suction_command_channel`` and reporting the seal on
      ``suction_status_channel`` (``lcmt_drake_signal``, ``coord = ["vacuum"]``);
    * for each scenario camera, a driver publishing ``lcmt_image_array`` (RGBA8U colour, 32F
      depth in metres, 16I labels from a segmentation model) on
      ``{camera_channel_prefix}{camera}``, calibrated as the scenario's camera mounts say;
    * with the label-image segmenter only (``perception.segmenter: label``),
      ``hardware_config.part_labels``: the label values of each part the instruction names.
      The default, geometric segmenter reads colour and depth alone and needs no part names.

    The simulator runs in real time; the result has no ground truth (``ground_truth: false``).
    """
    hc = scenario.hardware_config
    if scenario.perception.segmenter == "label" and not hc.part_labels:
        raise ScenarioError(
            "hardware_config.part_labels is empty: the label segmenter needs the label values "
            "of each part (the segmentation model's vocabulary), e.g. {'door handle': [3]}; "
            "or use perception.segmenter: geometric, which needs none"
        )
    wait_for_robot(scenario, timeout=status_timeout)
    simulator_config = copy.deepcopy(scenario.simulator_config)
    simulator_config.target_realtime_rate = 1.0
    scenario = dataclasses.replace(scenario, hardware=True, simulator_config=simulator_config)
    from relafford_drake.episode import run_episode

    return run_episode(scenario, meshcat)
