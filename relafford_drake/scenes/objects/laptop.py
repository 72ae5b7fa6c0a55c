"""A procedural laptop: a thin base with a keyboard and a screen lid hinged along its back edge."""

from __future__ import annotations

import numpy as np

from relafford_drake.scenes.objects._common import (
    GAP,
    PLASTICS,
    lid_object,
    pick,
    top_face_grasp,
)
from relafford_drake.scenes.objects.base import (
    GeneratedObject,
    place_facing_robot,
    register,
)
from relafford_drake.scenes.sdf import Link, Shape, feet

# Laptops sit on a desk riser so the Panda's suction tool meets the closed lid from above.
COUNTER_HEIGHT = 0.15
# The screen's friction hinge holds this many times the screen's largest gravity torque.
HINGE_HOLD = 1.5


@register("laptop")
def make_laptop(rng: np.random.Generator) -> GeneratedObject:
    """13–16 inch laptops: base 30–38 × 21–26 cm, 1.5–2 cm thick; the lid is 0.6–0.8 cm.

    The lid is hinged along the base's back edge and starts closed; it is 0.5–1.2 cm shorter
    than the base at the front (the finger lip of real laptops). Opening lifts its front edge,
    to 135°, beyond vertical, where gravity rests it on its limit (the open state). The
    hinge is a friction hinge, as on real laptops: it holds the screen at any angle, with
    ``HINGE_HOLD`` times the screen's largest gravity torque.
    """
    W = rng.uniform(0.30, 0.38)
    D = rng.uniform(0.21, 0.26)
    hb = rng.uniform(0.015, 0.02)
    hs = rng.uniform(0.006, 0.008)
    lip = rng.uniform(0.005, 0.012)
    f = 0.004
    shell_rgba = pick(rng, PLASTICS)
    damping = float(rng.uniform(0.05, 0.15))
    screen_mass = 0.5

    base = Link(
        "base",
        mass=1.2,
        inertia_size=(D, W, hb),
        com=(0, 0, f + hb / 2),
        shapes=[
            Shape("chassis", "box", (D, W, hb), (0, 0, f + hb / 2), rgba=shell_rgba),
            Shape(
                "keyboard",
                "box",
                (0.45 * D, 0.85 * W, 0.001),
                (0.08 * D, 0, f + hb + 0.0002),
                rgba=(0.05, 0.05, 0.05, 1),
                collision=False,
            ),
            *feet(D, W, radius=f / 2, inset=0.02),
        ],
    )
    Ds = D - lip
    hinge = np.array([-D / 2, 0.0, f + hb + GAP + hs / 2])
    screen = Link(
        "screen",
        mass=screen_mass,
        inertia_size=(Ds, W, hs),
        xyz=tuple(hinge),
        com=(Ds / 2, 0, 0),
        shapes=[
            Shape("lid", "box", (Ds, W, hs), (Ds / 2, 0, 0), rgba=shell_rgba),
            Shape(
                "display",
                "box",
                (Ds - 0.02, W - 0.02, 0.001),
                (Ds / 2, 0, -hs / 2 - 0.0002),
                rgba=(0.02, 0.02, 0.05, 1),
                collision=False,
            ),
        ],
    )
    return lid_object(
        "laptop",
        base,
        "base",
        screen,
        "screen",
        "screen_hinge",
        hinge,
        upper=2.35,
        damping=damping,
        holding=HINGE_HOLD * screen_mass * 9.81 * Ds / 2,
        X_WO=place_facing_robot(rng, depth=D, distance=(0.35, 0.45), z=COUNTER_HEIGHT),
        footprint=(D, W),
        X_LG=top_face_grasp([Ds / 2, 0.0, hs / 2], long_axis="y"),
        params={"width": W, "depth": D, "q_open": 2.35},
    )
