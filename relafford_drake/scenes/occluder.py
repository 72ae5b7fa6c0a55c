"""A real occluder in the scene: a panel between the static camera and the task part.

The robustness suite's "30 % occlusion of the target part" (the paper's): a thin grey panel,
visual only (the arm passes through it, as through a sign hanging in front of the object), is
placed halfway between the perception camera and the task part so that it hides
``Scenario.occlusion`` of the part's pixels in the first frame, from the part's left side.

Placing it is scene set-up and uses what the simulator knows (a probe render of the station
without it: which pixels are the task part); the pipeline sees only the images with the panel
in them. :func:`occluder_pose` computes the panel; the station adds it
(``station.make_station``) and records the fraction it actually hides.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform

from relafford_drake.sensors import look_at

# Pixels of margin above and below the part, and the panel's thickness (m).
MARGIN_PX = 6
THICKNESS = 0.005


@dataclass(frozen=True)
class Occluder:
    """The panel's pose (its z axis toward the camera), size (width, height in m) and the
    fraction of the task part it was placed to hide."""

    X_WB: RigidTransform
    size: tuple[float, float]
    fraction: float


def part_mask(station, camera: str, part_body_labels) -> tuple[np.ndarray, np.ndarray]:
    """The task part's mask and the depth image in ``station``'s first frame (probe render)."""
    diagram = station.diagram
    context = diagram.CreateDefaultContext()
    label = diagram.GetOutputPort(f"{camera}.label_image").Eval(context).data[:, :, 0]
    depth = np.array(diagram.GetOutputPort(f"{camera}.depth_image_32f").Eval(context).data)
    return np.isin(label, part_body_labels), depth[:, :, 0]


def occluder_pose(mask: np.ndarray, depth: np.ndarray, mount, fraction: float) -> Occluder | None:
    """The panel hiding ``fraction`` of ``mask``'s pixels (the leftmost columns first), for the
    camera ``mount`` (a CameraMount: its true pose and field of view); None when the part is
    not in the image."""
    if fraction <= 0.0 or not mask.any():
        return None
    h, w = mask.shape
    f = 0.5 * h / np.tan(0.5 * np.radians(mount.fov_y_deg))
    counts = mask.sum(axis=0).astype(float)
    cumulative = np.cumsum(counts) / counts.sum()
    u0 = int(np.nonzero(counts)[0][0])
    u1 = int(np.searchsorted(cumulative, fraction))  # the column where the fraction is reached
    rows = np.nonzero(mask[:, u0 : u1 + 1].any(axis=1))[0]
    v0, v1 = int(rows[0]) - MARGIN_PX, int(rows[-1]) + MARGIN_PX
    s = 0.5 * float(np.median(depth[mask]))  # halfway to the part, along the optical axis
    # The panel spans pixel columns [u0 - margin, u1] and rows [v0, v1] at depth s.
    left, right = (u0 - MARGIN_PX - 0.5 * w) * s / f, (u1 + 0.5 - 0.5 * w) * s / f
    top, bottom = (v0 - 0.5 * h) * s / f, (v1 - 0.5 * h) * s / f
    p_C = np.array([0.5 * (left + right), 0.5 * (top + bottom), s])
    X_WC = look_at(mount.position, mount.target)
    X_WB = X_WC @ RigidTransform(p_C)
    return Occluder(X_WB, (right - left, bottom - top), float(fraction))


def occluder_sdf(occluder: Occluder) -> str:
    """The panel as an SDF model (visual only)."""
    from relafford_drake.scenes.sdf import Link, Shape, model_text

    width, height = occluder.size
    size = (width, height, THICKNESS)
    panel = Shape("panel", "box", size, rgba=(0.45, 0.45, 0.48, 1.0), collision=False)
    return model_text("occluder", [Link("occluder", 0.1, size, shapes=[panel])], [])
