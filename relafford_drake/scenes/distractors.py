"""Distractors: random boxes, cylinders and mugs scattered on the table around the target.

RelAfford6D's robustness study adds clutter next to the target. Each distractor is a free
body on four small feet (stable contact), placed by rejection sampling on the table outside
three keep-out zones: the robot's base disc, the target's footprint (plus a margin) together
with the area in front of it that a door or drawer sweeps, and the other distractors. Given
the perception camera (``view``), a distractor also stands where that camera sees it (its
centre projects into the image, ``VIEW_MARGIN_PX`` from the border), so the clutter is in the
picture beside the target rather than anywhere on the table.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from relafford_drake.scenes.objects.base import GeneratedObject, counter_margins
from relafford_drake.scenes.sdf import Link, Shape, feet, model_text

# Table region where distractors may stand (world x, y ranges, m).
REGION_X = (0.2, 1.0)
REGION_Y = (-0.65, 0.65)
ROBOT_KEEPOUT = 0.3  # radius around the robot base (m)
MARGIN = 0.05  # clearance to the target's footprint and between distractors (m)
VIEW_MARGIN_PX = 30  # how far inside the perception image a distractor's centre projects
_COLOURS = [
    (0.85, 0.2, 0.15, 1),
    (0.15, 0.55, 0.25, 1),
    (0.2, 0.35, 0.8, 1),
    (0.9, 0.75, 0.15, 1),
    (0.6, 0.3, 0.7, 1),
    (0.95, 0.95, 0.95, 1),
]


@dataclass(frozen=True)
class Distractor:
    name: str
    sdf: str
    X_WD: RigidTransform
    # Radius of the distractor's footprint disc (m), for spacing.
    radius: float


def _shape(rng: np.random.Generator, name: str) -> tuple[str, float, float]:
    """The SDF of one random distractor, its footprint radius and height."""
    kind = ("box", "cylinder", "mug")[int(rng.integers(3))]
    rgba = _COLOURS[int(rng.integers(len(_COLOURS)))]
    f = 0.006
    if kind == "box":
        size = (rng.uniform(0.04, 0.10), rng.uniform(0.04, 0.10), rng.uniform(0.03, 0.12))
        shapes = [Shape("box", "box", size, (0, 0, f + size[2] / 2), rgba=rgba)]
        foot_l, foot_w, h = size[0], size[1], size[2]
        radius = 0.5 * float(np.hypot(size[0], size[1]))
        mass = 0.2
    else:
        r = rng.uniform(0.03, 0.045) if kind == "mug" else rng.uniform(0.02, 0.045)
        h = rng.uniform(0.08, 0.11) if kind == "mug" else rng.uniform(0.05, 0.15)
        shapes = [Shape("body", "cylinder", (r, h), (0, 0, f + h / 2), rgba=rgba)]
        if kind == "mug":
            shapes.append(
                Shape("handle", "box", (0.025, 0.012, 0.6 * h), (r + 0.01, 0, f + h / 2), rgba=rgba)
            )
        foot_l = foot_w = 1.4 * r
        radius = r + (0.025 if kind == "mug" else 0.0)
        mass = 0.25
    shapes += feet(foot_l, foot_w, radius=f / 2, inset=0.01)
    link = Link(name, mass, (2 * radius, 2 * radius, h), com=(0, 0, f + h / 2), shapes=shapes)
    return model_text(name, [link], []), radius, h


def _inside_keepout(p_W: np.ndarray, r: float, target: GeneratedObject) -> bool:
    """Whether a disc of radius r at p_W touches the target's footprint (and counter) or its
    front sweep."""
    p_O = target.X_WO.inverse() @ np.array([p_W[0], p_W[1], target.X_WO.translation()[2]])
    length, width = target.footprint
    # In front (+x of O), a door or drawer sweeps up to the object's width.
    x_lo, x_hi = -length / 2 - MARGIN - r, length / 2 + max(width, length) + MARGIN + r
    y_half = width / 2 + MARGIN + r
    if target.X_WO.translation()[2] > 0.005:  # raised: keep clear of the counter block too
        margin_x, margin_y = counter_margins(target.X_WO)
        cx = length / 2 + margin_x + MARGIN + r
        cy = width / 2 + margin_y + MARGIN + r
        if abs(p_O[0]) <= cx and abs(p_O[1]) <= cy:
            return True
    return bool(x_lo <= p_O[0] <= x_hi and abs(p_O[1]) <= y_half)


def in_view(view, p_W: np.ndarray, margin_px: float = VIEW_MARGIN_PX) -> bool:
    """Whether the world point ``p_W`` projects into the image of the camera ``view`` (a
    ``CameraCalibration`` whose ``X_PC`` is its pose in the world), ``margin_px`` inside."""
    p_C = view.X_PC.inverse() @ np.asarray(p_W, float)
    if p_C[2] <= 0.05:
        return False
    u = view.fx * p_C[0] / p_C[2] + view.cx
    v = view.fy * p_C[1] / p_C[2] + view.cy
    return bool(
        margin_px <= u <= view.width - margin_px and margin_px <= v <= view.height - margin_px
    )


def sample_distractors(
    rng: np.random.Generator,
    n: int,
    target: GeneratedObject,
    max_tries: int = 2000,
    view=None,
) -> list[Distractor]:
    """Up to ``n`` distractors (fewer only when the table is too full), seeded by ``rng``;
    with ``view`` (the perception camera's calibration), only where it sees them."""
    out: list[Distractor] = []
    tries = 0
    while len(out) < n and tries < max_tries:
        tries += 1
        name = f"distractor_{len(out)}"
        sdf, radius, height = _shape(rng, name)
        p = np.array([rng.uniform(*REGION_X), rng.uniform(*REGION_Y)])
        if np.linalg.norm(p) < ROBOT_KEEPOUT + radius:
            continue
        if view is not None and not in_view(view, [p[0], p[1], height / 2]):
            continue
        if _inside_keepout(p, radius, target):
            continue
        if any(
            np.linalg.norm(p - d.X_WD.translation()[:2]) < radius + d.radius + MARGIN for d in out
        ):
            continue
        yaw = rng.uniform(-np.pi, np.pi)
        X_WD = RigidTransform(RotationMatrix.MakeZRotation(yaw), [p[0], p[1], 0.0])
        out.append(Distractor(name, sdf, X_WD, radius))
    return out


def add_distractors(plant, parser, n: int, seed: int, target: GeneratedObject, view=None) -> list:
    """Add ``n`` distractors to ``plant`` (before Finalize), where the camera ``view`` sees
    them when given; returns their model instances."""
    if n <= 0:
        return []
    # A stream of its own, so adding distractors does not change the target for a seed.
    rng = np.random.default_rng([seed, 7919])
    instances = []
    for d in sample_distractors(rng, n, target, view=view):
        (instance,) = parser.AddModelsFromString(d.sdf, "sdf")
        plant.SetDefaultFloatingBaseBodyPose(plant.GetBodyByName(d.name, instance), d.X_WD)
        instances.append(instance)
    return instances
