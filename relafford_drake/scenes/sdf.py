"""Small builders for the SDFormat text of procedurally generated models.

Every procedural object is written as SDF 1.9 text: links made of boxes and cylinders, each with
a visual and (optionally) a collision element, box inertias computed from mass and size, and
joints with limits and damping. Primitive collision shapes keep Drake's contact stable.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def _fmt(values) -> str:
    return " ".join(f"{float(v):.6g}" for v in values)


def pose_text(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> str:
    return f"<pose>{_fmt(xyz)} {_fmt(rpy)}</pose>"


def box_inertia(mass: float, size) -> tuple[float, float, float]:
    x, y, z = size
    return (
        mass * (y * y + z * z) / 12.0,
        mass * (x * x + z * z) / 12.0,
        mass * (x * x + y * y) / 12.0,
    )


# A holding joint's friction sticks below this speed (rad/s or m/s).
STICK_SPEED = 1e-4


@dataclass
class Shape:
    """A box (``size`` = full extents), cylinder (``size`` = (radius, length)) or sphere
    (``size`` = (radius,)) in a link. ``stiffness`` is Drake's point-contact stiffness (N/m)."""

    name: str
    kind: str
    size: tuple
    xyz: tuple = (0.0, 0.0, 0.0)
    rpy: tuple = (0.0, 0.0, 0.0)
    rgba: tuple = (0.7, 0.7, 0.7, 1.0)
    collision: bool = True
    mu: float = 0.8
    stiffness: float = 2.0e5
    # Hydroelastic contact: "" (point contact), "rigid", or "compliant" with the modulus (Pa).
    hydroelastic: str = ""
    hydroelastic_modulus: float = 1.0e7

    def geometry(self) -> str:
        if self.kind == "box":
            return f"<geometry><box><size>{_fmt(self.size)}</size></box></geometry>"
        if self.kind == "cylinder":
            r, length = self.size
            return (
                f"<geometry><cylinder><radius>{r:.6g}</radius>"
                f"<length>{length:.6g}</length></cylinder></geometry>"
            )
        if self.kind == "sphere":
            return f"<geometry><sphere><radius>{self.size[0]:.6g}</radius></sphere></geometry>"
        raise ValueError(f"unknown shape kind {self.kind!r}")

    def text(self) -> str:
        out = (
            f'<visual name="{self.name}_visual">{pose_text(self.xyz, self.rpy)}{self.geometry()}'
            f"<material><diffuse>{_fmt(self.rgba)}</diffuse></material></visual>"
        )
        if self.collision:
            out += (
                f'<collision name="{self.name}_collision">{pose_text(self.xyz, self.rpy)}'
                f"{self.geometry()}<drake:proximity_properties>"
                f"<drake:mu_dynamic>{self.mu:.3g}</drake:mu_dynamic>"
                f"<drake:mu_static>{self.mu:.3g}</drake:mu_static>"
                f"<drake:point_contact_stiffness>{self.stiffness:.6g}"
                "</drake:point_contact_stiffness>"
                "<drake:hunt_crossley_dissipation>10</drake:hunt_crossley_dissipation>"
                f"{self._hydroelastic()}</drake:proximity_properties></collision>"
            )
        return out

    def _hydroelastic(self) -> str:
        if self.hydroelastic == "rigid":
            return "<drake:rigid_hydroelastic/>"
        if self.hydroelastic == "compliant":
            return (
                "<drake:compliant_hydroelastic/><drake:hydroelastic_modulus>"
                f"{self.hydroelastic_modulus:.6g}</drake:hydroelastic_modulus>"
            )
        if self.hydroelastic:
            raise ValueError(f"unknown hydroelastic kind {self.hydroelastic!r}")
        return ""


@dataclass
class Link:
    """A rigid link: pose in the model frame, mass spread as one box inertia, and shapes."""

    name: str
    mass: float
    inertia_size: tuple
    xyz: tuple = (0.0, 0.0, 0.0)
    rpy: tuple = (0.0, 0.0, 0.0)
    com: tuple = (0.0, 0.0, 0.0)
    shapes: list[Shape] = field(default_factory=list)

    def text(self) -> str:
        ixx, iyy, izz = box_inertia(self.mass, self.inertia_size)
        return (
            f'<link name="{self.name}">{pose_text(self.xyz, self.rpy)}'
            f"<inertial>{pose_text(self.com)}<mass>{self.mass:.6g}</mass>"
            f"<inertia><ixx>{ixx:.6g}</ixx><iyy>{iyy:.6g}</iyy><izz>{izz:.6g}</izz>"
            "<ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>"
            + "".join(s.text() for s in self.shapes)
            + "</link>"
        )


@dataclass
class Joint:
    """A joint between two links; ``xyz``/``axis`` are in the child link's frame."""

    name: str
    kind: str  # revolute, prismatic, fixed
    parent: str
    child: str
    axis: tuple = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0
    damping: float = 0.0
    friction: float = 0.0
    effort: float = 0.0
    xyz: tuple = (0.0, 0.0, 0.0)
    # Coulomb friction (N·m or N) that holds the joint wherever it is left, like a laptop's
    # friction hinge. Drake's plant ignores <friction>, so, as for PartNet joints
    # (scenes/partnet.py), it is a PD actuator with gains (0, holding / STICK_SPEED) whose
    # effort limit is ``holding``; the station arms it with a zero desired velocity.
    holding: float = 0.0

    def text(self) -> str:
        out = (
            f'<joint name="{self.name}" type="{self.kind}">{pose_text(self.xyz)}'
            f"<parent>{self.parent}</parent><child>{self.child}</child>"
        )
        if self.kind != "fixed":
            axis = np.asarray(self.axis, float)
            axis = axis / np.linalg.norm(axis)
            effort = self.holding if self.holding > 0 else self.effort
            out += (
                f"<axis><xyz>{_fmt(axis)}</xyz><limit><lower>{self.lower:.6g}</lower>"
                f"<upper>{self.upper:.6g}</upper><effort>{effort:.6g}</effort></limit>"
                f"<dynamics><damping>{self.damping:.6g}</damping>"
                f"<friction>{self.friction:.6g}</friction></dynamics></axis>"
            )
            if self.holding > 0:
                out += f'<drake:controller_gains p="0" d="{self.holding / STICK_SPEED:.6g}"/>'
        return out + "</joint>"


def feet(length: float, width: float, radius: float = 0.01, inset: float = 0.03) -> list[Shape]:
    """Four contact spheres under a footprint centred at the origin, touching z = 0.

    Box-on-box point contact yields a single contact point and lets objects rock; four feet
    give a stable support polygon.
    """
    return [
        Shape(
            f"foot{i}",
            "sphere",
            (radius,),
            (sx * (length / 2 - inset), sy * (width / 2 - inset), radius),
            rgba=(0.1, 0.1, 0.1, 1.0),
            stiffness=1.0e6,
        )
        for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1)))
    ]


def model_text(name: str, links: list[Link], joints: list[Joint], static: bool = False) -> str:
    """The full SDF document of one model."""
    return (
        '<?xml version="1.0"?>\n<sdf version="1.9" xmlns:drake="http://drake.mit.edu">'
        f'<model name="{name}"><static>{"true" if static else "false"}</static>'
        + "".join(link.text() for link in links)
        + "".join(j.text() for j in joints)
        + "</model></sdf>\n"
    )
