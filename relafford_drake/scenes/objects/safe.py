"""A procedural safe: thick-walled steel body, heavy door on a vertical hinge, bar handle, dial."""

from __future__ import annotations

import numpy as np

from relafford_drake.scenes.objects._common import (
    METALS,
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

# Small safes stand on a shelf or counter; at this height a Panda meets the handle level.
COUNTER_HEIGHT = 0.20
_STEEL = [(0.15, 0.16, 0.17, 1), (0.45, 0.47, 0.5, 1), (0.55, 0.12, 0.1, 1), (0.85, 0.84, 0.8, 1)]


@register("safe")
def make_safe(rng: np.random.Generator) -> GeneratedObject:
    """Home safes of 35–45 cm: 3 cm walls, a 4 cm door hinged left or right opening to 110°.

    The door carries a short vertical bar handle near its free edge and a combination dial
    (visual only, part of the door).
    """
    W = rng.uniform(0.35, 0.45)
    D = rng.uniform(0.33, 0.40)
    H = rng.uniform(0.33, 0.45)
    t, f, td = 0.03, 0.02, 0.04
    side = 1.0 if rng.uniform() < 0.5 else -1.0
    rgba = pick(rng, _STEEL)
    handle_rgba = pick(rng, METALS)
    bar_len = rng.uniform(0.10, 0.15)
    inset = rng.uniform(0.045, 0.06)
    standoff = rng.uniform(0.025, 0.035)
    # Gasket and hinge drag: a free-standing body sags a little towards its heavy door, and
    # this keeps the door's creep on that tilted hinge under 0.01 rad in 5 s.
    damping = float(rng.uniform(10.0, 15.0))
    q_open = float(rng.uniform(0.3, 0.9))
    Wd = W - 0.004
    dial = Shape(
        "dial",
        "cylinder",
        (0.03, 0.012),
        (td + 0.006, -side * Wd * 0.45, 0.06),
        rpy=(0, np.pi / 2, 0),
        rgba=(0.1, 0.1, 0.1, 1),
        collision=False,
    )
    body = shell(D, W, H, t, f, rgba, mass=30.0, shelves=(H / 2 - t,))
    door, hinge = vertical_door(D, W, H, f, side, td, rgba, 6.0, extra=[dial])
    handle, X_LG = bar_handle(
        "handle",
        bar_len,
        standoff,
        tuple(hinge + [td + standoff + 0.01, -side * (Wd - inset), -0.03]),
        handle_rgba,
        mass=0.3,
    )
    upper = 1.9
    return hinged_door_object(
        "safe",
        body,
        door,
        handle,
        X_LG,
        axis_O=(0, 0, side),
        hinge=hinge,
        upper=upper,
        damping=damping,
        X_WO=place_facing_robot(rng, depth=D, z=COUNTER_HEIGHT),
        footprint=(D, W),
        params={"width": W, "depth": D, "height": H, "hinge_side": side, "q_open": q_open},
    )
