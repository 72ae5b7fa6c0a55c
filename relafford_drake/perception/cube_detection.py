"""The rigid tasks' objects from RGB-D alone: cubes and goal markers by colour and known shape.

The label image names each body; a robot has no such image. This finds the rigid tasks'
objects (``scenes/cubes.py``: a red and a green 4 cm cube, PickCube's blue goal sphere,
PushCube's pale goal disc on the table) from the colour image, the depth image and the
camera's calibration, and nothing else:

1. **Colour.** The colour image in HSV (OpenCV), thresholded to the object's colour class
   (:data:`COLOURS`: a hue band, a saturation and a value range). Hue separates the cubes from
   the brown table and the red from the green; saturation separates the pale disc (and the
   sky) from everything coloured.
2. **Blobs.** The mask's connected components (OpenCV), each eroded by a pixel before it is
   back-projected (the silhouette's pixels mix the object with what is behind it, and the
   depth camera drops many of them); pixels without depth are left out. Blobs of the same
   colour whose points lie within a cube's size of each other are one object (a finger in
   front of a held cube cuts its image in two).
3. **Shape.** Each blob's points are registered to the known model (``perception/cubes.py``:
   the box, the sphere, the disc) and kept only when they fit it: most points within a few
   millimetres of the model's surface, and spanning a good part of it. A red distractor box
   twice the cube's size, a blue mug, a white box on the table: each has the colour, none has
   the shape. The best fit (the most points on the model) is the object.

A prompt the segmenter cannot find (no blob of its colour has its shape) is an empty mask, as
for any :class:`~relafford_drake.perception.segmentation.PartSegmenter`; the ``detect_*``
functions raise :class:`CubeNotFoundError` / :class:`GoalNotFoundError` instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from pydrake.math import RigidTransform

from relafford_drake.errors import PerceptionError
from relafford_drake.perception.cubes import (
    CubeEstimate,
    box_distance,
    estimate_cube,
    estimate_disc,
    estimate_sphere,
)


class CubeNotFoundError(PerceptionError):
    """No blob of the cube's colour in the frame has a cube's shape (out of view, hidden)."""


class GoalNotFoundError(PerceptionError):
    """No goal marker (a sphere of its colour, or a disc on the table) is in the frame."""


@dataclass(frozen=True)
class ColourClass:
    """Pixels of one colour in OpenCV's HSV (hue 0–179, saturation and value 0–255):
    within one of the ``hues`` bands (inclusive), saturation in [s_min, s_max] and value in
    [v_min, v_max]."""

    hues: tuple[tuple[int, int], ...]
    s_min: int = 0
    s_max: int = 255
    v_min: int = 0
    v_max: int = 255


# The scene's colours (scenes/cubes.py) as classes wide enough for shading, antialiasing and
# the faces turned from the light: red (hue 0–3, saturation ≈ 220) and green (hue 50–65)
# cubes, the blue goal sphere (hue 112–137), the pale disc (saturation ≈ 10, value ≈ 140).
# The table (hue 15, saturation 116) and the sky (saturation 51, value 255) are in none.
COLOURS = {
    "red": ColourClass(((0, 7), (170, 179)), s_min=150, v_min=25),
    "green": ColourClass(((40, 85),), s_min=100, v_min=20),
    "blue": ColourClass(((100, 140),), s_min=100, v_min=30),
    "pale": ColourClass(((0, 179),), s_max=45, v_min=90, v_max=235),
}
# The prompts' words that name a rigid task's object (not "box": PartNet-Mobility's box has a
# "box body" and a "box lid").
CUBE_WORDS = {"cube", "block"}
GOAL_WORDS = {"goal"}


@dataclass(frozen=True)
class DetectorParams:
    """Settings of the detector (pixels, metres)."""

    # A blob smaller than this (pixels, before the erosion) is noise.
    min_pixels: int = 20
    # Fewest points a cube, a sphere or a disc is registered from.
    min_cube_points: int = 30
    min_sphere_points: int = 10
    min_disc_points: int = 60
    # A model point is an inlier within this (m) of the model's surface (the depth camera's
    # noise is ≈ 3 mm at 0.9 m); the fit counts when this share of its points are inliers...
    inlier_distance: float = 0.006
    min_inlier_fraction: float = 0.85
    # ... and a cube's points span at least this share of a side along one of its axes.
    min_cube_span: float = 0.5
    # The table's height (the robot's own mounting surface) and how far above it (m) a disc
    # lying on it is looked for.
    table_height: float = 0.0
    disc_band: float = 0.012
    # A disc's points cover at least this share of its circle, counted in cells of
    # ``disc_cell`` (m) (the cube and the hand on it hide some).
    disc_coverage: float = 0.4
    disc_cell: float = 0.01


@dataclass(frozen=True)
class Shapes:
    """The known models: the cubes' half-size, the goal sphere's and the goal disc's radii (m)
    (``config.CubeTaskConfig``: the task's own dimensions, as a pose estimator is given its
    object's mesh)."""

    cube_half_size: float = 0.02
    marker_radius: float = 0.012
    disc_radius: float = 0.1


@dataclass(frozen=True)
class CubeDetection:
    """A cube found in a frame: its mask (H, W), its pose and the share of its points on the
    fitted box."""

    mask: np.ndarray
    estimate: CubeEstimate
    inliers: float

    @property
    def X_WC(self) -> RigidTransform:
        return self.estimate.X_WC


@dataclass(frozen=True)
class GoalDetection:
    """A goal marker found in a frame: its mask, its centre (m, world) and its kind
    (``sphere`` or ``disc``)."""

    mask: np.ndarray
    centre: np.ndarray
    kind: str


def colour_mask(color: np.ndarray, colour: str) -> np.ndarray:
    """Boolean (H, W) mask of the pixels of colour class ``colour`` (a key of
    :data:`COLOURS`) in the RGB(A) uint8 image ``color``."""
    if colour not in COLOURS:
        raise PerceptionError(f"unknown colour {colour!r}; use one of {', '.join(COLOURS)}")
    rgb = np.ascontiguousarray(np.asarray(color)[..., :3], np.uint8)
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    c = COLOURS[colour]
    mask = np.zeros(hsv.shape[:2], bool)
    for lo, hi in c.hues:
        mask |= cv2.inRange(hsv, (lo, c.s_min, c.v_min), (hi, c.s_max, c.v_max)) > 0
    return mask


def _check_frame(color, depth, K, X_WC) -> np.ndarray:
    if color is None or depth is None or K is None or X_WC is None:
        raise PerceptionError(
            "the colour-and-shape detector needs the colour and depth images and the calibration"
        )
    depth = np.asarray(depth, np.float32)
    depth = depth.reshape(depth.shape[0], depth.shape[1])
    if np.asarray(color).shape[:2] != depth.shape:
        raise PerceptionError(
            f"the colour image {np.asarray(color).shape[:2]} and the depth image "
            f"{depth.shape} differ in size"
        )
    return depth


def _points(depth, K, X_WC, ys, xs) -> tuple[np.ndarray, np.ndarray]:
    """World points of pixels (ys, xs) with a valid depth, and which of them those are."""
    z = depth[ys, xs].astype(float)
    ok = np.isfinite(z) & (z > 0.0)
    z, u, v = z[ok], xs[ok], ys[ok]
    p_C = np.column_stack([(u - K[0, 2]) * z / K[0, 0], (v - K[1, 2]) * z / K[1, 1], z])
    return p_C @ X_WC.rotation().matrix().T + X_WC.translation(), ok


@dataclass
class _Blob:
    mask: np.ndarray  # (H, W), the blob's pixels as thresholded
    points: np.ndarray  # (N, 3), its eroded pixels' world points


def _blobs(mask, depth, K, X_WC, params: DetectorParams, join: float) -> list[_Blob]:
    """The mask's connected components as point sets; components whose points come within
    ``join`` (m) of each other are merged."""
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), 8)
    eroded = cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    blobs = []
    for i in range(1, count):
        if stats[i, cv2.CC_STAT_AREA] < params.min_pixels:
            continue
        x0, y0, w, h = stats[i, :4]
        window = labels[y0 : y0 + h, x0 : x0 + w] == i
        core = window & eroded[y0 : y0 + h, x0 : x0 + w]
        if core.sum() < 0.3 * window.sum():  # a thin blob: keep its own pixels
            core = window
        ys, xs = np.nonzero(core)
        P, _ = _points(depth, K, X_WC, ys + y0, xs + x0)
        if len(P) == 0:
            continue
        full = np.zeros(mask.shape, bool)
        full[y0 : y0 + h, x0 : x0 + w] = window
        blobs.append(_Blob(full, P))
    # Merge the blobs that come close in 3D (one object cut in two by something in front).
    merged = True
    while merged and len(blobs) > 1:
        merged = False
        for a in range(len(blobs)):
            for b in range(a + 1, len(blobs)):
                if _gap(blobs[a].points, blobs[b].points) < join:
                    blobs[a] = _Blob(
                        blobs[a].mask | blobs[b].mask, np.vstack([blobs[a].points, blobs[b].points])
                    )
                    del blobs[b]
                    merged = True
                    break
            if merged:
                break
    return blobs


