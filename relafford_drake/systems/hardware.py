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


def seal_variant(
    X_WTip: RigidTransform,
    X_WTargets: list[RigidTransform],
    max_distance: float,
    max_tilt: float,
) -> int | None:
    """Index of the roll variant of the grasp frame the cup seals to, or None.

    A suction cup is symmetric about its axis, so the part offers the same grasp frame at
    several rolls about z; the cup seals when its tip is within ``max_distance`` of the
    target point and its axis within ``max_tilt`` of the target's z, to the nearest roll.
    """
    p_tip = X_WTip.translation()
    z_tip = X_WTip.rotation().matrix()[:, 2]
    best, best_angle = None, np.inf
    for k, X in enumerate(X_WTargets):
        if np.linalg.norm(p_tip - X.translation()) > max_distance:
            return None
        if np.arccos(np.clip(z_tip @ X.rotation().matrix()[:, 2], -1, 1)) > max_tilt:
            return None
        angle = abs((X_WTip.rotation().inverse() @ X.rotation()).ToAngleAxis().angle())
        if angle < best_angle:
            best, best_angle = k, angle
    return best


class SuctionCupDriver(LeafSystem):
    """The suction cup: seals when commanded on within tolerance of the part, releases when off.

    The seal itself is one of several weld constraints of the plant (the grasp frame at
    ``len(X_PartG)`` rolls about the cup axis); the episode loop activates the one in
    ``engaged`` (a LeafSystem cannot change another system's context). State: 0 when off,
    k + 1 when sealed with roll variant k. ``vacuum`` is the cup's pressure switch.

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
        X_PartG: list[RigidTransform],
        period: float,
        max_distance: float = 0.02,
        max_tilt: float = np.radians(15.0),
    ):
        super().__init__()
        self._cup = int(cup_body_index)
        self._part = int(part_body_index)
        self._X_CupTip = X_CupTip
        self._X_PartG = X_PartG
        self._max_distance = max_distance
        self._max_tilt = max_tilt
        self._command_port = self.DeclareVectorInputPort("command", 1)
        self._poses_port = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()])
        )
        self._engaged = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareForcedDiscreteUpdateEvent(self._update)  # for unit tests
        self.DeclareVectorOutputPort(
            "vacuum",
            1,
            self._calc_vacuum,
            prerequisites_of_calc={self.discrete_state_ticket(self._engaged)},
        )

    def variant(self, context) -> int | None:
        """The sealed roll variant, or None when not sealed."""
        k = int(round(context.get_discrete_state(self._engaged).get_value()[0]))
        return k - 1 if k > 0 else None

    def _calc_vacuum(self, context, output) -> None:
        output.SetAtIndex(0, 0.0 if self.variant(context) is None else 1.0)

    def _update(self, context, discrete_state) -> None:
        on = self._command_port.Eval(context)[0] > 0.5
        k = self.variant(context)
        if not on:
            k = None
        elif k is None:
            poses = self._poses_port.Eval(context)
            X_WPart = poses[self._part]
            k = seal_variant(
                poses[self._cup] @ self._X_CupTip,
                [X_WPart @ X for X in self._X_PartG],
                self._max_distance,
                self._max_tilt,
            )
        value = 0.0 if k is None else k + 1.0
        discrete_state.get_mutable_vector(self._engaged).SetAtIndex(0, value)
