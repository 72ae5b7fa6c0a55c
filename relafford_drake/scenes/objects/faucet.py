"""A procedural deck-mounted faucet: base plate, column, spout, and a cross handle on top."""

from __future__ import annotations

import numpy as np

from relafford_drake.graph import JointType
from relafford_drake.scenes.objects._common import METALS, pick, top_face_grasp
from relafford_drake.scenes.objects.base import (
    GeneratedObject,
    JointGroundTruth,
    place_facing_robot,
    register,
)
from relafford_drake.scenes.sdf import Joint, Link, Shape, model_text

# The faucet is bolted to a sink deck (a counter block), so its base is welded.
COUNTER_HEIGHT = 0.15


@register("faucet")
def make_faucet(rng: np.random.Generator) -> GeneratedObject:
    """Column faucets 14–22 cm tall with a 12–18 cm spout towards the robot.

    The cross handle sits on the column's top and turns about the column's vertical axis, a
    quarter-turn valve: counter-clockwise seen from above (+z) opens, up to 90°.
    """
    hc = rng.uniform(0.14, 0.22)
    rc = rng.uniform(0.02, 0.026)
    ls = rng.uniform(0.12, 0.18)
    plate = (0.12, 0.16, 0.015)
    rgba = pick(rng, METALS)
    handle_rgba = pick(rng, METALS + [(0.8, 0.1, 0.1, 1), (0.1, 0.2, 0.8, 1)])
    damping = float(rng.uniform(0.03, 0.08))
    z_top = plate[2] + hc
    body = Link(
        "body",
        mass=1.5,
        inertia_size=plate[:2] + (hc,),
        com=(0, 0, z_top / 2),
        shapes=[
            Shape("plate", "box", plate, (0, 0, plate[2] / 2), rgba=rgba),
            Shape("column", "cylinder", (rc, hc), (0, 0, plate[2] + hc / 2), rgba=rgba),
            Shape("spout", "box", (ls, 0.024, 0.022), (ls / 2, 0, z_top - 0.04), rgba=rgba),
            Shape(
                "nozzle",
                "cylinder",
                (0.012, 0.04),
                (ls - 0.012, 0, z_top - 0.04 - 0.031),
                rgba=rgba,
            ),
        ],
    )
    hub_h, arm = 0.03, rng.uniform(0.035, 0.045)
    gap = 0.003
    axis_point = np.array([0.0, 0.0, z_top + gap])
    handle = Link(
        "handle",
        mass=0.1,
        inertia_size=(2 * arm, 2 * arm, hub_h),
        xyz=tuple(axis_point),
        com=(0, 0, hub_h / 2),
        shapes=[
            Shape("hub", "cylinder", (0.016, hub_h), (0, 0, hub_h / 2), rgba=handle_rgba),
            Shape("arm_x", "box", (2 * arm, 0.012, 0.012), (0, 0, hub_h - 0.008), rgba=handle_rgba),
            Shape("arm_y", "box", (0.012, 2 * arm, 0.012), (0, 0, hub_h - 0.008), rgba=handle_rgba),
        ],
    )
    upper = np.pi / 2
    joints = [Joint("handle_valve", "revolute", "body", "handle", (0, 0, 1), 0.0, upper, damping)]
    # The faucet's front is the spout's tip: place by it.
    X_WO = place_facing_robot(rng, depth=2 * ls, distance=(0.45, 0.52), z=COUNTER_HEIGHT)
    return GeneratedObject(
        category="faucet",
        model_name="faucet",
        sdf=model_text("faucet", [body, handle], joints),
        root_link="body",
        parts={"faucet body": ("body",), "handle": ("handle",)},
        primary="handle",
        anchor="faucet body",
        joint=JointGroundTruth(
            "handle_valve",
            JointType.REVOLUTE,
            np.array([0.0, 0.0, 1.0]),
            axis_point.copy(),
            0.0,
            upper,
            damping,
        ),
        X_WO=X_WO,
        fixed_base=True,
        footprint=(0.3, 0.3),
        grasp_link="handle",
        X_LG=top_face_grasp([0.0, 0.0, hub_h], long_axis="x"),
        params={"column_height": hc, "spout_length": ls, "q_open": float(rng.uniform(0.4, 1.2))},
    )
