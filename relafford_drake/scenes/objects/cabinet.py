"""Procedural cabinets (PartNet-Mobility StorageFurniture): a hinged-door cabinet and a
nightstand with a drawer.

Both are category ``cabinet`` in the knowledge base; they register as two generators,
``cabinet`` (door, revolute) and ``cabinet_drawer`` (drawer, prismatic), so ``--object cabinet``
builds the door cabinet and ``--object cabinet_drawer`` the drawer one.
"""

from __future__ import annotations

import numpy as np

from relafford_drake.scenes.objects._common import (
    GAP,
    METALS,
    WOODS,
    bar_handle,
    drawer_object,
    hinged_door_object,
    pick,
    shell,
)
from relafford_drake.scenes.objects.base import (
    GeneratedObject,
    place_facing_robot,
    register,
)
from relafford_drake.scenes.sdf import Link, Shape


@register("cabinet")
def make_cabinet_door(rng: np.random.Generator) -> GeneratedObject:
    """A base cabinet 40–55 cm wide and 55–70 cm tall with one door on a vertical hinge.

    The hinge is at the left or right front edge; the door opens outward to 110°; a vertical
    bar handle sits near the free edge in the upper half, where a Panda on the same table
    reaches it.
    """
    W = rng.uniform(0.40, 0.55)
    D = rng.uniform(0.32, 0.40)
    H = rng.uniform(0.55, 0.70)
    t, f, td = 0.018, 0.02, 0.018
    side = 1.0 if rng.uniform() < 0.5 else -1.0
    body_rgba = pick(rng, WOODS)
    door_rgba = pick(rng, WOODS)
    handle_rgba = pick(rng, METALS)
    bar_len = rng.uniform(0.12, 0.22)
    inset = rng.uniform(0.035, 0.05)
    standoff = rng.uniform(0.025, 0.035)
    Wd, Hd = W - 0.004, H - 0.004
    z_rel = min(rng.uniform(0.1, 0.25) * H, Hd / 2 - bar_len / 2 - 0.02)
    damping = float(rng.uniform(0.1, 0.3))
    q_open = float(rng.uniform(0.3, 0.9))

    body = shell(D, W, H, t, f, body_rgba, mass=14.0, shelves=(H / 2 - t,))
    hinge = np.array([D / 2 + GAP, side * W / 2, f + H / 2])
    door = Link(
        "door",
        mass=2.0,
        inertia_size=(td, Wd, Hd),
        xyz=tuple(hinge),
        shapes=[Shape("panel", "box", (td, Wd, Hd), (td / 2, -side * Wd / 2, 0), rgba=door_rgba)],
    )
    handle, X_LG = bar_handle(
        "handle",
        bar_len,
        standoff,
        tuple(hinge + [td + standoff + 0.01, -side * (Wd - inset), z_rel]),
        handle_rgba,
    )
    upper = 1.9
    return hinged_door_object(
        "cabinet",
        body,
        door,
        handle,
        X_LG,
        axis_O=(0, 0, side),
        hinge=hinge,
        upper=upper,
        damping=damping,
        X_WO=place_facing_robot(rng, depth=D, distance=(0.52, 0.62)),
        footprint=(D, W),
        params={"width": W, "depth": D, "height": H, "hinge_side": side, "q_open": q_open},
    )


@register("cabinet_drawer")
def make_cabinet_drawer(rng: np.random.Generator) -> GeneratedObject:
    """A nightstand 40–55 cm wide, 45–60 cm tall: a top drawer over an open shelf.

    The drawer (11–15 cm tall) slides out along +x on a prismatic joint up to 85 % of its depth;
    a horizontal bar handle is centred on its front.
    """
    W = rng.uniform(0.40, 0.55)
    D = rng.uniform(0.34, 0.42)
    H = rng.uniform(0.45, 0.60)
    t, f, tf = 0.018, 0.02, 0.018
    hd = rng.uniform(0.11, 0.15)
    body_rgba = pick(rng, WOODS)
    front_rgba = pick(rng, WOODS)
    handle_rgba = pick(rng, METALS)
    bar_len = rng.uniform(0.4, 0.6) * W
    standoff = rng.uniform(0.022, 0.03)
    damping = float(rng.uniform(2.0, 5.0))

    z_top_inner = f + H - t
    z_div = z_top_inner - hd - 2 * GAP  # top face of the divider under the drawer
    divider = Shape(
        "divider", "box", (D - t, W - 2 * t, t), (t / 2, 0, z_div - t / 2), rgba=body_rgba
    )
    body = shell(D, W, H, t, f, body_rgba, mass=12.0, extra=[divider])
    zc = (z_div + z_top_inner) / 2
    dd = D - t - 0.02
    wd = W - 2 * t - 2 * GAP
    origin = np.array([D / 2 + GAP, 0.0, zc])
    wall = 0.01
    drawer = Link(
        "drawer",
        mass=1.5,
        inertia_size=(dd, wd, hd),
        xyz=tuple(origin),
        com=(-dd / 2, 0, 0),
        shapes=[
            Shape("front", "box", (tf, W - 0.006, hd + t), (tf / 2, 0, 0), rgba=front_rgba),
            Shape(
                "bottom", "box", (dd, wd, wall), (-dd / 2, 0, -hd / 2 + wall / 2), rgba=body_rgba
            ),
            Shape("side0", "box", (dd, wall, hd), (-dd / 2, wd / 2 - wall / 2, 0), rgba=body_rgba),
            Shape("side1", "box", (dd, wall, hd), (-dd / 2, -wd / 2 + wall / 2, 0), rgba=body_rgba),
            Shape("back", "box", (wall, wd - 2 * wall, hd), (-dd + wall / 2, 0, 0), rgba=body_rgba),
        ],
    )
    handle, X_LG = bar_handle(
        "handle",
        bar_len,
        standoff,
        tuple(origin + [tf + standoff + 0.01, 0.0, 0.0]),
        handle_rgba,
        horizontal=True,
    )
    upper = 0.85 * dd
    q_open = float(rng.uniform(0.1, 0.6) * upper)
    return drawer_object(
        "cabinet",
        "cabinet",
        body,
        "cabinet body",
        drawer,
        handle,
        X_LG,
        origin,
        upper,
        damping,
        X_WO=place_facing_robot(rng, depth=D, distance=(0.5, 0.6)),
        footprint=(D, W),
        params={"width": W, "depth": D, "height": H, "drawer_height": hd, "q_open": q_open},
    )
