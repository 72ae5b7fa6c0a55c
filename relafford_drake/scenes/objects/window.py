"""A procedural horizontal sliding window: fixed frame and pane, one sash on a prismatic joint."""

from __future__ import annotations

import numpy as np

from relafford_drake.graph import JointType
from relafford_drake.scenes.objects._common import GAP, front_face_grasp, pick
from relafford_drake.scenes.objects.base import (
    GeneratedObject,
    JointGroundTruth,
    place_facing_robot,
    register,
)
from relafford_drake.scenes.sdf import Joint, Link, Shape, model_text

# The window unit is bolted on a sill (a counter block), its base welded.
COUNTER_HEIGHT = 0.20
_FRAMES = [(0.95, 0.95, 0.95, 1), (0.3, 0.3, 0.32, 1), (0.55, 0.4, 0.28, 1)]
_GLASS = (0.62, 0.78, 0.85, 1.0)


@register("window")
def make_window(rng: np.random.Generator) -> GeneratedObject:
    """A slider window 70–85 cm wide, 30–38 cm tall, 6 cm deep.

    The frame holds a fixed pane in its back track on one half; the sash runs in the front
    track on the other half and slides along the frame towards the fixed pane (up to the
    frame's far jamb). The sash's glass is flush with its front, where the suction cup holds.
    """
    W = rng.uniform(0.70, 0.85)
    H = rng.uniform(0.30, 0.38)
    dw, fm, sm = 0.06, 0.04, 0.025
    side = 1.0 if rng.uniform() < 0.5 else -1.0  # the sash opens towards +y·side
    rgba = pick(rng, _FRAMES)
    damping = float(rng.uniform(4.0, 8.0))
    open_w = W - 2 * fm
    open_h = H - 2 * fm
    ws = open_w / 2 + 0.015
    hs = open_h - 2 * GAP
    members = [
        Shape("head", "box", (dw, W, fm), (0, 0, H - fm / 2), rgba=rgba),
        Shape("sill", "box", (dw, W, fm), (0, 0, fm / 2), rgba=rgba),
        Shape("jamb0", "box", (dw, fm, open_h), (0, W / 2 - fm / 2, H / 2), rgba=rgba),
        Shape("jamb1", "box", (dw, fm, open_h), (0, -W / 2 + fm / 2, H / 2), rgba=rgba),
    ]
    # Fixed pane in the back track, on the +side half.
    pane_y = side * (open_w / 2 - ws / 2)
    members += [
        Shape(
            "pane", "box", (0.006, ws - 2 * sm, hs - 2 * sm), (-0.015, pane_y, H / 2), rgba=_GLASS
        ),
        Shape(
            "pane_stile0",
            "box",
            (0.018, sm, hs),
            (-0.015, pane_y + ws / 2 - sm / 2, H / 2),
            rgba=rgba,
        ),
        Shape(
            "pane_stile1",
            "box",
            (0.018, sm, hs),
            (-0.015, pane_y - ws / 2 + sm / 2, H / 2),
            rgba=rgba,
        ),
        Shape(
            "pane_rail0",
            "box",
            (0.018, ws, sm),
            (-0.015, pane_y, H / 2 + hs / 2 - sm / 2),
            rgba=rgba,
        ),
        Shape(
            "pane_rail1",
            "box",
            (0.018, ws, sm),
            (-0.015, pane_y, H / 2 - hs / 2 + sm / 2),
            rgba=rgba,
        ),
    ]
    frame = Link("frame", mass=6.0, inertia_size=(dw, W, H), com=(0, 0, H / 2), shapes=members)
    y0 = -side * (open_w / 2 - GAP - ws / 2)
    x_track = 0.012  # sash centre plane
    ds = 0.018
    origin = np.array([x_track, y0, H / 2])
    sash = Link(
        "sash",
        mass=1.5,
        inertia_size=(ds, ws, hs),
        xyz=tuple(origin),
        shapes=[
            Shape(
                "glass",
                "box",
                (0.006, ws - 2 * sm, hs - 2 * sm),
                (ds / 2 - 0.003, 0, 0),
                rgba=_GLASS,
            ),
            Shape("stile0", "box", (ds, sm, hs), (0, ws / 2 - sm / 2, 0), rgba=rgba),
            Shape("stile1", "box", (ds, sm, hs), (0, -ws / 2 + sm / 2, 0), rgba=rgba),
            Shape("rail0", "box", (ds, ws - 2 * sm, sm), (0, 0, hs / 2 - sm / 2), rgba=rgba),
            Shape("rail1", "box", (ds, ws - 2 * sm, sm), (0, 0, -hs / 2 + sm / 2), rgba=rgba),
        ],
    )
    upper = open_w - ws - 2 * GAP
    joints = [Joint("sash_slide", "prismatic", "frame", "sash", (0, side, 0), 0.0, upper, damping)]
    long_axis = "y" if ws >= hs else "z"
    return GeneratedObject(
        category="window",
        model_name="window",
        sdf=model_text("window", [frame, sash], joints),
        root_link="frame",
        parts={"window frame": ("frame",), "sliding window": ("sash",)},
        primary="sliding window",
        anchor="window frame",
        joint=JointGroundTruth(
            "sash_slide",
            JointType.PRISMATIC,
            np.array([0.0, side, 0.0]),
            origin.copy(),
            0.0,
            upper,
            damping,
        ),
        X_WO=place_facing_robot(rng, depth=dw, distance=(0.5, 0.58), z=COUNTER_HEIGHT),
        fixed_base=True,
        footprint=(0.2, W),
        grasp_link="sash",
        X_LG=front_face_grasp([ds / 2, 0.0, 0.0], long_axis=long_axis),
        params={
            "width": W,
            "height": H,
            "side": side,
            "q_open": float(rng.uniform(0.3, 0.7) * upper),
        },
    )
