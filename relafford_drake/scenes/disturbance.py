"""The disturbance harness: a seeded, timed shove of the object, or a movable base under it
that moves and turns it, during execution.

Evaluation, not pipeline: it applies a force to the object's true root body (the simulated
world's side of the boundary) and reads the sequencer's status only to time the knock.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem

from relafford_drake.graph import Phase, SequencerStatus
from relafford_drake.scenes.scenario import Disturbance


def push_force(disturbance: Disturbance, mass: float, mu: float = 0.8) -> float:
    """Force magnitude (N) that overcomes friction and covers ``distance`` in ``duration``
    if unopposed (constant acceleration from rest)."""
    return mass * (mu * 9.81 + 4.0 * disturbance.distance / disturbance.duration**2)


def resolve(disturbance: Disturbance, seed: int) -> Disturbance:
    """``disturbance`` with its distance, turn and horizontal direction drawn from its ranges
    and ``seed`` when it is ``randomize``d (else as given, the direction made horizontal)."""
    d = disturbance
    direction = np.array([d.direction[0], d.direction[1], 0.0])
    if d.randomize:
        rng = np.random.default_rng([int(seed), 0xD157])  # its own stream: the scene is unchanged
        distance = float(rng.uniform(*d.distance_range))
        turn = float(rng.uniform(*d.turn_range_deg)) * float(rng.choice([-1.0, 1.0]))
        # Sideways to the robot (either side), turned up to 30° off that: pushed along the
        # robot's line of sight while held, the part drives into or out of the cup and the seal
        # tears in every variant (microwave seeds 30 and 31: grasp_lost in full, open-loop and
        # anchor-free alike), which would measure the cup, not the closed loop.
        angle = float(rng.choice([-1.0, 1.0])) * np.pi / 2 + float(rng.uniform(-1, 1)) * np.pi / 6
        direction = np.array([np.cos(angle), np.sin(angle), 0.0])
        d = dataclasses.replace(d, distance=distance, turn_deg=turn)
    if np.linalg.norm(direction) < 1e-9:  # a vertical push: keep it as given
        direction = np.asarray(d.direction, float)
    direction = direction / np.linalg.norm(direction)
    return dataclasses.replace(d, direction=[float(x) for x in direction])


# The movable base's PD drive: natural frequency (rad/s) and damping ratio.
BASE_OMEGA = 2.0 * np.pi * 4.0
BASE_ZETA = 1.0
# The base holds its end pose this long (s) after the move, then lets go (friction holds).
BASE_HOLD = 0.5


class Pusher(LeafSystem):
    """Disturbs the object's root body ``delay`` s into the execute phase (see Disturbance's
    ``mode``): a shove, or a movable base driven along a min-jerk move and turn.

    Evaluation, not pipeline: it reads the object's true pose and velocity (``body_poses``,
    ``body_spatial_velocities``) to drive the base.

    .. pydrake_system::

        name: Pusher
        input_ports:
        - sequencer_status
        - body_poses
        - body_spatial_velocities
        output_ports:
        - spatial_forces
    """

    def __init__(
        self,
        body_index,
        disturbance: Disturbance,
        mass: float,
        mu: float = 0.8,
        p_BoBcm_B=(0.0, 0.0, 0.0),
        I_zz: float = 0.1,
        seed: int = 0,
    ):
        super().__init__()
        self._body = body_index
        self._d = resolve(disturbance, seed)
        self._direction = np.asarray(self._d.direction, float)
        self._force = push_force(self._d, mass, mu)
        self._mass, self._I_zz = float(mass), float(I_zz)
        self._p_cm_B = np.asarray(p_BoBcm_B, float)
        self._status = self.DeclareAbstractInputPort(
            "sequencer_status", AbstractValue.Make(SequencerStatus())
        )
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()])
        )
        self._velocities = self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([SpatialVelocity()])
        )
        # Where the base started (centre of mass, yaw), captured when the move begins.
        self._start = self.DeclareAbstractState(AbstractValue.Make((None, 0.0)))
        self.DeclarePerStepUnrestrictedUpdateEvent(self._capture)
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc,
        )

    @property
    def disturbance(self) -> Disturbance:
        """The disturbance as applied (drawn from its ranges when randomized)."""
        return self._d

    def _tau(self, context) -> float | None:
        status: SequencerStatus = self._status.Eval(context)
        if status.phase != Phase.EXECUTE:
            return None
        return context.get_time() - status.t_phase - self._d.delay

    def _pose(self, context) -> tuple[np.ndarray, float, RigidTransform]:
        X_WB = self._poses.Eval(context)[int(self._body)]
        p_cm = X_WB @ self._p_cm_B
        R = X_WB.rotation().matrix()
        return p_cm, float(np.arctan2(R[1, 0], R[0, 0])), X_WB

    def _capture(self, context, state) -> None:
        start, _ = context.get_abstract_state(0).get_value()
        tau = self._tau(context)
        if self._d.mode == "base" and start is None and tau is not None and tau >= 0.0:
            p_cm, yaw, _ = self._pose(context)
            state.get_mutable_abstract_state(0).set_value((p_cm, yaw))

    def _calc(self, context, output) -> None:
        tau = self._tau(context)
        forces = []
        if tau is None or tau < 0.0:
            output.set_value(forces)
            return
        f = ExternallyAppliedSpatialForce()
        f.body_index = self._body
        if self._d.mode == "knock":
            if tau <= self._d.duration:
                f.p_BoBq_B = np.zeros(3)
                f.F_Bq_W = SpatialForce(np.zeros(3), self._force * self._direction)
                forces.append(f)
            output.set_value(forces)
            return
        start, yaw0 = context.get_abstract_state(0).get_value()
        T = self._d.duration
        if start is None or tau > T + BASE_HOLD:
            output.set_value(forces)
            return
        x = min(tau / T, 1.0)
        s = 10 * x**3 - 15 * x**4 + 6 * x**5
        ds = (30 * x**2 - 60 * x**3 + 30 * x**4) / T if tau < T else 0.0
        p_target = start + s * self._d.distance * self._direction
        v_target = ds * self._d.distance * self._direction
        yaw_target = yaw0 + s * np.radians(self._d.turn_deg)
        w_target = ds * np.radians(self._d.turn_deg)
        p_cm, yaw, X_WB = self._pose(context)
        V = self._velocities.Eval(context)[int(self._body)]
        w_W = V.rotational()
        v_cm = V.translational() + np.cross(w_W, X_WB.rotation().matrix() @ self._p_cm_B)
        kp, kd = BASE_OMEGA**2, 2.0 * BASE_ZETA * BASE_OMEGA
        e_p = p_target - p_cm
        e_v = v_target - v_cm
        e_p[2] = e_v[2] = 0.0  # the base moves in the table's plane
        e_yaw = (yaw_target - yaw + np.pi) % (2.0 * np.pi) - np.pi
        force = self._mass * (kp * e_p + kd * e_v)
        torque = np.array([0.0, 0.0, self._I_zz * (kp * e_yaw + kd * (w_target - w_W[2]))])
        f.p_BoBq_B = self._p_cm_B
        f.F_Bq_W = SpatialForce(torque, force)
        forces.append(f)
        output.set_value(forces)
