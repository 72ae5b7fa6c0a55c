"""Simulated robot hardware that sits in the station: gravity compensation and the suction cup.

These are the only systems that may read the simulator's ground truth (the suction cup's
physics needs to know where the cup is); the pipeline sees just their outputs, as a real robot
sees its vacuum sensor.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem


class GravityCompensation(LeafSystem):
    """τ = −τ_g(q) from the robot's own model, added to the PD actuators' torques.

    .. pydrake_system::

        name: GravityCompensation
        input_ports:
        - robot_state
        output_ports:
        - actuation
    """

    def __init__(self, robot: MultibodyPlant):
        super().__init__()
        self._robot = robot
        self._robot_context = robot.CreateDefaultContext()
        n = robot.num_positions()
        self._state_port = self.DeclareVectorInputPort("robot_state", 2 * n)
        self.DeclareVectorOutputPort("actuation", robot.num_actuated_dofs() or n, self._calc)
        self._n = n

    def _calc(self, context, output: BasicVector) -> None:
        x = self._state_port.Eval(context)
        self._robot.SetPositions(self._robot_context, x[: self._n])
        tau_g = self._robot.CalcGravityGeneralizedForces(self._robot_context)
        output.SetFromVector(-tau_g[: output.size()])


def within_tolerance(
    X_WTip: RigidTransform, X_WTarget: RigidTransform, max_distance: float, max_angle: float
) -> bool:
    """Whether the cup tip is close enough to the grasp target for the cup to seal."""
    d = np.linalg.norm(X_WTip.translation() - X_WTarget.translation())
    angle = (X_WTip.rotation().inverse() @ X_WTarget.rotation()).ToAngleAxis().angle()
    return bool(d <= max_distance and abs(angle) <= max_angle)


class SuctionCupDriver(LeafSystem):
    """The suction cup: seals when commanded on within tolerance of the part, releases when off.

    The seal itself is a weld constraint of the plant that the episode loop switches to follow
    ``engaged`` (a LeafSystem cannot change another system's context). ``vacuum`` is the
    cup's pressure switch: 1 while sealed.

    .. pydrake_system::

        name: SuctionCupDriver
        input_ports:
        - command
        - body_poses
        output_ports:
        - vacuum
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        cup_body_index,
        X_CupTip: RigidTransform,
        part_body_index,
        X_PartG: RigidTransform,
        period: float,
        max_distance: float = 0.02,
        max_angle: float = np.radians(15.0),
    ):
        super().__init__()
        self._cup = int(cup_body_index)
        self._part = int(part_body_index)
        self._X_CupTip = X_CupTip
        self._X_PartG = X_PartG
        self._max_distance = max_distance
        self._max_angle = max_angle
        self._command_port = self.DeclareVectorInputPort("command", 1)
        self._poses_port = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()])
        )
        self._engaged = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("vacuum", self._engaged)

    def _update(self, context, discrete_state) -> None:
        on = self._command_port.Eval(context)[0] > 0.5
        engaged = context.get_discrete_state(self._engaged).get_value()[0] > 0.5
        if on and not engaged:
            poses = self._poses_port.Eval(context)
            engaged = within_tolerance(
                poses[self._cup] @ self._X_CupTip,
                poses[self._part] @ self._X_PartG,
                self._max_distance,
                self._max_angle,
            )
        discrete_state.get_mutable_vector(self._engaged).SetAtIndex(0, float(on and engaged))
