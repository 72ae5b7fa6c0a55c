"""ManifoldTrajectorySource: X_WE desired(t) = M_a(q(t)) along the current plan."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, LeafSystem

from relafford_drake.config import TrajectoryConfig
from relafford_drake.graph import JointType, ManifoldProgress
from relafford_drake.kinematics.manifolds import manifold_pose, plan_coordinate, plan_duration
from relafford_drake.planning.replanning import path_posture


class ManifoldTrajectorySource(LeafSystem):
    """Min-jerk traversal of the plan's [0, q_goal], and how far along it is (``progress``).

    .. pydrake_system::

        name: ManifoldTrajectorySource
        input_ports:
        - manifold_plan
        output_ports:
        - X_WE_desired
        - progress
        - q_nominal
    """

    def __init__(self, q_rest: np.ndarray, config: TrajectoryConfig | None = None):
        super().__init__()
        config = config or TrajectoryConfig()
        # Null-space posture while no plan has a joint path (the arm's rest posture).
        self._q_rest = np.asarray(q_rest, float)
        self._rates = {
            JointType.REVOLUTE: config.revolute_rate,
            JointType.HELICAL: config.revolute_rate,
            JointType.PRISMATIC: config.prismatic_rate,
        }
        self._min_duration = config.min_duration
        self._plan = self.DeclareAbstractInputPort("manifold_plan", AbstractValue.Make(None))
        self.DeclareAbstractOutputPort(
            "X_WE_desired", lambda: AbstractValue.Make(RigidTransform()), self._calc_pose
        )
        self.DeclareAbstractOutputPort(
            "progress", lambda: AbstractValue.Make(ManifoldProgress()), self._calc_progress
        )
        self.DeclareVectorOutputPort("q_nominal", len(self._q_rest), self._calc_q_nominal)

    def duration(self, plan) -> float:
        return plan_duration(plan.q_goal, self._rates[plan.axis.joint], self._min_duration)

    def _q(self, context):
        plan = self._plan.Eval(context)
        if plan is None:
            return None, 0.0, 0.0
        T = self.duration(plan)
        q = plan_coordinate(plan, context.get_time(), T)
        fraction = min(1.0, max(0.0, (context.get_time() - plan.t_start) / T)) if T > 0 else 1.0
        return plan, q, fraction

    def _calc_pose(self, context, output) -> None:
        plan, q, _ = self._q(context)
        if plan is None:
            output.set_value(RigidTransform())
            return
        output.set_value(manifold_pose(plan.X_WA, plan.axis, plan.X_WE0, q))

    def _calc_progress(self, context, output) -> None:
        plan, q, fraction = self._q(context)
        offset = plan.q_offset if plan else 0.0
        output.set_value(ManifoldProgress(q_commanded=q + offset, fraction=fraction))

    def _calc_q_nominal(self, context, output: BasicVector) -> None:
        plan, q, _ = self._q(context)
        posture = None
        if plan is not None and plan.q_goal != 0.0:
            posture = path_posture(plan, q / plan.q_goal)
        output.SetFromVector(self._q_rest if posture is None else posture)
