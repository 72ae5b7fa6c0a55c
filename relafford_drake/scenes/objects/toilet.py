"""A procedural tankless toilet: ceramic body (pedestal and bowl), a seat ring and a seat lid."""

from __future__ import annotations

import numpy as np

from relafford_drake.scenes.objects._common import (
    GAP,
    METALS,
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
from relafford_drake.scenes.sdf import Joint, Link, Shape, feet

_CERAMIC = [(0.96, 0.96, 0.95, 1), (0.9, 0.9, 0.88, 1), (0.2, 0.2, 0.22, 1)]
_SEAT = [(0.97, 0.97, 0.97, 1), (0.85, 0.8, 0.7, 1), (0.15, 0.15, 0.15, 1)]


@register("toilet")
def make_toilet(rng: np.random.Generator) -> GeneratedObject:
    """Tankless (concealed-cistern) floor toilets: bowl 50–58 cm long, 36–40 cm wide, rim at
    36–40 cm, approximated by boxes.

    Seat and lid hinge on a common line at the back deck; both start closed (the seat on the
    rim, the lid on the seat, 3 mm apart, held by their limits). The lid opens upward to 105°,
    past vertical, where it rests on its limit. The robot stands beside the toilet
    (``turned_aside``): its side 30–36 cm from the robot's base, the lid's centre ≈ 0.5 m
    away, so that the lid rises sideways to the arm and its free edge stays within reach.
    """
    W = rng.uniform(0.36, 0.40)
    D = rng.uniform(0.50, 0.58)
    Hs = rng.uniform(0.36, 0.40)
    f = 0.01
    wall = 0.04
    deck = rng.uniform(0.07, 0.09)  # rear deck that carries the hinge
    ceramic = pick(rng, _CERAMIC)
    seat_rgba = pick(rng, _SEAT)
    metal = pick(rng, METALS)
    damping = float(rng.uniform(0.05, 0.15))
    bowl_h = 0.14
    z_bowl = f + Hs - bowl_h
    inner_d, inner_w = D - deck - wall, W - 2 * wall
    body = Link(
        "body",
        mass=22.0,
        inertia_size=(D, W, Hs),
        com=(0, 0, f + Hs / 2),
        shapes=[
            Shape(
                "pedestal",
                "box",
                (0.6 * D, 0.55 * W, Hs - bowl_h),
                (-0.05 * D, 0, f + (Hs - bowl_h) / 2),
                rgba=ceramic,
            ),
            Shape(
                "basin",
                "box",
                (inner_d, inner_w, 0.02),
                (deck / 2 - wall / 2, 0, z_bowl + 0.01),
                rgba=ceramic,
            ),
            Shape(
                "front",
                "box",
                (wall, W, bowl_h),
                (D / 2 - wall / 2, 0, z_bowl + bowl_h / 2),
                rgba=ceramic,
            ),
            Shape(
                "deck",
                "box",
                (deck, W, bowl_h),
                (-D / 2 + deck / 2, 0, z_bowl + bowl_h / 2),
                rgba=ceramic,
            ),
            *[
                Shape(
                    f"side{k}",
                    "box",
                    (inner_d, wall, bowl_h),
                    (deck / 2 - wall / 2, s * (W / 2 - wall / 2), z_bowl + bowl_h / 2),
                    rgba=ceramic,
                )
                for k, s in enumerate((-1.0, 1.0))
            ],
            Shape(
                "water",
                "box",
                (0.6 * inner_d, 0.6 * inner_w, 0.002),
                (deck / 2, 0, z_bowl + 0.05),
                rgba=(0.6, 0.75, 0.85, 1),
                collision=False,
            ),
            *feet(0.6 * D, 0.55 * W, radius=f / 2, inset=0.02),
        ],
    )
    # Feet sit under the pedestal, which is offset back by 5 % of D.
    for s in body.shapes:
        if s.name.startswith("foot"):
            s.xyz = (s.xyz[0] - 0.05 * D, s.xyz[1], s.xyz[2])
    ts, tl = 0.02, 0.016
    x_hinge = -D / 2 + deck - 0.015
    ring_d = D - deck + 0.01
    seat_hinge = np.array([x_hinge, 0.0, f + Hs + GAP + ts / 2])
    rail = 0.06
    seat = Link(
        "seat",
        mass=0.8,
        inertia_size=(ring_d, W, ts),
        xyz=tuple(seat_hinge),
        com=(ring_d / 2, 0, 0),
        shapes=[
            Shape(
                "ring_front", "box", (rail, W - 0.02, ts), (ring_d - rail / 2, 0, 0), rgba=seat_rgba
            ),
            Shape("ring_back", "box", (rail, W - 0.02, ts), (rail / 2, 0, 0), rgba=seat_rgba),
            *[
                Shape(
                    f"ring_side{k}",
                    "box",
                    (ring_d - 2 * rail, rail, ts),
                    (ring_d / 2, s * (W / 2 - 0.01 - rail / 2), 0),
                    rgba=seat_rgba,
                )
                for k, s in enumerate((-1.0, 1.0))
            ],
        ],
    )
    lid_hinge = seat_hinge + [0.0, 0.0, ts / 2 + GAP + tl / 2]
    lid_d = ring_d + 0.005
    knuckles = [
        Shape(
            f"knuckle{k}",
            "cylinder",
            (0.012, 0.04),
            (0.0, s * 0.12, 0.0),
            rpy=(np.pi / 2, 0, 0),
            rgba=metal,
            collision=False,
        )
        for k, s in enumerate((-1.0, 1.0))
    ]
    lid = Link(
        "lid",
        mass=0.7,
        inertia_size=(lid_d, W - 0.01, tl),
        xyz=tuple(lid_hinge),
        com=(lid_d / 2, 0, 0),
        shapes=[
            Shape("cover", "box", (lid_d, W - 0.01, tl), (lid_d / 2, 0, 0), rgba=seat_rgba),
            *knuckles,
        ],
    )
    upper = 1.83
    return lid_object(
        "toilet",
        body,
        "toilet body",
        lid,
        "seat lid",
        "lid_hinge",
        lid_hinge,
        upper=upper,
        damping=damping,
        X_WO=turned_aside(place_facing_robot(rng, depth=D, distance=(0.36, 0.40)), (D, W), rng),
        footprint=(D, W),
        X_LG=top_face_grasp([lid_d / 2, 0.0, tl / 2], long_axis="x"),
        params={"width": W, "depth": D, "seat_height": Hs, "q_open": upper},
        extra_links=(seat,),
        extra_joints=(Joint("seat_hinge", "revolute", "body", "seat", (0, -1, 0), 0.0, 1.83, 0.1),),
        extra_parts={"seat": ("seat",)},
    )
