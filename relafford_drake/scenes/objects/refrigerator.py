"""A procedural under-counter (mini) refrigerator: insulated body, one door on a vertical hinge."""

from __future__ import annotations

import numpy as np

from relafford_drake.scenes.objects._common import (
    METALS,
    WHITE_GOODS,
    bar_handle,
    hinged_door_object,
    pick,
    shell,
    vertical_door,
)
from relafford_drake.scenes.objects.base import (
    GeneratedObject,
    place_facing_robot,
    register,
)
from relafford_drake.scenes.sdf import Shape


@register("refrigerator")
def make_refrigerator(rng: np.random.Generator) -> GeneratedObject:
    """Compact refrigerators are 44–50 cm wide, 42–47 cm deep and 62–85 cm tall.

    It stands on the table; the door (5 cm thick, with a liner) hangs on a vertical hinge at
    the left or right front edge and opens to 115°. A long vertical bar handle near the free
    edge has its centre 42–52 cm above the table, within a Panda's comfortable reach.
    """
    W = rng.uniform(0.44, 0.50)
    D = rng.uniform(0.42, 0.47)
    H = rng.uniform(0.62, 0.85)
    t, f, td = 0.04, 0.025, 0.05
    side = 1.0 if rng.uniform() < 0.5 else -1.0
    body_rgba = pick(rng, WHITE_GOODS)
    handle_rgba = pick(rng, METALS)
    bar_len = rng.uniform(0.2, 0.32)
    inset = rng.uniform(0.04, 0.06)
    standoff = rng.uniform(0.025, 0.035)
    z_handle = rng.uniform(0.42, 0.52)
    damping = float(rng.uniform(4.0, 7.0))  # gasket and hinge drag
    q_open = float(rng.uniform(0.3, 0.9))

    body = shell(D, W, H, t, f, body_rgba, mass=18.0, shelves=(0.3 * H, 0.6 * H))
    liner = Shape(
        "liner",
        "box",
        (0.01, W - 2 * t - 0.02, H - 2 * t - 0.02),
        (-0.005, -side * (W - 0.004) / 2, 0),
        rgba=(0.9, 0.9, 0.9, 1),
        collision=False,
    )
    door, hinge = vertical_door(D, W, H, f, side, td, body_rgba, 4.0, extra=[liner])
    z_rel = float(
        np.clip(z_handle - hinge[2], -(H / 2 - bar_len / 2 - 0.03), H / 2 - bar_len / 2 - 0.03)
    )
    handle, X_LG = bar_handle(
        "handle",
        bar_len,
        standoff,
        tuple(hinge + [td + standoff + 0.01, -side * (W - 0.004 - inset), z_rel]),
        handle_rgba,
        mass=0.25,
    )
    upper = 2.0
    return hinged_door_object(
        "refrigerator",
        body,
        door,
        handle,
        X_LG,
        axis_O=(0, 0, side),
        hinge=hinge,
        upper=upper,
        damping=damping,
        X_WO=place_facing_robot(rng, depth=D, distance=(0.52, 0.6)),
        footprint=(D, W),
        params={"width": W, "depth": D, "height": H, "hinge_side": side, "q_open": q_open},
    )
