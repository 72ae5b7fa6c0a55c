"""EndEffectorPose: the robot's own forward kinematics of its measured joints."""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem


class EndEffectorPose(LeafSystem):
    """X_WE of the suction tip from the measured joint positions (the controller's model).

    .. pydrake_system::

        name: EndEffectorPose
        input_ports:
        - robot_state
        output_ports:
        - X_WE_measured
    """

    def __init__(self, robot: MultibodyPlant, ee_frame):
        super().__init__()
        self._robot = robot
        self._frame = ee_frame
        self._robot_context = robot.CreateDefaultContext()
        n = robot.num_positions()
        self._n = n
        self._state_port = self.DeclareVectorInputPort("robot_state", 2 * n)
        self.DeclareAbstractOutputPort(
            "X_WE_measured", lambda: AbstractValue.Make(RigidTransform()), self._calc
        )

    def _calc(self, context, output) -> None:
        q = self._state_port.Eval(context)[: self._n]
        self._robot.SetPositions(self._robot_context, q)
        output.set_value(self._frame.CalcPoseInWorld(self._robot_context))
