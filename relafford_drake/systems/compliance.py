"""Joint-space admittance while the part is held: the commanded joints give way to the hand's
measured deflection, so that the arm yields to a part that is pushed or pulled instead of
tearing the suction seal.

Why: the arm's joint PD is stiff (a Panda hand resists about 3 kN/m) and the cup is a 15 kN/m
spring that tears at 150 N, so a hand that lags its part by 5 cm tears the seal. A real Franka
offers Cartesian impedance for this; any position-controlled arm can be made compliant the same
way from its own joint feedback: the command is moved towards the measured joints by a fraction
``ratio`` of the deflection (low-passed), which scales the position stiffness by
``1 - ratio`` and keeps the velocity damping whole. It uses only the arm's joint states and its
own command, as a real controller does.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from relafford_drake.config import ComplianceConfig
from relafford_drake.graph import Phase, SequencerStatus


def admittance_step(offset, q_measured, q_desired, ratio, alpha: float) -> np.ndarray:
    """The command offset after one control step: a first-order lag (``alpha`` = dt / time
    constant, at most 1) towards ``ratio`` (a scalar or one per joint) of the measured
    deflection ``q_measured - q_desired``; a ratio of 0 (not compliant) lets the offset decay
    back to the stiff command."""
    offset = np.asarray(offset, float)
    target = ratio * (np.asarray(q_measured, float) - np.asarray(q_desired, float))
    return offset + min(1.0, alpha) * (target - offset)


class JointCompliance(LeafSystem):
    """Offsets the desired joint positions towards the measured ones while the sequencer
    executes with the seal made (velocity command unchanged); passes them through otherwise.

    .. pydrake_system::

        name: JointCompliance
        input_ports:
        - desired_state
        - robot_state
        - sequencer_status
        - vacuum
        output_ports:
        - desired_state
    """

    def __init__(
        self, num_positions: int, num_arm_joints: int, period: float, config: ComplianceConfig
    ):
        super().__init__()
        n = self._n = int(num_positions)
        self._arm = int(num_arm_joints)
        self._config = config
        self._alpha = period / max(config.time_constant, period)
        self._desired = self.DeclareVectorInputPort("desired_state", 2 * n)
        self._robot_state = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._status = self.DeclareAbstractInputPort(
            "sequencer_status", AbstractValue.Make(SequencerStatus())
        )
        self._vacuum = self.DeclareVectorInputPort("vacuum", 1)
        self._offset = self.DeclareDiscreteState(n)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort("desired_state", 2 * n, self._calc)

    def compliant(self, context) -> bool:
        """Whether the command yields now: enabled, executing, and the seal made."""
        return (
            self._config.enabled
            and self._status.Eval(context).phase == Phase.EXECUTE
            and self._vacuum.Eval(context)[0] > 0.5
        )

    def _update(self, context, discrete_state) -> None:
        n = self._n
        ratio = np.zeros(n)
        if self.compliant(context):
            ratio[: self._arm] = self._config.ratio  # the fingers (if any) stay stiff
        offset = admittance_step(
            context.get_discrete_state(self._offset).get_value(),
            self._robot_state.Eval(context)[:n],
            self._desired.Eval(context)[:n],
            ratio,
            self._alpha,
        )
        discrete_state.set_value(0, offset)

    def _calc(self, context, output) -> None:
        x = np.array(self._desired.Eval(context), float)
        x[: self._n] += context.get_discrete_state(self._offset).get_value()
        output.SetFromVector(x)
