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
    ):
        super().__init__()
        config = config or PerceptionConfig()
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
        """This frame's (colour, depth, label, K, X_WC): what perception reads."""
        return (
            self._color.Eval(context).data,
            np.array(self._depth.Eval(context).data, copy=False),
            self._label.Eval(context).data,
            self._K,
            self._calibration.X_PC,
        )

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
