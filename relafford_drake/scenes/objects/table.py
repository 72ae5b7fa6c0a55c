"""A procedural side table with a drawer under its top (PartNet-Mobility Table)."""

from __future__ import annotations

import numpy as np

from relafford_drake.scenes.objects._common import (
    GAP,
    METALS,
    WOODS,
    bar_handle,
    drawer_object,
    pick,
)
from relafford_drake.scenes.objects.base import (
    GeneratedObject,
    place_facing_robot,
    register,
)
from relafford_drake.scenes.sdf import Link, Shape, feet


@register("table")
def make_table(rng: np.random.Generator) -> GeneratedObject:
    """Side tables 55–70 cm wide, 38–45 cm deep, 42–52 cm tall, 4 legs, aprons under the top.

    The front apron frames a drawer opening (55–70 % of the width); the drawer rides on a
    prismatic joint (out to 80 % of its depth) above a runner board, with a short horizontal
    pull on its front.
    """
    W = rng.uniform(0.55, 0.70)
    D = rng.uniform(0.38, 0.45)
    H = rng.uniform(0.42, 0.52)
    tt, leg, ta, tf = 0.025, 0.04, 0.018, 0.018
    ha = rng.uniform(0.11, 0.14)
    wo = rng.uniform(0.55, 0.70) * W
    f = 0.012
    wood = pick(rng, WOODS)
    front_rgba = pick(rng, WOODS)
    metal = pick(rng, METALS)
    bar_len = rng.uniform(0.10, 0.18)
    standoff = rng.uniform(0.02, 0.028)
    damping = float(rng.uniform(2.0, 5.0))

    z_under = f + H - tt  # underside of the top
    z_apron = z_under - ha / 2
    x_front = D / 2 - 0.02  # aprons and legs are inset 2 cm from the top's edge
    y_leg = W / 2 - 0.02 - leg / 2
    x_leg = D / 2 - 0.02 - leg / 2
    side_w = (2 * y_leg - leg - wo) / 2  # front apron pieces beside the opening
    shapes = [Shape("top", "box", (D, W, tt), (0, 0, f + H - tt / 2), rgba=wood)]
    for k, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        shapes.append(
            Shape(
                f"leg{k}",
                "box",
                (leg, leg, H - tt),
                (sx * x_leg, sy * y_leg, f + (H - tt) / 2),
                rgba=wood,
            )
        )
    shapes += [
        Shape(
            "apron_back",
            "box",
            (ta, 2 * y_leg - leg, ha),
            (-x_front + ta / 2, 0, z_apron),
            rgba=wood,
        ),
        *[
            Shape(
                f"apron_side{k}",
                "box",
                (2 * x_leg - leg, ta, ha),
                (0, s * (y_leg - leg / 2 + ta / 2 - ta), z_apron),
                rgba=wood,
            )
            for k, s in enumerate((-1.0, 1.0))
        ],
        *[
            Shape(
                f"apron_front{k}",
                "box",
                (ta, side_w, ha),
                (x_front - ta / 2, s * (wo / 2 + side_w / 2), z_apron),
                rgba=wood,
            )
            for k, s in enumerate((-1.0, 1.0))
        ],
        Shape(
            "runner",
            "box",
            (2 * x_front - 2 * ta, wo + 0.02, 0.01),
            (0, 0, z_under - ha - 0.005),
            rgba=wood,
        ),
    ]
    for s in feet(2 * x_leg, 2 * y_leg, radius=f / 2, inset=0.0):
        shapes.append(s)
    top = Link("top", mass=8.0, inertia_size=(D, W, H), com=(0, 0, f + 0.7 * H), shapes=shapes)

    hd = ha - 2 * GAP - 0.004
    wd = wo - 2 * GAP
    dd = 2 * x_front - 2 * ta - 0.03
    origin = np.array([x_front - tf, 0.0, z_under - GAP - 0.002 - hd / 2])
    wall = 0.01
    drawer = Link(
        "drawer",
        mass=1.0,
        inertia_size=(dd, wd, hd),
        xyz=tuple(origin),
        com=(-dd / 2, 0, 0),
        shapes=[
            Shape("front", "box", (tf, wd, hd), (tf / 2, 0, 0), rgba=front_rgba),
            Shape(
                "bottom", "box", (dd, wd - 0.01, wall), (-dd / 2, 0, -hd / 2 + wall / 2), rgba=wood
            ),
            Shape(
                "side0",
                "box",
                (dd, wall, hd - 0.02),
                (-dd / 2, wd / 2 - 0.005 - wall / 2, -0.01),
                rgba=wood,
            ),
            Shape(
                "side1",
                "box",
                (dd, wall, hd - 0.02),
                (-dd / 2, -wd / 2 + 0.005 + wall / 2, -0.01),
                rgba=wood,
            ),
            Shape(
                "back", "box", (wall, wd - 0.03, hd - 0.02), (-dd + wall / 2, 0, -0.01), rgba=wood
            ),
        ],
    )
    handle, X_LG = bar_handle(
        "handle",
        bar_len,
        standoff,
        tuple(origin + [tf + standoff + 0.01, 0, 0]),
        metal,
        horizontal=True,
        mass=0.05,
    )
    upper = 0.8 * dd
    X_WO = place_facing_robot(rng, depth=D, distance=(0.5, 0.58))
    return drawer_object(
        "table",
        "side_table",
        top,
        "table top",
        drawer,
        handle,
        X_LG,
        origin,
        upper,
        damping,
        X_WO=X_WO,
        footprint=(D, W),
        params={
            "width": W,
            "depth": D,
            "height": H,
            "q_open": float(rng.uniform(0.3, 0.7) * upper),
        },
    )
