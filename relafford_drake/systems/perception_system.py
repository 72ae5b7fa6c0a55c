"""PerceptionSystem: RGB-D + topology → relational graph Ψ (f_sem then f_geo)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageLabel16I, ImageRgba8U

from relafford_drake.config import PerceptionConfig
from relafford_drake.errors import PerceptionError
from relafford_drake.graph import PerceptionState, RelationalGraph, Topology
from relafford_drake.perception.relational import build_relational_graph
from relafford_drake.perception.segmentation import PartSegmenter
from relafford_drake.perception.tracking import (
    arm_exclusion,
    hand_exclusion,
    link_origins,
    seen_points,
)
from relafford_drake.sensors import CameraCalibration
from relafford_drake.systems.latency import LatencyLog


class PerceptionSystem(LeafSystem):
    """Builds Ψ from the static camera; retries each period until found or out of attempts.

    Reads only camera images and the camera's calibration; never the plant, and never the
    scene's part names. When the topology's parts are not seen, the ``hypotheses`` K also
    allows for the instruction (knowledge/grounding.py: ``topology_hypotheses``) are tried on
    the same frame, in order; the graph says which one was seen (``graph.topology``), and the
    first one's error is reported when none is.

    .. pydrake_system::

        name: PerceptionSystem
        input_ports:
        - color_image
        - depth_image_32f
        - label_image
        - topology
        - robot_state (with the arm's model)
        output_ports:
        - perception
    """

    def __init__(
        self,
        calibration: CameraCalibration,
        segmenter: PartSegmenter,
        config: PerceptionConfig | None = None,
        latency: LatencyLog | None = None,
        hypotheses: tuple[Topology, ...] = (),
        robot=None,
        ee_frame=None,
    ):
        super().__init__()
        config = config or PerceptionConfig()
        # The controller's model of the arm (a MultibodyPlant of the arm alone) and its
        # end-effector frame: with them, the pixels on the robot itself, from its measured
        # joints, are taken out of the depth image before anything is segmented (a robot
        # self-filter: the arm is no object, and no seed for one).
        self._robot, self._ee_frame = robot, ee_frame
        self._robot_context = robot.CreateDefaultContext() if robot is not None else None
        self._hypotheses = tuple(hypotheses)
        self._calibration = calibration
        self._K = calibration.intrinsics()
        self._segmenter = segmenter
        self._max_attempts = config.max_attempts
        self._latency = latency or LatencyLog()
        self._color, self._depth, self._label = declare_image_inputs(self)
        self._topology = self.DeclareAbstractInputPort(
            "topology", AbstractValue.Make(_placeholder_topology())
        )
        self._robot_state = None
        if robot is not None:
            n = robot.num_positions() + robot.num_velocities()
            self._robot_state = self.DeclareVectorInputPort("robot_state", n)
        self._state = self.DeclareAbstractState(AbstractValue.Make(PerceptionState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(config.period, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)  # for unit tests
        self.DeclareStateOutputPort("perception", self._state)

    def _update(self, context, state) -> None:
        current: PerceptionState = context.get_abstract_state(self._state).get_value()
        if current.graph is not None or current.failure is not None:
            return
        topology: Topology = self._topology.Eval(context)
        with self._latency.time("perception"):
            try:
                graph = self.build_graph(context, topology)
                new = PerceptionState(graph=graph, attempts=current.attempts + 1)
            except PerceptionError as e:
                attempts = current.attempts + 1
                failure = f"perception_failed: {e}" if attempts >= self._max_attempts else None
                new = PerceptionState(failure=failure, attempts=attempts)
        state.get_mutable_abstract_state(self._state).set_value(new)

    def frame(self, context) -> tuple:
        """This frame's (colour, depth, label, K, X_WC): what perception reads; with the
        arm's model, the depth reads no return (0) on the robot's own pixels."""
        depth = np.array(self._depth.Eval(context).data, copy=False)
        if self._robot_state is not None:
            depth = self._self_filtered(context, depth)
        return (
            self._color.Eval(context).data,
            depth,
            self._label.Eval(context).data,
            self._K,
            self._calibration.X_PC,
        )

    def _self_filtered(self, context, depth: np.ndarray) -> np.ndarray:
        """``depth`` with the pixels whose points lie on the robot (its links at the measured
        joints, and its hand: ``perception/tracking.arm_exclusion``) set to no return."""
        q = self._robot_state.Eval(context)[: self._robot.num_positions()]
        origins = link_origins(self._robot, self._robot_context, q)
        hand = hand_exclusion(self._ee_frame.CalcPoseInWorld(self._robot_context))
        on_robot = arm_exclusion(origins, hand)
        d = depth.reshape(depth.shape[0], depth.shape[1])
        v, u = np.nonzero(np.isfinite(d) & (d > 0))
        p_W = seen_points(u, v, d[v, u], self._K, self._calibration.X_PC)
        robot = on_robot(p_W)
        if not robot.any():
            return depth
        out = np.array(depth, copy=True)
        out.reshape(d.shape)[v[robot], u[robot]] = 0.0
        return out

    def build_graph(self, context, topology: Topology) -> RelationalGraph:
        """Ψ from this frame's images for ``topology``, else for the first of the hypotheses
        whose parts are seen (raises the topology's PerceptionError when none is)."""
        frame = self.frame(context)
        first = None
        for candidate in (topology, *self._hypotheses):
            try:
                return build_relational_graph(
                    candidate, self._segmenter, *frame, time=context.get_time()
                )
            except PerceptionError as e:
                first = first or e
        raise first


def declare_image_inputs(system: LeafSystem) -> tuple:
    """Declare a camera's ``color_image``, ``depth_image_32f`` and ``label_image`` input
    ports on ``system`` (named as Drake's RgbdSensor outputs); returns the three ports."""
    return (
        system.DeclareAbstractInputPort("color_image", AbstractValue.Make(ImageRgba8U())),
        system.DeclareAbstractInputPort("depth_image_32f", AbstractValue.Make(ImageDepth32F())),
        system.DeclareAbstractInputPort("label_image", AbstractValue.Make(ImageLabel16I())),
    )


def _placeholder_topology() -> Topology:
    from relafford_drake.graph import Action, AxisRule, Direction, JointType

    return Topology(
        "", "", "", Action.PULL, JointType.PRISMATIC, AxisRule.FRONT_NORMAL, Direction.OPEN, 0.0
    )
