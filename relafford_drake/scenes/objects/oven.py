"""A procedural countertop oven: body with a cavity, control panel, drop-down door."""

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

COUNTER_HEIGHT = 0.20
# Door and handle masses (kg).
DOOR_MASS, HANDLE_MASS = 2.0, 0.12


@register("oven")
def make_oven(rng: np.random.Generator) -> GeneratedObject:
    """Countertop ovens are 46–56 cm wide, 36–42 cm deep, 28–34 cm tall.

    A control panel (10–14 cm, with visual knobs) takes one side of the front; the glass door
    covers the rest, hinged along its bottom edge, and drops outward to 85°; its hinge is
    spring-balanced, holding the door wherever it is left (``drop_door_holding``). A
    horizontal bar handle runs along the door's top. Tall feet (4 cm) let the open door
    clear the counter.
    """
    W = rng.uniform(0.46, 0.56)
    D = rng.uniform(0.36, 0.42)
    H = rng.uniform(0.28, 0.34)
    t, f, td = 0.015, 0.04, 0.025
    panel = rng.uniform(0.10, 0.14)
    panel_side = 1.0 if rng.uniform() < 0.5 else -1.0
    body_rgba = pick(rng, WHITE_GOODS)
    handle_rgba = pick(rng, METALS)
    standoff = rng.uniform(0.025, 0.035)
    inset = rng.uniform(0.03, 0.045)
    damping = float(rng.uniform(0.1, 0.3))

    # Cavity opening: y in [lo, hi], the panel on the other side.
    if panel_side > 0:
        lo, hi = -W / 2 + t, W / 2 - panel
    else:
        lo, hi = -W / 2 + panel, W / 2 - t
    knobs = [
        Shape(
            f"knob{k}",
            "cylinder",
            (0.016, 0.02),
            (D / 2 + 0.01, panel_side * (W / 2 - panel / 2), f + H * (0.25 + 0.25 * k)),
            rpy=(0, np.pi / 2, 0),
            rgba=(0.1, 0.1, 0.1, 1),
            collision=False,
        )
        for k in range(3)
    ]
    body = shell(D, W, H, t, f, body_rgba, mass=9.0, open_y=(lo, hi), extra=knobs)
    width = hi - lo + 2 * t - 0.006
    height = H - 0.008
    glass = Shape(
        "glass",
        "box",
        (0.004, 0.7 * width, 0.55 * height),
        (0.001, 0, 0.45 * height),
        rgba=(0.1, 0.1, 0.12, 1),
        collision=False,
    )
    door, hinge = bottom_door(
        D, width, (lo + hi) / 2, height, f + 0.004, td, body_rgba, DOOR_MASS, extra=[glass]
    )
    bar_len = rng.uniform(0.6, 0.8) * width
    handle, X_LG = bar_handle(
        "handle",
        bar_len,
        standoff,
        tuple(hinge + [standoff + 0.01, 0.0, height - inset]),
        handle_rgba,
        horizontal=True,
        mass=HANDLE_MASS,
    )
    upper = 1.48
    return hinged_door_object(
        "oven",
        body,
        door,
        handle,
        X_LG,
        axis_O=(0, 1, 0),
        hinge=hinge,
        upper=upper,
        damping=damping,
        X_WO=place_facing_robot(rng, depth=D, distance=(0.55, 0.62), z=COUNTER_HEIGHT),
        footprint=(D, W),
        params={"width": W, "depth": D, "height": H, "panel_side": panel_side, "q_open": upper},
        holding=drop_door_holding(DOOR_MASS, height, HANDLE_MASS),
    )
