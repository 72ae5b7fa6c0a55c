"""Joint-space admittance while the part is held: the commanded joints give way to the hand's
measured deflection, so that the arm yields to a part that is pushed or pulled instead of
tearing the suction seal.

Why: the arm's joint PD is stiff (a Panda hand resists about 3 kN/m) and the cup is a 15 kN/m
spring that tears at 150 N, so a hand that lags its part by 5 cm tears the seal. A real Franka
offers Cartesian impedance for this; any position-controlled arm can be made compliant the same
way from its own joint feedback: the command is moved towards the measured joints by a fraction
``ratio`` of the deflection (low-passed), which scales the position stiffness by
``1 - ratio``, and the velocity command towards the measured velocity so that the damping
scales by ``sqrt(1 - ratio)`` (the damping ratio stays the PD's: a stiff damper alone resists a
part dragged at 0.5 m/s with over 100 N). It uses only the arm's joint states and its own
command, as a real controller does.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from relafford_drake.config import ComplianceConfig
from relafford_drake.graph import Phase, SequencerStatus


def admittance_step(offset, x_measured, x_desired, ratio, alpha: float) -> np.ndarray:
    """The command offset after one control step: a first-order lag (``alpha`` = dt / time
    constant, at most 1) towards ``ratio`` (a scalar or one per entry) of the measured
    deflection ``x_measured - x_desired``; a ratio of 0 (not compliant) lets the offset decay
    back to the stiff command."""
    offset = np.asarray(offset, float)
    target = ratio * (np.asarray(x_measured, float) - np.asarray(x_desired, float))
    return offset + min(1.0, alpha) * (target - offset)


def damping_ratio(ratio):
    """The velocity command's share of give that keeps the PD's damping ratio when its
    stiffness is scaled by ``1 - ratio``: the damping then scales by ``sqrt(1 - ratio)``."""
    return 1.0 - np.sqrt(1.0 - np.asarray(ratio, float))


class JointCompliance(LeafSystem):
    """Offsets the desired joint state towards the measured one while the sequencer executes
    with the seal made; passes it through otherwise.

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
        self._offset = self.DeclareDiscreteState(2 * n)  # [positions, velocities]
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
        ratio = np.zeros(2 * n)
        if self.compliant(context):
            ratio[: self._arm] = self._config.ratio  # the fingers (if any) stay stiff
            ratio[n : n + self._arm] = damping_ratio(self._config.ratio)
        offset = admittance_step(
            context.get_discrete_state(self._offset).get_value(),
            self._robot_state.Eval(context),
            self._desired.Eval(context),
            ratio,
            self._alpha,
        )
        discrete_state.set_value(0, offset)

    def _calc(self, context, output) -> None:
        desired = self._desired.Eval(context)
        output.SetFromVector(desired + context.get_discrete_state(self._offset).get_value())
