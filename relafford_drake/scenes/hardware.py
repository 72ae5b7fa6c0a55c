"""Simulated robot hardware inside the station: gravity compensation and the suction cup.

Part of the simulated world, not of the pipeline: the suction cup's physics reads the bodies'
true poses (as the real cup "knows" where it touches), and the pipeline sees only its vacuum
output, as a real robot sees its vacuum sensor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.plant import ExternallyAppliedSpatialForce, MultibodyPlant
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import LeafSystem

from relafford_drake.graph import SharedWhenCopied
from relafford_drake.kinematics.se3 import cross3, so3_log
from relafford_drake.scenes.scenario import SuctionConfig


def GravityCompensation(robot: MultibodyPlant) -> InverseDynamics:
    """τ = −τ_g(q) from the robot's own model (``robot``: the controller's plant, arm and end
    effector alone), added to the PD actuators' torques: Drake's ``InverseDynamics`` in its
    gravity-compensation mode, so the term evaluated at every physics step stays in C++
    (input ``estimated_state`` [q; v], output ``generalized_force``; the robot plant has no
    actuators of its own, so its generalized forces are the station's actuation, in order)."""
    system = InverseDynamics(robot, InverseDynamics.InverseDynamicsMode.kGravityCompensation)
    system.robot_plant = robot  # InverseDynamics keeps a bare pointer: keep the plant alive
    return system


@dataclass(frozen=True)
class SuctionState(SharedWhenCopied):
    """The cup's seal: the part's pose in the tip frame T captured when it sealed."""

    sealed: bool = False
    X_TP: RigidTransform | None = None
    # The body sealed on (its index), while sealed.
    body: int | None = None
    # Set when the seal tore off under load; cleared when the command goes off.
    detached: bool = False


@dataclass(frozen=True)
class SealableBody:
    """A body the cup can seal on: its convex hulls' facet planes in its frame (outward unit
    normals N (m, 3), offsets d (m,), N·p + d ≤ 0 inside), a sphere around them (centre in
    the body frame, radius) that bounds where it can be touched, and the bellows' gains that
    stay stable on it (scenes/station.py: ``stable_suction_config``)."""

    body: int
    faces: tuple
    centre: np.ndarray
    radius: float
    params: SuctionConfig


def seal_contact(
    X_WT: RigidTransform,
    X_WP: RigidTransform,
    faces,
    max_distance: float,
    max_tilt: float,
    max_depth: float = 0.0,
    inside_tolerance: float = 0.002,
) -> tuple[bool, float] | None:
    """Where the cup tip T meets the part P: (pressed in, distance m), or None where it
    touches no face square enough to seal.

    ``faces``: per convex hull of the part, its facets in P (outward unit normals N (m, 3),
    offsets d (m,) with N·p + d ≤ 0 inside). The tip touches a hull when it is within
    ``max_distance`` of a facet plane, the foot of the tip on that plane lies on the hull
    (within ``inside_tolerance``), and the cup axis is within ``max_tilt`` of that facet's
    inward normal.

    Any facet qualifies, not only the nearest plane: a compliant lip pressed a millimetre into
    a face near its edge is closer to the side face's plane than to the face it presses on
    (both within a millimetre), and it is still square on, and touching, the face it pressed.
    The foot test keeps it honest: a tip beyond an edge has its foot off the hull.

    A tip inside a hull, up to ``max_depth`` behind a facet square to the cup, is pressed into
    that face (``pressed in`` true): the cup's contact is compliant, and a hard press can sink
    the tip through a thin part (a laptop's screen, before the cup's disc collided it went
    right through), where a real lip meets its face and seals there, not on what lies behind."""
    X_PT = X_WP.inverse() @ X_WT
    p = X_PT.translation()
    z = X_PT.rotation().matrix()[:, 2]
    cos_tilt = np.cos(max_tilt)
    best = None
    for N, d in faces:
        s = N @ p + d
        inside = bool(np.max(s) < 0.0)
        low = -max(max_depth, max_distance) if inside else -max_distance
        for k in np.flatnonzero((s >= low) & (s <= max_distance) & (-(N @ z) >= cos_tilt)):
            foot = p - s[k] * N[k]
            if np.max(N @ foot + d) > inside_tolerance:
                continue
            found = (inside and s[k] < -max_distance, float(abs(s[k])))
            if best is None or (not found[0], found[1]) < (not best[0], best[1]):
                best = found
    return best


def seal_gap(
    X_WT: RigidTransform,
    X_WP: RigidTransform,
    faces,
    max_distance: float,
    max_tilt: float,
    inside_tolerance: float = 0.002,
) -> float | None:
    """How far (m) the cup tip T is from the face of the part P it would seal on, or None
    where it touches no face square enough to seal (:func:`seal_contact` without pressing)."""
    found = seal_contact(X_WT, X_WP, faces, max_distance, max_tilt, 0.0, inside_tolerance)
    return None if found is None else found[1]


def can_seal_on_faces(
    X_WT: RigidTransform,
    X_WP: RigidTransform,
    faces,
    max_distance: float,
    max_tilt: float,
    inside_tolerance: float = 0.002,
) -> bool:
    """Whether the cup tip T touches the part P, square to the surface there (:func:`seal_gap`)."""
    return seal_gap(X_WT, X_WP, faces, max_distance, max_tilt, inside_tolerance) is not None


def suction_wrench(
    X_WT: RigidTransform,
    V_WT: np.ndarray,
    X_WP: RigidTransform,
    V_WP: np.ndarray,
    X_TP: RigidTransform,
    params: SuctionConfig,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Force and torque (world) on the part at the tip point, and that point in W.

    The spring pulls the part's material point that sealed at the tip back to the tip and its
    orientation back to the sealed one; ``V_W*`` are spatial velocities (ω, v) of the cup tip
    frame's body and the part, at their body origins, and are shifted to the tip point.
    """
    p_Q = X_WT.translation()  # the tip point, on the cup
    p_PQ = X_TP.inverse().translation()  # the sealed material point, in the part frame
    p_Qpart = X_WP @ p_PQ
    w_T, v_T = V_WT[:3], V_WT[3:]
    w_P, v_P = V_WP[:3], V_WP[3:]
    v_Qcup = v_T  # V_WT is already the tip frame's velocity
    v_Qpart = v_P + cross3(w_P, p_Qpart - X_WP.translation())
    f = params.k * (p_Q - p_Qpart) + params.d * (v_Qcup - v_Qpart)
    R_des = X_WT.rotation().matrix() @ X_TP.rotation().matrix()
    r = so3_log(R_des @ X_WP.rotation().matrix().T)
    tau = params.k_rot * r + params.d_rot * (w_T - w_P)
    return f, tau, p_Qpart


class SuctionCup(LeafSystem):
    """The simulated suction cup and its vacuum switch.

    Seals when commanded on with its lip on a surface: within ``contact_distance`` of a facet of
    a body's convex hulls, square within ``max_tilt_deg`` to the facet it touches, anywhere on
    the body and at any roll. Like a real cup it seals on whatever it touches: the part the
    pipeline meant, the body that part hinges on, another door, a distractor, the table
    (``sealable``: every body of the world but the robot's own, scenes/station.py). Where
    several are touched, on the nearest; a face the tip was pressed into before any other
    (``seal_contact``). It captures that body's pose in the
    tip frame at that instant, the contact pose; then a stiff spring-damper (the cup's bellows),
    with the gains that are stable for that body, holds it there, with equal and opposite
    wrenches on cup and body, until the command goes off or the pull exceeds ``max_force`` (the
    seal tears: vacuum drops). Modelling the seal as a compliant wrench rather than a weld
    constraint means no snap when the cup seals a few millimetres off where the planner aimed.
    Nothing tells the pipeline which body it sealed on: a grasp on the wrong part is found, as
    on a robot, from what the camera sees move (systems/pose_tracker.py).

    This is hardware simulation: it reads the bodies' true poses and velocities. The pipeline
    sees only ``vacuum``.

    ``spatial_forces`` carries the cup's wrenches followed by whatever arrives on
    ``other_forces`` (the disturbance harness's; unconnected, none), so the plant's one
    applied-force input is fed by this system alone: a separate concatenating LeafSystem cost
    a Python call at every physics step.

    .. pydrake_system::

        name: SuctionCup
        input_ports:
        - command
        - body_poses
        - body_spatial_velocities
        - other_forces
        output_ports:
        - vacuum
        - spatial_forces
    """

    def __init__(
        self,
        cup_body_index,
        X_CupTip: RigidTransform,
        sealable,
        period: float,
        params: SuctionConfig | None = None,
    ):
        super().__init__()
        # The bodies it may seal on (SealableBody), each with its facets and its own gains.
        self._sealable = [b for b in sealable if len(b.faces)]
        self._cup = cup_body_index
        self._X_CupTip = X_CupTip
        self._params = params or SuctionConfig()
        self._gains = {b.body: b.params for b in self._sealable}
        self._max_tilt = np.radians(self._params.max_tilt_deg)
        self._command = self.DeclareVectorInputPort("command", 1)
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()])
        )
        self._velocities = self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([SpatialVelocity()])
        )
        self._others = self.DeclareAbstractInputPort(
            "other_forces", AbstractValue.Make([ExternallyAppliedSpatialForce()])
        )
        self._state = self.DeclareAbstractState(AbstractValue.Make(SuctionState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)  # for unit tests
        state_only = {self.abstract_state_ticket(self._state)}
        self.DeclareVectorOutputPort(
            "vacuum", 1, self._calc_vacuum, prerequisites_of_calc=state_only
        )
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_forces,
        )

    @property
    def sealable_bodies(self) -> list[int]:
        """The bodies the cup can seal on (their indices)."""
        return [b.body for b in self._sealable]

    def gains(self, body: int) -> SuctionConfig:
        """The bellows' gains while sealed on ``body``."""
        return self._gains.get(int(body), self._params)

    def state(self, context) -> SuctionState:
        return context.get_abstract_state(self._state).get_value()

    def _tip_and_part(self, context, body: int):
        poses = self._poses.Eval(context)
        velocities = self._velocities.Eval(context)
        X_WCup = poses[int(self._cup)]
        X_WT = X_WCup @ self._X_CupTip
        V_Cup = velocities[int(self._cup)]
        # Shift the cup's spatial velocity from its origin to the tip point.
        w = V_Cup.rotational()
        v_T = V_Cup.translational() + cross3(w, X_WT.translation() - X_WCup.translation())
        V_P = velocities[body]
        return (
            X_WT,
            np.concatenate([w, v_T]),
            poses[body],
            np.concatenate([V_P.rotational(), V_P.translational()]),
        )

    def _update(self, context, state) -> None:
        current = self.state(context)
        on = self._command.Eval(context)[0] > 0.5
        new = current
        if not on:
            new = SuctionState()
        elif current.sealed:
            f, _, _ = suction_wrench(
                *self._tip_and_part(context, current.body),
                current.X_TP,
                self.gains(current.body),
            )
            if np.linalg.norm(f) > self._params.max_force:
                new = SuctionState(detached=True)
        elif not current.detached:
            poses = self._poses.Eval(context)
            X_WT = poses[int(self._cup)] @ self._X_CupTip
            p_WT = X_WT.translation()
            reach = self._params.contact_distance
            best, nearest = None, (True, np.inf)
            for b in self._sealable:
                X_WB = poses[b.body]
                if np.linalg.norm(X_WB @ b.centre - p_WT) > b.radius + reach:
                    continue  # nowhere near this body
                found = seal_contact(
                    X_WT, X_WB, b.faces, reach, self._max_tilt, self._params.max_press_depth
                )
                # A face the lip was pushed through comes first, then the nearest touched.
                if found is not None and (not found[0], found[1]) < nearest:
                    best, nearest = b.body, (not found[0], found[1])
            if best is not None:
                new = SuctionState(sealed=True, X_TP=X_WT.inverse() @ poses[best], body=best)
        if new is not current:
            state.get_mutable_abstract_state(self._state).set_value(new)

    def _calc_vacuum(self, context, output) -> None:
        output.SetAtIndex(0, 1.0 if self.state(context).sealed else 0.0)

    def _calc_forces(self, context, output) -> None:
        s = self.state(context)
        others = self._others.Eval(context) if self._others.HasValue(context) else []
        if not s.sealed:
            output.set_value(list(others))
            return
        X_WT, V_T, X_WP, V_P = self._tip_and_part(context, s.body)
        f, tau, p_WQ = suction_wrench(X_WT, V_T, X_WP, V_P, s.X_TP, self.gains(s.body))
        poses = self._poses.Eval(context)
        on_part = ExternallyAppliedSpatialForce()
        on_part.body_index = BodyIndex(s.body)
        on_part.p_BoBq_B = X_WP.inverse() @ p_WQ
        on_part.F_Bq_W = SpatialForce(tau, f)
        on_cup = ExternallyAppliedSpatialForce()
        on_cup.body_index = self._cup
        on_cup.p_BoBq_B = poses[int(self._cup)].inverse() @ p_WQ
        on_cup.F_Bq_W = SpatialForce(-tau, -f)
        output.set_value([on_part, on_cup, *others])
