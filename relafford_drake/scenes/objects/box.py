"""A procedural storage box: an open-top body with a lid hinged along its back edge."""

from __future__ import annotations

import numpy as np

from relafford_drake.scenes.objects._common import (
    GAP,
    METALS,
    WOODS,
    lid_object,
    pick,
    top_face_grasp,
)
from relafford_drake.scenes.objects.base import (
    GeneratedObject,
    place_facing_robot,
    register,
    turned_aside,
)
from relafford_drake.scenes.sdf import Link, Shape, feet

COUNTER_HEIGHT = 0.15
_COLOURS = WOODS + [(0.75, 0.15, 0.12, 1), (0.2, 0.35, 0.6, 1)]


@register("box")
def make_box(rng: np.random.Generator) -> GeneratedObject:
    """Keepsake and tool boxes, 22–36 × 16–26 × 10–18 cm, walls 0.8–1.2 cm.

    The lid covers the body, rests closed 3 mm above the walls (its limit holds it), and
    carries two hinge knuckles at the back; it opens upward to 115°, past vertical, where it
    rests on its limit (the open state). It is set up turned a quarter, its hinge to the
    robot's left or right (``turned_aside``).
    """
    W = rng.uniform(0.22, 0.36)
    D = rng.uniform(0.16, 0.26)
    H = rng.uniform(0.10, 0.18)
    t = rng.uniform(0.008, 0.012)
    tl = rng.uniform(0.012, 0.018)
    f = 0.008
    rgba = pick(rng, _COLOURS)
    metal = pick(rng, METALS)
    damping = float(rng.uniform(0.02, 0.08))
    h = H - t
    body = Link(
        "body",
        mass=1.5,
        inertia_size=(D, W, H),
        com=(0, 0, f + H / 2),
        shapes=[
            Shape("bottom", "box", (D, W, t), (0, 0, f + t / 2), rgba=rgba),
            Shape("front", "box", (t, W, h), (D / 2 - t / 2, 0, f + t + h / 2), rgba=rgba),
            Shape("back", "box", (t, W, h), (-D / 2 + t / 2, 0, f + t + h / 2), rgba=rgba),
            Shape("left", "box", (D - 2 * t, t, h), (0, W / 2 - t / 2, f + t + h / 2), rgba=rgba),
            Shape("right", "box", (D - 2 * t, t, h), (0, -W / 2 + t / 2, f + t + h / 2), rgba=rgba),
            *feet(D, W, radius=f / 2, inset=0.02),
        ],
    )
    hinge = np.array([-D / 2, 0.0, f + H + GAP + tl / 2])
    knuckles = [
        Shape(
            f"knuckle{k}",
            "cylinder",
            (0.006, 0.03),
            (0.0, s * W * 0.3, 0.0),
            rpy=(np.pi / 2, 0, 0),
            rgba=metal,
            collision=False,
        )
        for k, s in enumerate((-1.0, 1.0))
    ]
    lid = Link(
        "lid",
        mass=0.4,
        inertia_size=(D, W, tl),
        xyz=tuple(hinge),
        com=(D / 2, 0, 0),
        shapes=[Shape("panel", "box", (D, W, tl), (D / 2, 0, 0), rgba=rgba), *knuckles],
    )
    return lid_object(
        "box",
        body,
        "box body",
        lid,
        "lid",
        "lid_hinge",
        hinge,
        upper=2.0,
        damping=damping,
        X_WO=turned_aside(
            place_facing_robot(rng, depth=D, distance=(0.45, 0.55), z=COUNTER_HEIGHT), (D, W), rng
        ),
        footprint=(D, W),
        X_LG=top_face_grasp([D / 2, 0.0, tl / 2], long_axis="y"),
        params={"width": W, "depth": D, "height": H, "q_open": 2.0},
    )
