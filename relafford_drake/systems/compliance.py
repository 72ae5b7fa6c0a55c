"""Joint-space admittance while the part is held: the commanded joints give way to the arm's
measured deflection, so that the arm yields to a part that is pushed or pulled instead of
tearing the suction seal.

Why: the arm's joint PD is stiff (a Panda hand resists about 3 kN/m) and the cup is a 15 kN/m
spring that tears at 150 N, so a hand that lags its part by 5 cm tears the seal. A real Franka
offers Cartesian impedance for this; any position-controlled arm can be made compliant the same
way from its own joint feedback:

- within a deadband (where the PD's torque stays under a fraction of the joint's effort
  limit) the command is stiff, so the arm still pushes a door against its friction and a lid
  against its weight;
- beyond it, the command moves towards the measured joints by ``ratio`` of the excess, which
  scales the position stiffness there by ``1 - ratio``;
- the velocity command moves towards the measured velocity so that the damping scales by
  ``sqrt(1 - ratio)`` and the damping ratio stays the PD's (a stiff damper alone resists a
  part dragged at 0.5 m/s with over 100 N);
- when the part is let go, the hand-over to the next phase is bumpless (``HANDOVER_STEPS``).

It uses only the arm's joint states, its own command and its own gains, as a real controller
does.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from relafford_drake.config import ComplianceConfig
from relafford_drake.graph import Phase, SequencerStatus


def admittance_step(offset, x_measured, x_desired, ratio, alpha: float, deadband=0.0):
    """The command offset after one control step: a first-order lag (``alpha`` = dt / time
    constant, at most 1) towards ``ratio`` (a scalar or one per entry) of the measured
    deflection ``x_measured - x_desired`` beyond ``deadband`` (within it the command stays
    stiff); a ratio of 0 (not compliant) lets the offset decay back to the stiff command."""
    offset = np.asarray(offset, float)
    deflection = np.asarray(x_measured, float) - np.asarray(x_desired, float)
    beyond = deflection - np.clip(deflection, -deadband, deadband)
    return offset + min(1.0, alpha) * (ratio * beyond - offset)


def stiff_deadband(efforts, kp, fraction: float) -> np.ndarray:
    """Each joint's deadband (rad or m): the position error at which its PD torque (``kp``
    times the error) reaches ``fraction`` of its effort limit."""
    return fraction * np.asarray(efforts, float) / np.asarray(kp, float)


def damping_ratio(ratio):
    """The velocity command's share of give that keeps the PD's damping ratio when its
    stiffness is scaled by ``1 - ratio``: the damping then scales by ``sqrt(1 - ratio)``."""
    return 1.0 - np.sqrt(1.0 - np.asarray(ratio, float))


# Control steps after the part is let go during which the velocity command is the measured one.
HANDOVER_STEPS = 2.0


class JointCompliance(LeafSystem):
    """Offsets the desired joint state towards the measured one beyond the deadband while the
    sequencer executes with the seal made (``admittance_step``), and hands over without a
    velocity kick when the part is let go; passes the desired state through otherwise.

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
        self,
        num_positions: int,
        num_arm_joints: int,
        period: float,
        config: ComplianceConfig,
        deadband=0.0,
    ):
        super().__init__()
        n = self._n = int(num_positions)
        self._deadband = np.broadcast_to(np.asarray(deadband, float), (n,)).copy()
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
        # [compliant at the last update, hand-over steps left], and the measured velocities.
        self._handover = self.DeclareDiscreteState(2)
        self._v_measured = self.DeclareDiscreteState(n)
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
        compliant = self.compliant(context)
        was, left = context.get_discrete_state(self._handover).get_value()
        # Bumpless hand-over: when the part is let go, the next phase's command starts from
        # the measured joints, which the yielded command was near but the desired state's
        # finite difference (the interpolator upstream) sees as a jump from the stiff command:
        # a one-step velocity spike that kicks the part. For the next steps the velocity
        # command is the measured velocity instead.
        left = HANDOVER_STEPS if (was and not compliant) else max(0.0, left - 1.0)
        measured, desired = self._robot_state.Eval(context), self._desired.Eval(context)
        discrete_state.set_value(int(self._handover), [float(compliant), left])
        discrete_state.set_value(int(self._v_measured), measured[n:])
        if compliant:
            ratio[: self._arm] = self._config.ratio  # the fingers (if any) stay stiff
            ratio[n : n + self._arm] = damping_ratio(self._config.ratio)
        offset = admittance_step(
            context.get_discrete_state(self._offset).get_value(),
            measured,
            desired,
            ratio,
            self._alpha,
            np.concatenate([self._deadband, np.zeros(n)]),
        )
        discrete_state.set_value(int(self._offset), offset)

    def _calc(self, context, output) -> None:
        x = self._desired.Eval(context) + context.get_discrete_state(self._offset).get_value()
        if context.get_discrete_state(self._handover).get_value()[1] > 0:
            x[self._n :] = context.get_discrete_state(self._v_measured).get_value()
        output.SetFromVector(x)
