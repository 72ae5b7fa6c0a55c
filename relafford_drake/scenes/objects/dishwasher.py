"""A procedural countertop dishwasher: body, visual racks, drop-down door with a top handle."""

from __future__ import annotations

import numpy as np

from relafford_drake.scenes.objects._common import (
    METALS,
    WHITE_GOODS,
    bar_handle,
    bottom_door,
    drop_door_holding,
    hinged_door_object,
    pick,
    shell,
)
from relafford_drake.scenes.objects.base import (
    GeneratedObject,
    place_facing_robot,
    register,
)
from relafford_drake.scenes.sdf import Shape

COUNTER_HEIGHT = 0.15


@register("dishwasher")
def make_dishwasher(rng: np.random.Generator) -> GeneratedObject:
    """Countertop dishwashers are 43–55 cm wide, 42–46 cm deep, 43–50 cm tall.

    The full-width door hinges along its bottom edge and drops open to 85°; its hinge is
    spring-balanced, holding the door wherever it is left (``drop_door_holding``). A
    horizontal bar handle runs under its top edge, beside a strip of visual buttons.
    """
    W = rng.uniform(0.43, 0.55)
    D = rng.uniform(0.42, 0.46)
    H = rng.uniform(0.43, 0.50)
    t, f, td = 0.02, 0.04, 0.03
    rgba = pick(rng, WHITE_GOODS)
    handle_rgba = pick(rng, METALS)
    standoff = rng.uniform(0.02, 0.03)
    inset = rng.uniform(0.05, 0.07)
    damping = float(rng.uniform(0.2, 0.5))
    racks = [
        Shape(
            f"rack{k}",
            "box",
            (D - 2 * t - 0.04, W - 2 * t - 0.04, 0.08),
            (0, 0, f + t + 0.05 + k * (H / 2 - 0.02)),
            rgba=(0.7, 0.72, 0.75, 1),
            collision=False,
        )
        for k in range(2)
    ]
    body = shell(D, W, H, t, f, rgba, mass=16.0, extra=racks)
    width, height = W - 0.006, H - 0.008
    buttons = [
        Shape(
            f"button{k}",
            "box",
            (0.006, 0.02, 0.012),
            (0.003, -width / 2 + 0.04 + 0.03 * k, height - 0.02),
            rgba=(0.2, 0.5, 0.8, 1),
            collision=False,
        )
        for k in range(4)
    ]
    door_mass, handle_mass = 3.0, 0.2
    door, hinge = bottom_door(D, width, 0.0, height, f + 0.004, td, rgba, door_mass, extra=buttons)
    bar_len = rng.uniform(0.45, 0.65) * width
    handle, X_LG = bar_handle(
        "handle",
        bar_len,
        standoff,
        tuple(hinge + [standoff + 0.01, 0.0, height - inset]),
        handle_rgba,
        horizontal=True,
        mass=handle_mass,
    )
    upper = 1.48
    return hinged_door_object(
        "dishwasher",
        body,
        door,
        handle,
        X_LG,
        axis_O=(0, 1, 0),
        hinge=hinge,
        upper=upper,
        damping=damping,
        X_WO=place_facing_robot(rng, depth=D, distance=(0.58, 0.64), z=COUNTER_HEIGHT),
        footprint=(D, W),
        params={"width": W, "depth": D, "height": H, "q_open": upper},
        holding=drop_door_holding(door_mass, height, handle_mass),
    )
