"""A procedurally generated microwave: body with a cavity, a hinged door, a vertical handle."""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from relafford_drake.graph import JointType
from relafford_drake.scenes.objects.base import (
    GeneratedObject,
    JointGroundTruth,
    place_facing_robot,
    register,
)
from relafford_drake.scenes.sdf import Joint, Link, Shape, feet, model_text

# Microwaves stand on a counter above the robot's base, where a Panda holding a 24 cm tool
# level can follow the door's arc without running into its joint limits.
COUNTER_HEIGHT = 0.40

_BODY_COLOURS = [(0.92, 0.92, 0.9, 1), (0.18, 0.18, 0.2, 1), (0.75, 0.76, 0.78, 1)]
_DOOR_COLOURS = [(0.08, 0.09, 0.1, 1), (0.25, 0.27, 0.3, 1), (0.85, 0.85, 0.83, 1)]
_HANDLE_COLOURS = [(0.8, 0.8, 0.82, 1), (0.1, 0.1, 0.1, 1), (0.6, 0.45, 0.3, 1)]


@register("microwave")
def make_microwave(rng: np.random.Generator) -> GeneratedObject:
    """Dimensions of common countertop microwaves (42–50 cm wide, 26–32 cm tall).

    Frame O: origin at the footprint centre on the table (the body stands on four feet),
    +x out of the front, +z up. The door
    hangs on a vertical hinge at the left or right front edge and opens outward to ≈115°.
    """
    W = rng.uniform(0.42, 0.50)
    D = rng.uniform(0.34, 0.40)
    H = rng.uniform(0.26, 0.32)
    t = 0.015
    f = 0.02  # feet height: the body's geometry starts this far above the table
    side = 1.0 if rng.uniform() < 0.5 else -1.0  # hinge at +y (robot's right) or -y
    gap = 0.003
    td = 0.022
    Wd, Hd = W - 0.004, H - 0.004
    bar_len = rng.uniform(0.5, 0.7) * Hd
    bar_inset = rng.uniform(0.035, 0.05)
    standoff = rng.uniform(0.025, 0.035)
    body_rgba = _BODY_COLOURS[rng.integers(len(_BODY_COLOURS))]
    door_rgba = _DOOR_COLOURS[rng.integers(len(_DOOR_COLOURS))]
    handle_rgba = _HANDLE_COLOURS[rng.integers(len(_HANDLE_COLOURS))]

    body = Link(
        "body",
        mass=11.0,
        inertia_size=(D, W, H),
        com=(0.0, 0.0, f + H / 2),
        shapes=[
            Shape("bottom", "box", (D, W, t), (0, 0, f + t / 2), rgba=body_rgba),
            Shape("top", "box", (D, W, t), (0, 0, f + H - t / 2), rgba=body_rgba),
            Shape("left", "box", (D, t, H - 2 * t), (0, W / 2 - t / 2, f + H / 2), rgba=body_rgba),
            Shape(
                "right", "box", (D, t, H - 2 * t), (0, -W / 2 + t / 2, f + H / 2), rgba=body_rgba
            ),
            Shape(
                "back",
                "box",
                (t, W - 2 * t, H - 2 * t),
                (-D / 2 + t / 2, 0, f + H / 2),
                rgba=body_rgba,
            ),
            Shape(
                "plate",
                "cylinder",
                (0.12, 0.006),
                (0.0, 0.0, f + t + 0.003),
                rgba=(0.85, 0.9, 0.9, 1),
                collision=False,
            ),
            *feet(D, W, radius=f / 2),
        ],
    )
    hinge = np.array([D / 2 + gap, side * W / 2, f + H / 2])
    door = Link(
        "door",
        mass=1.2,
        inertia_size=(td, Wd, Hd),
        xyz=tuple(hinge),
        shapes=[Shape("panel", "box", (td, Wd, Hd), (td / 2, -side * Wd / 2, 0), rgba=door_rgba)],
    )
    bar_x = td + standoff + 0.01
    bar_y = -side * (Wd - bar_inset)
    handle = Link(
        "handle",
        mass=0.12,
        inertia_size=(0.02, 0.022, bar_len),
        xyz=tuple(hinge + [bar_x, bar_y, 0.0]),
        shapes=[
            Shape("bar", "box", (0.02, 0.022, bar_len), rgba=handle_rgba),
            *[
                Shape(
                    f"standoff{i}",
                    "box",
                    (standoff + 0.002, 0.015, 0.015),
                    (-0.01 - standoff / 2, 0, s * (bar_len / 2 - 0.02)),
                    rgba=handle_rgba,
                )
                for i, s in enumerate((-1.0, 1.0))
            ],
        ],
    )
    upper = 2.0
    damping = float(rng.uniform(0.05, 0.2))
    joints = [
        Joint(
            "door_hinge",
            "revolute",
            "body",
            "door",
            axis=(0, 0, side),
            lower=0.0,
            upper=upper,
            damping=damping,
            effort=0.0,
        ),
        Joint("handle_weld", "fixed", "door", "handle"),
    ]
    name = "microwave"
    sdf = model_text(name, [body, door, handle], joints)
    # Grasp frame on the handle: at the bar's front face, z into the door, x up the bar.
    R_LG = RotationMatrix(np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], float))
    X_LG = RigidTransform(R_LG, [0.01, 0.0, 0.0])
    return GeneratedObject(
        category="microwave",
        model_name=name,
        sdf=sdf,
        root_link="body",
        parts={"microwave body": ("body",), "door": ("door",), "door handle": ("handle",)},
        primary="door handle",
        anchor="microwave body",
        joint=JointGroundTruth(
            name="door_hinge",
            joint=JointType.REVOLUTE,
            axis_O=np.array([0.0, 0.0, side]),
            point_O=hinge.copy(),
            lower=0.0,
            upper=upper,
            damping=damping,
        ),
        X_WO=place_facing_robot(rng, depth=D, distance=(0.62, 0.70), z=COUNTER_HEIGHT),
        footprint=(D, W),
        grasp_link="handle",
        X_LG=X_LG,
        params={
            "width": W,
            "depth": D,
            "height": H,
            "hinge_side": side,
            "q_open": float(rng.uniform(0.7, 1.1)),
        },
    )