def _gap(P: np.ndarray, Q: np.ndarray, sample: int = 200) -> float:
    """Smallest distance between two point sets (on a sample of each)."""
    P = P[:: max(1, len(P) // sample)]
    Q = Q[:: max(1, len(Q) // sample)]
    return float(np.sqrt(((P[:, None, :] - Q[None, :, :]) ** 2).sum(-1)).min())


def _cube_fit(blob: _Blob, half_size: float, params: DetectorParams) -> CubeDetection | None:
    """The blob registered as a cube, or None when its points are not a cube's."""
    if len(blob.points) < params.min_cube_points:
        return None
    try:
        est = estimate_cube(blob.points, half_size, params.min_cube_points)
    except PerceptionError:
        return None
    centre = est.X_WC.translation()
    d = box_distance(blob.points, half_size, centre, est.yaw)
    inliers = float(np.mean(np.abs(d) < params.inlier_distance))
    if inliers < params.min_inlier_fraction:
        return None
    # The points must cover a good part of the cube (not a small patch of a larger object).
    c, s = math.cos(est.yaw), math.sin(est.yaw)
    q = blob.points[:, :2] - centre[:2]
    along = np.column_stack([c * q[:, 0] + s * q[:, 1], -s * q[:, 0] + c * q[:, 1]])
    span = np.percentile(along, 97, axis=0) - np.percentile(along, 3, axis=0)
    if span.max() < params.min_cube_span * 2 * half_size:
        return None
    return CubeDetection(blob.mask, est, inliers)


def detect_cubes(
    color: np.ndarray,
    depth: np.ndarray,
    K: np.ndarray,
    X_WC: RigidTransform,
    colour: str,
    half_size: float,
    params: DetectorParams | None = None,
) -> list[CubeDetection]:
    """Every cube of ``colour`` and ``half_size`` in the frame, best first (the largest share
    of its points on its fitted box, then the most points); empty when there is none."""
    p = params or DetectorParams()
    depth = _check_frame(color, depth, K, X_WC)
    mask = colour_mask(color, colour)
    found = []
    for blob in _blobs(mask, depth, K, X_WC, p, join=2.0 * half_size):
        fit = _cube_fit(blob, half_size, p)
        if fit is not None:
            found.append(fit)
    return sorted(found, key=lambda f: (-f.inliers, -f.estimate.points))


def detect_cube(
    color: np.ndarray,
    depth: np.ndarray,
    K: np.ndarray,
    X_WC: RigidTransform,
    colour: str,
    half_size: float,
    params: DetectorParams | None = None,
) -> CubeDetection:
    """The cube of ``colour`` and ``half_size`` in the frame (the best fit, when several);
    raises :class:`CubeNotFoundError` when no blob of that colour has a cube's shape."""
    found = detect_cubes(color, depth, K, X_WC, colour, half_size, params)
    if not found:
        blobs = int(cv2.connectedComponents(colour_mask(color, colour).astype(np.uint8))[0]) - 1
        raise CubeNotFoundError(
            f"no {colour} cube (half-size {half_size} m) in view: {blobs} {colour} blob(s), "
            "none with a cube's shape"
        )
    return found[0]


def detect_goal_sphere(
    color, depth, K, X_WC, radius: float, colour: str = "blue", params=None
) -> GoalDetection:
    """The goal sphere of ``radius`` and ``colour``: the blob of that colour whose points lie
    on a sphere of that radius; raises :class:`GoalNotFoundError`."""
    p = params or DetectorParams()
    depth = _check_frame(color, depth, K, X_WC)
    camera = X_WC.translation()
    best = None
    for blob in _blobs(colour_mask(color, colour), depth, K, X_WC, p, join=radius):
        P = blob.points
        if len(P) < p.min_sphere_points:
            continue
        centre = estimate_sphere(P, radius, camera, p.min_sphere_points)
        r = np.linalg.norm(P - centre, axis=1)
        inliers = float(np.mean(np.abs(r - radius) < p.inlier_distance))
        # A sphere's visible points are all within its radius of the centre (a larger blue
        # object's are not), and on its cap.
        if inliers < p.min_inlier_fraction or np.percentile(r, 90) > radius + p.inlier_distance:
            continue
        if best is None or inliers * len(P) > best[0]:
            best = (inliers * len(P), GoalDetection(blob.mask, centre, "sphere"))
    if best is None:
        raise GoalNotFoundError(f"no {colour} goal sphere (radius {radius} m) in view")
    return best[1]


def detect_goal_disc(
    color, depth, K, X_WC, radius: float, colour: str = "pale", params=None
) -> GoalDetection:
    """The goal disc of ``radius`` lying on the table: the pixels of ``colour`` whose points
    lie on the table (within ``disc_band`` above it), the blob whose outline fits a circle
    of that radius, with the others of that colour on the table within it; raises
    :class:`GoalNotFoundError`."""
    p = params or DetectorParams()
    depth = _check_frame(color, depth, K, X_WC)
    pale = colour_mask(color, colour)
    ys, xs = np.nonzero(pale)
    P, ok = _points(depth, K, X_WC, ys, xs)
    low = (P[:, 2] > p.table_height - p.disc_band) & (P[:, 2] < p.table_height + p.disc_band)
    on_table = np.zeros(pale.shape, bool)
    on_table[ys[ok][low], xs[ok][low]] = True
    # The pixels without depth inside the pale region are the disc's too (dropouts): close it.
    on_table = (
        cv2.morphologyEx(
            on_table.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8)
        ).astype(bool)
        & pale
    )
    best = None
    for blob in _blobs(on_table, depth, K, X_WC, p, join=0.5 * radius):
        Q = blob.points[np.abs(blob.points[:, 2] - p.table_height) < p.disc_band]
        if len(Q) < p.min_disc_points:
            continue
        try:
            centre = estimate_disc(Q, radius, p.min_disc_points)
        except PerceptionError:
            continue
        r = np.linalg.norm(Q[:, :2] - centre[:2], axis=1)
        inside = float(np.mean(r < radius + p.inlier_distance))
        # A disc's points fill its circle (a ring does not: the robot's white base, where it
        # meets the table), they reach out to near its rim (a small pale patch, a box's foot,
        # does not), and none lies far outside it.
        cells = np.unique(np.floor(Q[r < radius, :2] / p.disc_cell).astype(int), axis=0)
        coverage = len(cells) * p.disc_cell**2 / (math.pi * radius**2)
        if inside < 0.95 or np.percentile(r, 95) < 0.6 * radius or coverage < p.disc_coverage:
            continue
        if best is None or len(Q) > best[0]:
            best = (len(Q), GoalDetection(blob.mask, centre, "disc"))
    if best is None:
        raise GoalNotFoundError(f"no goal disc (radius {radius} m) on the table in view")
    return best[1]


def detect_goal(
    color, depth, K, X_WC, shapes: Shapes, params=None, shape: str | None = None
) -> GoalDetection:
    """The goal marker of ``shape`` (``sphere``: PickCube's blue marker; ``disc``: PushCube's
    disc on the table), or with None whichever the frame has (the sphere, else the disc)."""
    if shape == "sphere":
        return detect_goal_sphere(color, depth, K, X_WC, shapes.marker_radius, params=params)
    if shape == "disc":
        return detect_goal_disc(color, depth, K, X_WC, shapes.disc_radius, params=params)
    if shape is not None:
        raise PerceptionError(f"a goal marker is a sphere or a disc, not a {shape!r}")
    try:
        return detect_goal_sphere(color, depth, K, X_WC, shapes.marker_radius, params=params)
    except GoalNotFoundError:
        pass
    try:
        return detect_goal_disc(color, depth, K, X_WC, shapes.disc_radius, params=params)
    except GoalNotFoundError:
        raise GoalNotFoundError(
            f"no goal marker in view: neither a blue sphere of radius {shapes.marker_radius} m "
            f"nor a disc of radius {shapes.disc_radius} m on the table"
        ) from None


def rigid_prompt(part: str) -> tuple[str, str | None] | None:
    """What a rigid task's prompt asks for: ``("cube", colour)``, ``("goal", None)``, or None
    for a prompt that names neither (an articulated part)."""
    words = set(part.lower().replace("_", " ").split())
    if words & GOAL_WORDS:
        return "goal", None
    if words & CUBE_WORDS:
        colours = sorted(words & set(COLOURS))
        return "cube", colours[0] if colours else None
    return None


class ColourShapeSegmenter:
    """:class:`~relafford_drake.perception.segmentation.PartSegmenter` for the rigid tasks'
    prompts ("red cube", "green cube", "goal") from colour and known shape (see the module's
    docstring). A cube prompt without a colour ("the cube") takes the best cube of any colour.
    Reads the colour and depth images and the calibration; never a label image."""

    reads_label = False
    segments_every_frame = True

    def __init__(self, shapes: Shapes | None = None, params: DetectorParams | None = None):
        self.shapes = shapes or Shapes()
        self.params = params or DetectorParams()

    def resolve(self, part: str) -> str | None:
        return part.lower().strip() if rigid_prompt(part) is not None else None

    def detect(self, part, color, depth, K, X_WC, shape: str | None = None):
        """The detection answering ``part``: a :class:`CubeDetection` or a
        :class:`GoalDetection` (of ``shape``, ``sphere`` or ``disc``, where the caller knows
        which the task has); raises the not-found errors (or PerceptionError for a prompt
        that names no rigid-task object)."""
        what = rigid_prompt(part)
        if what is None:
            raise PerceptionError(f"{part!r} names no cube and no goal")
        kind, colour = what
        if kind == "goal":
            goal_shape = shape if shape in ("sphere", "disc") else None
            return detect_goal(color, depth, K, X_WC, self.shapes, self.params, goal_shape)
        h = self.shapes.cube_half_size
        if colour is not None:
            return detect_cube(color, depth, K, X_WC, colour, h, self.params)
        found = [
            d
            for c in ("red", "green")
            for d in detect_cubes(color, depth, K, X_WC, c, h, self.params)
        ]
        if not found:
            raise CubeNotFoundError(f"no cube (half-size {h} m) of any colour in view")
        return max(found, key=lambda d: (d.inliers, d.estimate.points))

    def mask(
        self, part, color, label=None, depth=None, K=None, X_WC=None, shape=None, **_
    ) -> np.ndarray:
        """The mask of ``part`` (a goal of ``shape``, when given); empty when it is not in
        view."""
        try:
            return self.detect(part, color, depth, K, X_WC, shape).mask
        except (CubeNotFoundError, GoalNotFoundError):
            return np.zeros(np.asarray(depth).shape[:2], bool)

    def instances(self, part, color, label=None, **frame) -> list[np.ndarray]:
        mask = self.mask(part, color, label, **frame)
        return [mask] if mask.any() else []
