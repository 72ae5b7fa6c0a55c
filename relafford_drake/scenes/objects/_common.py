"""Building blocks the procedural categories share: cabinet shells, bar handles, lids, states.

Conventions (as in ``microwave.py``): the object frame O has its origin at the footprint centre
on the support surface, +x out of the front (towards the robot once placed), +z up. Bodies stand
on four feet (``sdf.feet``) so contact is a stable support polygon, and every moving link keeps
a few millimetres of clearance from its parent at the start, so no collision pair overlaps.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from relafford_drake.scenes.sdf import Link, Shape, feet

# Suction gap between a moving link and its parent at the start (m).
GAP = 0.003

WHITE_GOODS = [(0.93, 0.93, 0.92, 1), (0.75, 0.76, 0.78, 1), (0.2, 0.2, 0.22, 1)]
WOODS = [(0.55, 0.38, 0.22, 1), (0.72, 0.58, 0.4, 1), (0.35, 0.24, 0.15, 1), (0.9, 0.88, 0.84, 1)]
METALS = [(0.8, 0.8, 0.82, 1), (0.12, 0.12, 0.12, 1), (0.65, 0.55, 0.35, 1)]
PLASTICS = [(0.15, 0.15, 0.17, 1), (0.6, 0.62, 0.65, 1), (0.85, 0.85, 0.87, 1), (0.2, 0.3, 0.5, 1)]


def pick(rng: np.random.Generator, colours: list) -> tuple:
    return tuple(colours[int(rng.integers(len(colours)))])


def initial_state(rng: np.random.Generator, p_open: float = 0.0) -> bool:
    """Whether the object starts open; drawn for every seed so that the stream stays fixed."""
    return bool(rng.uniform() < p_open)


def shell(
    D: float,
    W: float,
    H: float,
    t: float,
    f: float,
    rgba: tuple,
    name: str = "body",
    mass: float = 10.0,
    open_y: tuple[float, float] | None = None,
    shelves: tuple[float, ...] = (),
    extra: list[Shape] | None = None,
) -> Link:
    """A box open at the front (+x): bottom, top, two sides and a back, on four feet.

    ``f`` is the feet height: the walls start that far above the support. ``open_y`` limits
    the opening to a y interval (the rest of the front is a solid panel, e.g. an oven's
    controls); ``shelves`` are heights (from the bottom of the walls) of inner shelves.
    """
    inner_h = H - 2 * t
    shapes = [
        Shape("bottom", "box", (D, W, t), (0, 0, f + t / 2), rgba=rgba),
        Shape("top", "box", (D, W, t), (0, 0, f + H - t / 2), rgba=rgba),
        Shape("left", "box", (D, t, inner_h), (0, W / 2 - t / 2, f + H / 2), rgba=rgba),
        Shape("right", "box", (D, t, inner_h), (0, -W / 2 + t / 2, f + H / 2), rgba=rgba),
        Shape("back", "box", (t, W - 2 * t, inner_h), (-D / 2 + t / 2, 0, f + H / 2), rgba=rgba),
    ]
    if open_y is not None:
        lo, hi = open_y
        for k, (a, b) in enumerate(((-W / 2 + t, lo), (hi, W / 2 - t))):
            if b - a > 1e-3:
                shapes.append(
                    Shape(
                        f"front_panel{k}",
                        "box",
                        (t, b - a, inner_h),
                        (D / 2 - t / 2, (a + b) / 2, f + H / 2),
                        rgba=rgba,
                    )
                )
    for k, z in enumerate(shelves):
        shapes.append(
            Shape(
                f"shelf{k}",
                "box",
                (D - 2 * t - 0.01, W - 2 * t - 0.004, 0.012),
                (0.005, 0, f + z),
                rgba=rgba,
            )
        )
    shapes.extend(extra or [])
    shapes.extend(feet(D, W, radius=f / 2))
    return Link(name, mass=mass, inertia_size=(D, W, H), com=(0.0, 0.0, f + H / 2), shapes=shapes)


def bar_handle(
    name: str,
    length: float,
    standoff: float,
    xyz: tuple,
    rgba: tuple,
    horizontal: bool = False,
    mass: float = 0.12,
) -> tuple[Link, RigidTransform]:
    """A bar handle on a face whose outward normal is +x, and its nominal suction grasp frame.

    The link frame is at the bar's centre; the bar runs along z (``horizontal``: along y) and
    two posts of length ``standoff`` carry it from the face (at x = −standoff − 0.01). The grasp
    frame G lies on the bar's front face: z into the part (−x), x along the bar.
    """
    rpy = (np.pi / 2, 0.0, 0.0) if horizontal else (0.0, 0.0, 0.0)
    shapes = [Shape("bar", "box", (0.02, 0.022, length), rgba=rgba)]
    for i, s in enumerate((-1.0, 1.0)):
        shapes.append(
            Shape(
                f"post{i}",
                "box",
                (standoff + 0.002, 0.015, 0.015),
                (-0.01 - standoff / 2, 0, s * (length / 2 - 0.02)),
                rgba=rgba,
            )
        )
    link = Link(
        name, mass=mass, inertia_size=(0.02, 0.022, length), xyz=xyz, rpy=rpy, shapes=shapes
    )
    R_LG = RotationMatrix(np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], float))
    return link, RigidTransform(R_LG, [0.01, 0.0, 0.0])


def top_face_grasp(centre_L, long_axis: str = "y") -> RigidTransform:
    """Grasp frame on an upward face at ``centre_L``: z down into the part, x along the axis."""
    x = {"x": [1.0, 0.0, 0.0], "y": [0.0, 1.0, 0.0]}[long_axis]
    z = np.array([0.0, 0.0, -1.0])
    y = np.cross(z, x)
    return RigidTransform(RotationMatrix(np.column_stack([x, y, z])), np.asarray(centre_L, float))


def front_face_grasp(centre_L, long_axis: str = "z") -> RigidTransform:
    """Grasp frame on a face whose outward normal is +x: z = −x, x along ``long_axis``."""
    x = {"y": [0.0, 1.0, 0.0], "z": [0.0, 0.0, 1.0]}[long_axis]
    z = np.array([-1.0, 0.0, 0.0])
    y = np.cross(z, x)
    return RigidTransform(RotationMatrix(np.column_stack([x, y, z])), np.asarray(centre_L, float))


def vertical_door(
    D: float,
    W: float,
    H: float,
    f: float,
    side: float,
    td: float,
    rgba: tuple,
    mass: float,
    extra: list[Shape] | None = None,
) -> tuple[Link, np.ndarray]:
    """A door covering the front of a ``shell`` on a vertical hinge at ``side`` (±1: +y or −y).

    The link frame is on the hinge line at mid-height; rotating about (0, 0, ``side``) by a
    positive angle swings the door out. Returns the link and the hinge point in O.
    """
    Wd, Hd = W - 0.004, H - 0.004
    hinge = np.array([D / 2 + GAP, side * W / 2, f + H / 2])
    shapes = [Shape("panel", "box", (td, Wd, Hd), (td / 2, -side * Wd / 2, 0), rgba=rgba)]
    door = Link(
        "door",
        mass=mass,
        inertia_size=(td, Wd, Hd),
        xyz=tuple(hinge),
        com=(td / 2, -side * Wd / 2, 0),
        shapes=shapes + (extra or []),
    )
    return door, hinge


# A drop-down door's hinge holds this many times the door's largest gravity torque, as the
# spring-balanced hinges of real ovens and dishwashers hold the door wherever it is left.
DROP_DOOR_HOLD = 1.25


def drop_door_holding(door_mass: float, height: float, handle_mass: float) -> float:
    """The holding torque (N·m) of a drop-down door's hinge: ``DROP_DOOR_HOLD`` times the
    gravity torque of the door lying flat (its centre of mass ``height``/2 from the hinge,
    the handle's near its top edge)."""
    return DROP_DOOR_HOLD * 9.81 * (door_mass * height / 2 + handle_mass * height)


def bottom_door(
    D: float,
    width: float,
    y_centre: float,
    height: float,
    z_bottom: float,
    td: float,
    rgba: tuple,
    mass: float,
    extra: list[Shape] | None = None,
) -> tuple[Link, np.ndarray]:
    """A drop-down door (oven, dishwasher) on a horizontal hinge along y at its outer bottom edge.

    The hinge sits on the door's outer face, so the door's centre of mass lies behind it and
    gravity holds a closed door against its lower limit; rotating about +y opens it outward
    and down. The link frame is on the hinge line. Returns the link and the hinge point in O.
    """
    hinge = np.array([D / 2 + GAP + td, y_centre, z_bottom])
    door = Link(
        "door",
        mass=mass,
        inertia_size=(td, width, height),
        xyz=tuple(hinge),
        com=(-td / 2, 0, height / 2),
        shapes=[Shape("panel", "box", (td, width, height), (-td / 2, 0, height / 2), rgba=rgba)]
        + (extra or []),
    )
    return door, hinge


def hinged_door_object(
    category: str,
    body: Link,
    door: Link,
    handle: Link,
    X_LG: RigidTransform,
    axis_O: tuple,
    hinge: np.ndarray,
    upper: float,
    damping: float,
    X_WO: RigidTransform,
    footprint: tuple[float, float],
    params: dict,
    holding: float = 0.0,
):
    """A body with a door on a revolute hinge (``axis_O`` through ``hinge``, opening in
    [0, ``upper``]) and a bar handle welded to the door: the cabinet, refrigerator, safe, oven
    and dishwasher all are this, with their own shells, doors and placements. ``holding`` > 0
    makes the hinge hold that much torque (N·m) wherever the door is left."""
    from relafford_drake.graph import JointType
    from relafford_drake.scenes.objects.base import GeneratedObject, JointGroundTruth
    from relafford_drake.scenes.sdf import Joint, model_text

    joints = [
        Joint(
            "door_hinge", "revolute", "body", "door", axis_O, 0.0, upper, damping, holding=holding
        ),
        Joint("handle_weld", "fixed", "door", "handle"),
    ]
    return GeneratedObject(
        category=category,
        model_name=category,
        sdf=model_text(category, [body, door, handle], joints),
        root_link="body",
        parts={f"{category} body": ("body",), "door": ("door",), "door handle": ("handle",)},
        primary="door handle",
        anchor=f"{category} body",
        joint=JointGroundTruth(
            "door_hinge",
            JointType.REVOLUTE,
            np.array(axis_O, float),
            hinge.copy(),
            0.0,
            upper,
            damping,
        ),
        X_WO=X_WO,
        footprint=footprint,
        grasp_link="handle",
        X_LG=X_LG,
        params=params,
    )


def drawer_object(
    category: str,
    model_name: str,
    body: Link,
    anchor: str,
    drawer: Link,
    handle: Link,
    X_LG: RigidTransform,
    origin: np.ndarray,
    upper: float,
    damping: float,
    X_WO: RigidTransform,
    footprint: tuple[float, float],
    params: dict,
):
    """A body (part name ``anchor``) with a drawer sliding out along +x from ``origin`` over
    [0, ``upper``] and a bar handle welded to it: the cabinet drawer and the side table."""
    from relafford_drake.graph import JointType
    from relafford_drake.scenes.objects.base import GeneratedObject, JointGroundTruth
    from relafford_drake.scenes.sdf import Joint, model_text

    joints = [
        Joint("drawer_slide", "prismatic", body.name, "drawer", (1, 0, 0), 0.0, upper, damping),
        Joint("handle_weld", "fixed", "drawer", "handle"),
    ]
    return GeneratedObject(
        category=category,
        model_name=model_name,
        sdf=model_text(model_name, [body, drawer, handle], joints),
        root_link=body.name,
        parts={anchor: (body.name,), "drawer": ("drawer",), "drawer handle": ("handle",)},
        primary="drawer handle",
        anchor=anchor,
        joint=JointGroundTruth(
            "drawer_slide",
            JointType.PRISMATIC,
            np.array([1.0, 0, 0]),
            origin.copy(),
            0.0,
            upper,
            damping,
        ),
        X_WO=X_WO,
        footprint=footprint,
        grasp_link="handle",
        X_LG=X_LG,
        params=params,
    )


def lid_object(
    category: str,
    body: Link,
    anchor: str,
    lid: Link,
    primary: str,
    joint_name: str,
    hinge: np.ndarray,
    upper: float,
    damping: float,
    X_WO: RigidTransform,
    footprint: tuple[float, float],
    X_LG: RigidTransform,
    params: dict,
    extra_links: tuple = (),
    extra_joints: tuple = (),
    extra_parts: dict | None = None,
    holding: float = 0.0,
):
    """A body (part ``anchor``) with a lid or screen (part ``primary``) hinged along −y at
    ``hinge`` on its back edge, opening upwards over [0, ``upper``], grasped on its top face:
    the box, the laptop and the toilet (whose seat is an extra link). ``holding`` > 0 makes
    it a friction hinge that holds that much torque (N·m) wherever it is left."""
    from relafford_drake.graph import JointType
    from relafford_drake.scenes.objects.base import GeneratedObject, JointGroundTruth
    from relafford_drake.scenes.sdf import Joint, model_text

    joints = [
        *extra_joints,
        Joint(
            joint_name,
            "revolute",
            body.name,
            lid.name,
            (0, -1, 0),
            0.0,
            upper,
            damping,
            holding=holding,
        ),
    ]
    return GeneratedObject(
        category=category,
        model_name=category,
        sdf=model_text(category, [body, *extra_links, lid], joints),
        root_link=body.name,
        parts={anchor: (body.name,), **(extra_parts or {}), primary: (lid.name,)},
        primary=primary,
        anchor=anchor,
        joint=JointGroundTruth(
            joint_name,
            JointType.REVOLUTE,
            np.array([0.0, -1.0, 0.0]),
            hinge.copy(),
            0.0,
            upper,
            damping,
        ),
        X_WO=X_WO,
        footprint=footprint,
        grasp_link=lid.name,
        X_LG=X_LG,
        params=params,
    )
