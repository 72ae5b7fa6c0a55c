"""Differential IK whose null-space posture target is an input (on DoDifferentialInverseKinematics).

Drake's ``DifferentialInverseKinematicsIntegrator`` pulls the redundant arm's null space towards
one fixed nominal posture. Along a long constraint manifold the Panda must stay on the branch
of joint space that IK planned for it (else it drifts into its joint limits half-way), so here
the nominal posture is an input: the planned joint path at the current manifold coordinate.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DifferentialInverseKinematicsStatus,
    DoDifferentialInverseKinematics,
)
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from relafford_drake.config import DifferentialIKConfig


class GuidedDifferentialIK(LeafSystem):
    """Integrates differential IK towards ``X_WE_desired``, null space towards ``q_nominal``.

    While ``use_robot_state`` is true the integration restarts from the measured joints each
    step (so a hand-over from another controller is seamless).

    .. pydrake_system::

        name: GuidedDifferentialIK
        input_ports:
        - X_WE_desired
        - q_nominal
        - robot_state
        - use_robot_state
        output_ports:
        - joint_positions
    """

    def __init__(
        self,
        robot: MultibodyPlant,
        ee_frame,
        time_step: float,
        parameters: DifferentialInverseKinematicsParameters,
    ):
        super().__init__()
        self._robot = robot
        self._frame = ee_frame
        self._dt = time_step
        # Owned by this system (the caller hands it over); only the nominal posture changes.
        self._params = parameters
        self._params.set_time_step(time_step)
        self._robot_context = robot.CreateDefaultContext()
        n = robot.num_positions()
        self._n = n
        self._X_WE = self.DeclareAbstractInputPort(
            "X_WE_desired", AbstractValue.Make(RigidTransform())
        )
        self._q_nominal = self.DeclareVectorInputPort("q_nominal", n)
        self._robot_state = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._use_robot_state = self.DeclareAbstractInputPort(
            "use_robot_state", AbstractValue.Make(False)
        )
        self._q = self.DeclareDiscreteState(n)
        self.DeclarePeriodicDiscreteUpdateEvent(time_step, 0.0, self._integrate)
        self.DeclareForcedDiscreteUpdateEvent(self._integrate)  # for unit tests
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclareStateOutputPort("joint_positions", self._q)

    def _initialize(self, context, discrete_state) -> None:
        discrete_state.set_value(0, self._robot_state.Eval(context)[: self._n])

    def _integrate(self, context, discrete_state) -> None:
        if self._use_robot_state.Eval(context):
            q = self._robot_state.Eval(context)[: self._n]
        else:
            q = context.get_discrete_state(self._q).get_value()
        self._robot.SetPositions(self._robot_context, q)
        self._params.set_nominal_joint_position(self._q_nominal.Eval(context))
        result = DoDifferentialInverseKinematics(
            self._robot, self._robot_context, self._X_WE.Eval(context), self._frame, self._params
        )
        if result.status == DifferentialInverseKinematicsStatus.kNoSolutionFound:
            discrete_state.set_value(0, q)
        else:
            discrete_state.set_value(0, q + self._dt * np.asarray(result.joint_velocities))


def make_differential_ik_parameters(
    robot: MultibodyPlant,
    time_step: float,
    velocity_limits,
    num_arm_joints: int,
    q_nominal,
    config: DifferentialIKConfig | None = None,
) -> DifferentialInverseKinematicsParameters:
    """Drake's differential IK parameters from the robot's limits and the scenario's settings.

    Joints past ``num_arm_joints`` (the fingers) get zero speed: the suction cup grasps.
    """
    config = config or DifferentialIKConfig()
    n = robot.num_positions()
    params = DifferentialInverseKinematicsParameters(n, n)
    params.set_time_step(time_step)
    params.set_nominal_joint_position(np.asarray(q_nominal, float))
    v = config.joint_velocity_scale * np.array(velocity_limits, float)
    v[num_arm_joints:] = 0.0
    params.set_joint_velocity_limits((-v, v))
    if config.joint_acceleration_limit is not None:
        a = np.full(n, float(config.joint_acceleration_limit))
        params.set_joint_acceleration_limits((-a, a))
    params.set_joint_position_limits(
        (robot.GetPositionLowerLimits(), robot.GetPositionUpperLimits())
    )
    params.set_end_effector_angular_speed_limit(config.angular_speed_limit)
    s = config.translational_speed_limit
    params.set_end_effector_translational_velocity_limits(-s * np.ones(3), s * np.ones(3))
    # Null-space pull towards the planned joint path (GuidedDifferentialIK's q_nominal).
    params.set_joint_centering_gain(config.joint_centering_gain * np.eye(n))
    return params
