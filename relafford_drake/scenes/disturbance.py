"""The disturbance harness: a seeded, timed shove of the object during execution.

Evaluation, not pipeline: it applies a force to the object's true root body (the simulated
world's side of the boundary) and reads the sequencer's status only to time the knock.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem

from relafford_drake.graph import Phase, SequencerStatus
from relafford_drake.scenes.scenario import Disturbance


def push_force(disturbance: Disturbance, mass: float, mu: float = 0.8) -> float:
    """Force magnitude (N) that overcomes friction and covers ``distance`` in ``duration``
    if unopposed (constant acceleration from rest)."""
    return mass * (mu * 9.81 + 4.0 * disturbance.distance / disturbance.duration**2)


class Pusher(LeafSystem):
    """Shoves the object's root body ``delay`` s into the execute phase, for ``duration`` s.

    .. pydrake_system::

        name: Pusher
        input_ports:
        - sequencer_status
        output_ports:
        - spatial_forces
    """

    def __init__(self, body_index, disturbance: Disturbance, mass: float, mu: float = 0.8):
        super().__init__()
        self._body = body_index
        self._d = disturbance
        direction = np.asarray(disturbance.direction, float)
        self._direction = direction / np.linalg.norm(direction)
        self._force = push_force(disturbance, mass, mu)
        self._status = self.DeclareAbstractInputPort(
            "sequencer_status", AbstractValue.Make(SequencerStatus())
        )
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc,
        )

    def _calc(self, context, output) -> None:
        status: SequencerStatus = self._status.Eval(context)
        forces = []
        tau = context.get_time() - status.t_phase - self._d.delay
        if status.phase == Phase.EXECUTE and 0.0 <= tau <= self._d.duration:
            f = ExternallyAppliedSpatialForce()
            f.body_index = self._body
            f.p_BoBq_B = np.zeros(3)
            f.F_Bq_W = SpatialForce(np.zeros(3), self._force * self._direction)
            forces.append(f)
        output.set_value(forces)
