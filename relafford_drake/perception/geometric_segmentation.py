"""A part segmenter that uses no simulator ground truth: RGB-D geometry, colour and priors.

The label image is an oracle (the simulator's per-body ids). This backend answers the same
prompts from the colour and depth images and the camera's calibration alone:

1. **Regions.** The depth image is back-projected into an organised world point image; its
   normals come from central differences over a few pixels. A pixel is a boundary where the
   depth steps (more than ``depth_jump_rel`` of the range, at least ``depth_jump_min``; a
   plane seen at a grazing angle is no step: :func:`depth_steps_of`),
   where the normal turns (more than ``normal_edge_deg``), where the colour has an edge
   (OpenCV's Canny), or where the sensor returned nothing. The rest splits into connected
   regions (OpenCV's connected components): faces of the object, its handle, the table.
2. **Background.** A region that touches the image border (the frame of boundary pixels
   the normals' stencil leaves) starts no object (the table, a wall, the arm at the image's
   edge: the object is set up in view), though it joins one it touches in 3D (the side of a
   cabinet too large for the view); a horizontal region at the table's height (z = 0, the
   robot's own mounting surface) is background.
3. **The object** grows from the region nearest the image's centre through every region
   joined to it in 3D (across a thin boundary, points within ``join_distance``), but not into
   a horizontal region that a joined vertical one stands on and rises from (its support, a
   counter's top). Where the seed was on the support, the lowest such level and everything
   below it (the counter's front) are taken out again.
4. **Parts by priors**, from the part's name (the topology's prompt):
   - a *handle* is a small blob nearer the camera, by more than ``handle_protrusion``, than
     the mean depth of the object's surface around it (it stands off its panel);
   - a *panel* (door, drawer, window) is the region around the handle, else the largest
     region facing the robot;
   - a *lid* (lid, screen, seat) is a slab on top: its face is the horizontal region that is
     largest and highest over the support under the object (``support.py``: a closed laptop
     shows its top, not its base; a toilet's seat lid beats the smaller top of its tank),
     with the rim hanging from it (within ``lid_band``, at most half its height over the
     support); without a horizontal face, the top slab of the object;
   - a *body* (body, base, frame, top) is the rest of the object: less the door and its
     handle where a handle was found, else less the lid;
   - the *crown* (``CROWN_PART``) is what the object holds highest: its pixels within
     ``crown_band`` of its top, where they span at most ``crown_max_extent`` (a faucet's
     cross handle or lever on its column; a cabinet's top is wider and has none). The
     relational layer asks for it where a turning knob stands off no surface.

The front is the side facing the robot's base (at the world origin, the robot's own mounting),
not anything read from the simulator. What the priors get wrong is measured (``relafford eval
perception --segmenter geometric``: mask IoU against the oracle), not hidden: today handles are
mostly missed (a thin bar is nearly all boundary at 640×480), and the seed's image-centre
prior assumes the object is set up in view (the robot's own pixels are taken out of the depth
before, by ``PerceptionSystem``'s self-filter). It is a first frame's segmenter; the tracker still
segments with the scenario's oracle.

The rigid tasks' prompts ("red cube", "green cube", "goal") are answered by colour and known
shape instead (``perception/cube_detection.py``): a cube has no handle, panel or lid.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from pydrake.math import RigidTransform
from scipy.spatial import cKDTree

from relafford_drake.perception.cube_detection import rigid_prompt
from relafford_drake.perception.pointcloud import normals, organised_points, shifted
from relafford_drake.perception.support import estimate_support_from_depth

HANDLE_WORDS = {"handle", "knob", "lever", "button"}
LID_WORDS = {"lid", "screen", "seat", "cover", "flap"}
PANEL_WORDS = {"door", "drawer", "panel"}
WINDOW_WORDS = {"window", "sash", "pane", "windowpane", "casement", "skylight"}
# The prompt for what an object holds highest (a faucet's handle on its column), and how
# near the object's pixels (px) and points (m) what it holds lies.
CROWN_PART = "crown"
CROWN_NEAR_PX = 12
CROWN_NEAR = 0.04


@dataclass(frozen=True)
class GeometricParams:
    """Settings of :class:`GeometricSegmenter` (metres, degrees, pixels)."""

    # Boundaries: a depth step (relative to the range, and absolute), a normal turn (normals
    # from differences over normal_stencil_px), OpenCV Canny's thresholds on the grey image.
    depth_jump_rel: float = 0.015
    depth_jump_min: float = 0.008
    normal_stencil_px: int = 3
    normal_edge_deg: float = 30.0
    canny_low: float = 30.0
    canny_high: float = 90.0
    # Regions: the smallest kept; "horizontal" within this of up; joined across a boundary
    # when their points there are this close.
    min_region_px: int = 30
    # A region is split into its horizontal and other faces when each holds at least this
    # fraction of it and this many pixels.
    mixed_fraction: float = 0.05
    mixed_min_px: int = 300
    horizontal_deg: float = 20.0
    join_distance: float = 0.03
    # Handles: at most this fraction of the object's pixels; standing out of the surface by
    # protrusion..max_standoff (the black-hat over a handle_kernel_px disc), peaking at least
    # handle_min_peak; this fraction of its ring on the object or a boundary, and of the
    # ring's region pixels (the surface it stands out of) on the object; this fraction of its
    # rim a depth step (not a crease). The panel: the ring's region within panel_plane_band of the
    # handle's plane.
    handle_max_fraction: float = 0.12
    handle_protrusion: float = 0.012
    handle_max_standoff: float = 0.12
    handle_kernel_px: int = 31
    handle_on_object: float = 0.6
    panel_plane_band: float = 0.02
    handle_min_peak: float = 0.02
    handle_step_fraction: float = 0.25
    # The lid: the top slab, at most this thick.
    lid_band: float = 0.04
    # The robot's table (its own mounting surface) is background.
    table_height: float = 0.0
    table_tolerance: float = 0.02
    # A vertical region whose bottom is on a horizontal one and whose top is this much higher
    # stands on it (the horizontal one is its support).
    stands_above: float = 0.015
    # A horizontal region carries what is mostly inside its outline and this much higher
    # (a laptop 1–2 cm thick on a stand), when that is at least carried_fraction of its area.
    carried_above: float = 0.008
    carried_fraction: float = 0.15
    # A lid whose body is hidden under it: the support within this of its outline stands in.
    body_ring: float = 0.025
    # What hangs under a horizontal top (a table's drawers), its top edge at most hang_top
    # under the top's level and its bottom at most hang.
    hang: float = 0.3
    hang_top: float = 0.06
    # The object is the cluster (regions joined in 3D) of the region nearest the image's centre,
    # unless a cluster near the centre is this many times larger (area × a centre weight).
    cluster_switch: float = 2.0
    # The crown: the object's pixels within crown_band (m) of its top (its 99th-percentile
    # height), their largest connected piece, when no wider than crown_max_extent (m).
    crown_band: float = 0.025
    crown_max_extent: float = 0.2


@dataclass
class Decomposition:
    """One frame split into regions (``regions``: (H, W) int, 0 = boundary or background)
    and the regions of each role (handle, panel, lid, body: region id lists)."""

    regions: np.ndarray
    roles: dict[str, list[int]]
    # Roles given as pixel masks instead of regions (a lid's body stood in for by the support
    # around it: see ``decompose``).
    pixels: dict[str, np.ndarray] = field(default_factory=dict)

    def mask(self, role: str) -> np.ndarray:
        if role in self.pixels:
            return self.pixels[role]
        ids = self.roles.get(role, [])
        return np.isin(self.regions, ids) if ids else np.zeros(self.regions.shape, bool)


def role_of(part: str) -> str:
    """The prior that answers a prompt: handle, lid, panel, pane (a window's), else body."""
    words = set(part.lower().replace("_", " ").split())
    last = part.lower().split()[-1] if part.split() else ""
    if last in HANDLE_WORDS:
        return "handle"
    if last in LID_WORDS or ("lid" in words):
        return "lid"
    if last in PANEL_WORDS:
        return "panel"
    if last in WINDOW_WORDS:
        return "pane"
    if part.lower().strip() == CROWN_PART:
        return "crown"
    return "body"


def decompose(
    color: np.ndarray | None,
    depth: np.ndarray,
    K: np.ndarray,
    X_WC: RigidTransform,
    params: GeometricParams | None = None,
) -> Decomposition:
    """Regions and roles of one RGB-D frame (see the module's docstring)."""
    p = params or GeometricParams()
    depth = np.asarray(depth, np.float32).reshape(depth.shape[0], depth.shape[1])
    valid = np.isfinite(depth) & (depth > 0)
    # Dropouts (isolated pixels, dark handles) are filled from their valid neighbours, and the
    # sensor's noise is smoothed before differencing (a 5×5 median keeps the edges).
    raw = np.where(valid, depth, 0).astype(np.float32)
    weight = cv2.boxFilter(valid.astype(np.float32), -1, (5, 5), normalize=True)
    mean = cv2.boxFilter(raw, -1, (5, 5), normalize=True) / np.maximum(weight, 1e-6)
    fill = ~valid & (weight >= 0.4)
    raw[fill] = mean[fill]
    valid |= fill
    smooth = cv2.medianBlur(raw, 5)
    valid &= smooth > 0
    P = organised_points(np.where(valid, smooth, np.nan), K, X_WC)
    N = normals(P, X_WC.translation(), p.normal_stencil_px)
    h, w = depth.shape

    # 1. Boundaries: depth jumps, normal turns, colour edges, no return.
    d = np.where(valid, smooth, 10.0).astype(np.float32)
    edges = depth_steps_of(d, valid, p.depth_jump_min, p.depth_jump_rel)
    depth_steps = edges.copy()
    cos_edge = np.cos(np.radians(p.normal_edge_deg))
    for dy, dx in ((0, 2), (2, 0)):
        dots = np.einsum("hwk,hwk->hw", N, shifted(N, dy, dx))
        edges |= ~(np.nan_to_num(dots, nan=1.0) >= cos_edge)
    edges |= ~np.isfinite(N).all(axis=-1)
    if color is not None:
        gray = cv2.cvtColor(
            np.ascontiguousarray(np.asarray(color)[..., :3], np.uint8), cv2.COLOR_RGB2GRAY
        )
        edges |= cv2.Canny(cv2.GaussianBlur(gray, (3, 3), 0), p.canny_low, p.canny_high) > 0
    # Boundaries are closed (dilated a pixel), so that a chain of noisy pixels does not leak
    # one region into another.
    edges = cv2.dilate(edges.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    free = (valid & ~edges).astype(np.uint8)
    count, regions, stats, _ = cv2.connectedComponentsWithStats(free, connectivity=4)
    # A region that holds a sizable horizontal face and a sizable face that is not (a
    # counter's top and its front, joined where the rounded edge between them turns less
    # than ``normal_edge_deg`` per step) is split where its normals change kind.
    level_px = np.nan_to_num(N[..., 2], nan=0.0) >= np.cos(np.radians(p.horizontal_deg))
    split = split_mixed(free, regions, count, level_px, p.mixed_fraction, p.mixed_min_px)
    if split is not None:
        free = split
        count, regions, stats, _ = cv2.connectedComponentsWithStats(free, connectivity=4)

    # 2. Per-region figures; once more when what stands on a counter is only slivers (below).
    sizable_px = max(p.min_region_px, 0.002 * h * w)
    for attempt in (0, 1):
        flat = regions.ravel()
        area = np.bincount(flat, minlength=count).astype(float)
        Pf, Nf = P.reshape(-1, 3), N.reshape(-1, 3)
        good = np.isfinite(Pf).all(axis=1) & np.isfinite(Nf).all(axis=1)
        mean_p = np.zeros((count, 3))
        mean_n = np.zeros((count, 3))
        z_min = np.full(count, np.inf)
        z_max = np.full(count, -np.inf)
        for k in range(3):
            mean_p[:, k] = np.bincount(flat[good], Pf[good, k], minlength=count)
            mean_n[:, k] = np.bincount(flat[good], Nf[good, k], minlength=count)
        n_good = np.maximum(np.bincount(flat[good], minlength=count), 1)
        mean_p /= n_good[:, None]
        mean_n /= np.linalg.norm(mean_n, axis=1, keepdims=True) + 1e-12
        np.minimum.at(z_min, flat[good], Pf[good, 2])
        np.maximum.at(z_max, flat[good], Pf[good, 2])
        x0, y0, bw, bh = stats[:, 0], stats[:, 1], stats[:, 2], stats[:, 3]
        # The normals' stencil leaves a frame of boundary pixels: a region "touches" the border
        # when it reaches that frame.
        m = p.normal_stencil_px + 2
        border = (x0 <= m) | (y0 <= m) | (x0 + bw >= w - m) | (y0 + bh >= h - m)
        horizontal = mean_n[:, 2] >= np.cos(np.radians(p.horizontal_deg))
        candidate = area >= p.min_region_px
        candidate[0] = False
        # The table (the robot's own mounting surface) is background wherever it is seen.
        candidate &= ~(horizontal & (np.abs(mean_p[:, 2] - p.table_height) < p.table_tolerance))

        # 3. The object: from the seed (below), every candidate joined to it in 3D. A support in
        # view (a counter's top) is found by what it carries, not by where the search stops.
        adjacency = _adjacency(regions, P, candidate, p.join_distance)
        # What runs out of the image (the table, a wall, the arm at the image's edge) starts no
        # object: the seed and a rival cluster's seed are sizable regions inside the image. It
        # joins an object it touches in 3D (the side of a cabinet too large for the view).
        sizable = candidate & ~border & (area >= sizable_px)
        if attempt == 0 and not sizable.any():
            # No one region is sizable: an object of slivers (a faucet: its round column and
            # thin spout break up where the noisy normals turn) on a counter that runs out of
            # the image. What stands on the counter, inside its outline, becomes one region.
            standing = _standing_on(P, regions, area, horizontal, candidate, mean_p, p)
            if standing is not None and standing.sum() >= sizable_px:
                rim = cv2.dilate(standing.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
                free = np.where(standing, 1, np.where(rim, 0, free)).astype(np.uint8)
                count, regions, stats, _ = cv2.connectedComponentsWithStats(free, connectivity=4)
                continue
        break
    # The seed is the region nearest the image's centre: the object is set up in view, the
    # arm, where not filtered out of the depth by the caller, is at the image's edge).
    ys, xs = np.nonzero(sizable[regions])
    if len(ys) == 0:
        return Decomposition(regions, {})  # nothing in view but the table and the border
    nearest = np.argmin((xs - w / 2.0) ** 2 + (ys - h / 2.0) ** 2)
    seed = int(regions[ys[nearest], xs[nearest]])
    level = mean_p[:, 2]
    support: set[int] = set()
    clusters = _clusters(adjacency, np.nonzero(candidate)[0])
    if horizontal[seed]:
        # A horizontal seed that carries something (sizable regions higher than it inside its
        # outline: a laptop on a counter) is the support; the seed is the largest of them.
        # (The support's pieces at its level, split by what stands on it, outline it together.)
        flat_at = np.nonzero(candidate & horizontal & (np.abs(level - level[seed]) < 0.01))[0]
        carried = _carried(regions, flat_at, sizable, level, p.stands_above)
        if not carried:
            carried = _carried_slivers(
                regions, flat_at, candidate & ~border, level, area, adjacency, p.stands_above,
                sizable_px,
            )  # fmt: skip
        if carried:
            seed = max(carried, key=lambda r: area[r])
            support = {int(r) for r in flat_at}
    # The seed's cluster (the candidates joined to it in 3D) gives way to a cluster near the
    # centre that is much larger (a cabinet's inside, seen through its opening, is nearest the
    # centre but joined to little), unless that cluster holds the support.
    cy, cx = np.mgrid[0:h, 0:w]
    dist = np.hypot(cx - w / 2.0, cy - h / 2.0).ravel()
    near = np.full(count, np.inf)
    np.minimum.at(near, flat, dist)
    scale = 0.25 * np.hypot(h, w)

    def off_support(members: set) -> set:
        """``members`` less the lowest horizontal member that the others stand on and rise
        from, with nothing that rises above it reaching below it (an object's walls do not
        pass through its support: a box's deck, a cabinet's inner floor are not one), and
        less what is below it (a counter's front)."""
        for r in sorted((r for r in members if horizontal[r]), key=lambda r: level[r]):
            lv = level[r]
            rising = [s for s in members if s != r and z_max[s] > lv + p.stands_above]
            standing = [
                s
                for s in adjacency.get(r, ())
                if s in members and not horizontal[s] and abs(z_min[s] - lv) < 0.02
            ]
            if any(z_max[s] > lv + p.stands_above for s in standing) and all(
                z_min[s] > lv - 0.02 for s in rising
            ):
                return {s for s in members if s != r and z_max[s] > lv + 0.01}
        return set(members)

    def score(cl):
        # A cluster is scored by what it holds off its support (a counter joined to the
        # pedestal standing on it is no part of the object's size).
        cl = off_support(cl) or cl
        return sum(area[r] for r in cl) * np.exp(-((min(near[r] for r in cl) / scale) ** 2))

    mine = next(cl for cl in clusters if seed in cl)
    rivals = [
        cl
        for cl in clusters
        if cl is not mine and not (cl & support) and any(sizable[r] for r in cl)
    ]
    best = max(rivals, key=score, default=None)
    if best is not None and score(best) > p.cluster_switch * score(mine):
        seed = min((r for r in best if sizable[r]), key=lambda r: near[r], default=seed)
    members = set(next(cl for cl in clusters if seed in cl))
    if not support and horizontal[seed]:
        # A support joined to the object in 3D (a stand under a thin laptop, whose sides are
        # too low to stand on it): a horizontal member, lower than the seed, that carries
        # the seed inside its outline, with what it carries at least ``carried_fraction`` of
        # its own area (a knob on a lid is not carried that way).
        for r in sorted((r for r in members if horizontal[r]), key=lambda r: level[r]):
            if level[r] >= level[seed] - p.carried_above:
                break
            flat_at = [q for q in members if horizontal[q] and abs(level[q] - level[r]) < 0.01]
            carried = _carried(regions, flat_at, sizable, level, p.carried_above)
            if seed in carried and sum(area[q] for q in carried) >= p.carried_fraction * sum(
                area[q] for q in flat_at
            ):
                support = {int(q) for q in flat_at}
                break
    if not support and horizontal[seed]:
        # What hangs under a top, inside its outline (a table's apron and drawer fronts under
        # the overhang of its top, too far from its edge to be joined to it in 3D), is the
        # object's too.
        members |= _hanging_under(
            P, regions, seed, members, candidate & ~horizontal, mean_p, z_min, z_max, p
        )
    if not support and not any(horizontal[r] and level[r] >= z_max[seed] for r in members):
        # The object hangs under a top it is not joined to in 3D (a table's apron and drawer
        # fronts under the overhang of its top, the seed one of them; a bin's walls under
        # its overhanging lid): the horizontal region above that a sizable member hangs from
        # (as ``_hanging_under`` says; the seed whatever its height) is the object's, with
        # what is joined to it and what else hangs from it.
        hangers = candidate & ~horizontal
        above = [
            int(r)
            for r in np.nonzero(candidate & horizontal & ~border)[0]
            if r not in members and level[r] >= z_max[seed] - 0.005
        ]
        only_seed = np.zeros(count, bool)
        only_seed[seed] = True
        for top in sorted(above, key=lambda r: -area[r]):
            hung = _hanging_under(P, regions, top, set(), hangers, mean_p, z_min, z_max, p)
            hung_seed = _hanging_under(
                P, regions, top, set(), only_seed, mean_p, z_min, z_max, p, deep=True
            )
            if any(sizable[r] for r in hung & members) or seed in hung_seed:
                joined = next(cl for cl in clusters if top in cl)
                members |= joined | hung
                break
    if support and seed not in support:
        # What the support carries is the object: the support, and what is below it, go.
        top_of_support = max(level[r] for r in support)
        members = {r for r in members if r not in support and z_max[r] > top_of_support + 0.01}
    # The support (the lowest horizontal member that members stand on and rise from) and what
    # is below it go.
    members = off_support(members)
    if not members:
        return Decomposition(regions, {})
    ids = sorted(members)
    total = sum(area[r] for r in ids)

    # 4. Roles. A handle is a small region nearer the camera than the object's surface
    # around it (it stands off its panel); the panel is the member region around it.
    roles: dict[str, list[int]] = {"handle": [], "panel": [], "lid": [], "body": []}
    member_mask = np.isin(regions, ids)
    ox0, oy0 = min(stats[r, 0] for r in ids), min(stats[r, 1] for r in ids)
    ox1 = max(stats[r, 0] + stats[r, 2] for r in ids)
    oy1 = max(stats[r, 1] + stats[r, 3] for r in ids)
    # Stand-off: a handle is a thin structure nearer the camera than the surface around it,
    # a valley of the depth image narrower than ``handle_kernel_px``. The morphological
    # black-hat (closing − image) measures how far each pixel stands out of the surface the
    # closing fills in under it; OpenCV's, on the smoothed depth.
    k = p.handle_kernel_px
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
    filled = np.where(valid, smooth, 0).astype(np.float32)
    filled[~valid] = cv2.dilate(filled, np.ones((5, 5), np.uint8))[~valid]
    closed = cv2.morphologyEx(filled, cv2.MORPH_CLOSE, kernel)
    standoff = valid & (closed - filled > p.handle_protrusion)
    standoff &= (closed - filled) < p.handle_max_standoff
    pad = k // 2
    standoff[: max(0, oy0 - pad)] = False
    standoff[oy1 + pad :] = False
    standoff[:, : max(0, ox0 - pad)] = False
    standoff[:, ox1 + pad :] = False
    standoff = cv2.morphologyEx(
        standoff.astype(np.uint8), cv2.MORPH_OPEN, np.ones((2, 2), np.uint8)
    )
    n_hd, hd, hd_stats, _ = cv2.connectedComponentsWithStats(standoff, connectivity=8)
    handle_ids: list[int] = []
    candidates_h: list[tuple[float, int, int]] = []
    panel: int | None = None  # the region around the handle
    next_id = int(regions.max()) + 1
    for k_hd in range(1, n_hd):
        a_k = hd_stats[k_hd, cv2.CC_STAT_AREA]
        if a_k < p.min_region_px or a_k > p.handle_max_fraction * total:
            continue
        own = hd == k_hd
        if (closed - filled)[own].max() < p.handle_min_peak:
            continue
        ring = (cv2.dilate(own.astype(np.uint8), np.ones((9, 9), np.uint8)) > 0) & ~own
        labels_around = regions[ring & member_mask]
        if len(labels_around) == 0 or not on_object(ring, regions, member_mask, p.handle_on_object):
            continue  # an edge of the silhouette, or a leg before what it stands on
        rim = (cv2.dilate(own.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0) & ~own
        if depth_steps[rim].mean() < p.handle_step_fraction:
            continue  # bounded by a crease, not a step: a convex edge of the object
        best = int(np.bincount(labels_around).argmax())
        standout = float(np.median((closed - filled)[own]))
        candidates_h.append((a_k * standout, k_hd, best))
    # One handle: of the candidates on a region facing the robot (else any), the largest
    # and farthest standing out; the panel is the region around it.
    centre = np.average(mean_p[ids], axis=0, weights=area[ids])
    front = -centre[:2] / (np.linalg.norm(centre[:2]) + 1e-12)
    front3 = np.array([front[0], front[1], 0.0])
    cos_front = np.cos(np.radians(60))
    on_front = [c for c in candidates_h if mean_n[c[2]] @ front3 > cos_front]
    if on_front or candidates_h:
        _, k_hd, best = max(on_front or candidates_h)
        own = hd == k_hd
        regions = np.where(own, next_id, regions)
        handle_ids.append(next_id)
        # The panel is the part of the region around the handle in the handle's plane (a
        # dark, uniform object can come out as one region over several faces).
        ring = (cv2.dilate(own.astype(np.uint8), np.ones((15, 15), np.uint8)) > 0) & ~own
        ring &= regions == best
        pts = P[ring]
        pts = pts[np.isfinite(pts).all(axis=1)]
        if len(pts) >= 20:
            c = pts.mean(axis=0)
            n_plane = np.linalg.svd(pts - c, full_matrices=False)[2][2]
            in_region = regions == best
            off_plane = np.abs(np.nan_to_num((P - c) @ n_plane, nan=1.0)) > p.panel_plane_band
            off_plane |= np.abs(np.nan_to_num(N @ n_plane, nan=0.0)) < np.cos(np.radians(30))
            rest = in_region & off_plane
            if rest.any() and (in_region & ~off_plane).any():
                regions = np.where(rest, next_id + 1, regions)
                ids = ids + [next_id + 1]
                # The new region's figures (the handle's id, next_id, has none: it is never
                # looked up by them).
                q = P[rest]
                q = q[np.isfinite(q).all(axis=1)]
                pad_n = next_id + 2 - len(area)
                area = np.concatenate([area, np.zeros(pad_n)])
                z_min = np.concatenate([z_min, np.full(pad_n, np.inf)])
                z_max = np.concatenate([z_max, np.full(pad_n, -np.inf)])
                area[next_id + 1] = rest.sum()
                if len(q):
                    z_min[next_id + 1], z_max[next_id + 1] = q[:, 2].min(), q[:, 2].max()
        panel = best
    roles["handle"] = handle_ids
    # The regions facing the robot (those split off a panel above have no figures).
    facing = [r for r in ids if r < len(mean_n) and mean_n[r] @ front3 > np.cos(np.radians(50))]
    if panel is not None:
        roles["panel"] = [panel]
    elif facing:
        roles["panel"] = [max(facing, key=lambda r: area[r] * (mean_n[r] @ front3) ** 2)]
    # A window's sash (see _pane).
    roles["pane"] = _pane(regions, facing, mean_p, mean_n, front3) or roles.get("panel", [])
    # The lid: a slab on top of the body, from its face up (see _lid).
    obj_pts = P[np.isin(regions, ids)]
    obj_pts = obj_pts[np.isfinite(obj_pts).all(axis=1)]
    plane = estimate_support_from_depth(depth, K, X_WC, obj_pts, exclude_mask=member_mask)
    roles["lid"] = _lid(ids, area, z_min, z_max, level, horizontal, plane, p.lid_band)
    # The body is what the object's moving part is not: the door and its handle where a
    # handle stands out of the front, else the lid (a box, a laptop, a toilet has no handle).
    taken = set(roles["handle"]) | set(roles["panel"]) if roles["handle"] else set(roles["lid"])
    roles["body"] = [r for r in ids if r not in taken]
    roles["object"] = ids + handle_ids
    pixels = {}
    if support and roles["lid"] and not roles["body"]:
        # The whole object is its lid (a closed laptop on a stand: its base is hidden under
        # the screen): the body the lid closes on stands on the support right under it, so
        # the support's ring around the lid's outline stands in for it (to track, and to
        # hold the hinge's edges, a ring's width beyond the lid's).
        pixels["body"] = _ring_around(
            P, np.isin(regions, roles["lid"]), np.isin(regions, list(support)), p.body_ring
        )
    pixels["crown"] = _crown(P, np.isin(regions, roles["object"]), p.crown_band, p.crown_max_extent)
    return Decomposition(regions, roles, pixels)


def _crown(P: np.ndarray, obj: np.ndarray, band: float, max_extent: float) -> np.ndarray:
    """What the object (``obj``: its member regions' pixels) holds highest: the pixels by it
    (within ``CROWN_NEAR_PX`` of it in the image and ``CROWN_NEAR`` of its points in 3D, so
    that the small regions of a knob's spokes, too small to be members, count) within
    ``band`` of their top, their largest 8-connected piece; none when that spans more than
    ``max_extent`` across (a flat top, not a knob)."""
    out = np.zeros(obj.shape, bool)
    finite = np.isfinite(P).all(axis=-1)
    members = P[obj & finite]
    if len(members) < 20:
        return out
    k = 2 * CROWN_NEAR_PX + 1
    near_px = cv2.dilate(obj.astype(np.uint8), np.ones((k, k), np.uint8)) > 0
    near_px &= finite
    dist, _ = cKDTree(members[:: max(1, len(members) // 4000)]).query(P[near_px])
    by = np.zeros(obj.shape, bool)
    by[near_px] = dist <= CROWN_NEAR
    z = P[..., 2]
    top = float(np.percentile(z[by], 99.0))
    high = (by & (z >= top - band)).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(high, connectivity=8)
    if n <= 1:
        return out
    piece = labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if np.ptp(P[piece][:, :2], axis=0).max() > max_extent:
        return out
    return piece


def on_object(ring: np.ndarray, regions: np.ndarray, member_mask: np.ndarray, fraction: float):
    """Whether a stand-off blob with the pixels ``ring`` around it stands out of the object:
    ``fraction`` of its ring is the object's or a boundary between regions (a handle's
    outline), and ``fraction`` of the ring's region pixels, the surface it stands out of, is
    the object's (a table leg's foot before the counter it stands on, its ring mostly the
    boundaries around the thin leg, stands out of the counter, not the table)."""
    boundary = ring & (regions == 0)
    if (ring & member_mask).sum() + boundary.sum() < fraction * ring.sum():
        return False
    seen = ring & ~boundary
    return bool((seen & member_mask).sum() >= fraction * seen.sum())


def _pane(regions, facing, mean_p, mean_n, front, fill_below=0.5, enclosed_fraction=0.05):
    """A window's sash: when the widest region facing the robot (by its image bounding box) is
    a frame (it fills less than ``fill_below`` of that box, and other facing regions of at least
    ``enclosed_fraction`` of its area lie inside that box: its glass), the enclosed region
    nearest the robot along the panes' normal (``mean_n``, turned to ``front``; not along
    ``front`` itself, which a window set at a slant tilts) of those at least a quarter of the
    largest one's area: a slider's sash runs in the front track, its fixed pane behind. Its
    frame and a sash's stiles are one plane of one colour, which the glass is not. None
    without such a frame."""
    if len(facing) < 2:
        return None
    boxes, area = {}, {}
    for r in facing:
        vs, us = np.nonzero(regions == r)
        if len(us):  # a region whose pixels a handle or a panel split took has none left
            boxes[r] = (us.min(), us.max(), vs.min(), vs.max())
            area[r] = len(us)
    facing = list(boxes)
    if len(facing) < 2:
        return None

    def box_area(r):
        a0, a1, b0, b1 = boxes[r]
        return (a1 - a0 + 1) * (b1 - b0 + 1)

    frame = max(facing, key=box_area)
    u0, u1, v0, v1 = boxes[frame]
    if area[frame] >= fill_below * (u1 - u0 + 1) * (v1 - v0 + 1):
        return None

    def inside(r):
        a0, a1, b0, b1 = boxes[r]
        return a0 >= u0 and a1 <= u1 and b0 >= v0 and b1 <= v1

    enclosed = [
        r for r in facing if r != frame and inside(r) and area[r] >= enclosed_fraction * area[frame]
    ]
    if not enclosed:
        return None
    largest = max(area[r] for r in enclosed)
    panes = [r for r in enclosed if area[r] >= 0.25 * largest]  # seen in perspective
    # The panes' own normal (flat glass; the frame's region also holds some of its sides).
    n = sum(area[r] * mean_n[r] for r in panes)
    n = n if n @ front >= 0.0 else -n
    return [max(panes, key=lambda r: float(mean_p[r] @ n) / np.linalg.norm(n))]


def split_mixed(
    free: np.ndarray,
    regions: np.ndarray,
    count: int,
    level_px: np.ndarray,
    fraction: float,
    min_px: int,
) -> np.ndarray | None:
    """``free`` (the non-boundary pixels, uint8) with a boundary added inside each region of
    ``regions`` that holds both kinds of pixel of ``level_px`` (horizontal or not), each at
    least ``fraction`` of it and ``min_px``: a pixel whose 4-neighbour is of the other kind
    is a boundary there. None when no region is mixed."""
    area_px = np.bincount(regions.ravel(), minlength=count)
    level_count = np.bincount(regions.ravel(), level_px.ravel().astype(float), minlength=count)
    least = np.maximum(fraction * area_px, min_px)
    mixed = (level_count >= least) & (area_px - level_count >= least)
    mixed[0] = False
    if not mixed.any():
        return None
    turn = np.zeros(level_px.shape, bool)
    for dy, dx in ((0, 1), (1, 0), (0, -1), (-1, 0)):
        other = shifted(level_px.astype(np.float32), dy, dx)
        turn |= np.isfinite(other) & ((other > 0.5) != level_px)
    return free & ~(turn & mixed[regions]).astype(np.uint8)


def _hanging_under(P, regions, top, members, candidate, mean_p, z_min, z_max, p, deep=False):
    """Candidate regions outside ``members`` that hang from the horizontal region ``top``:
    their centre under its outline (its points' convex hull in the horizontal plane,
    ``join_distance`` wider), their top edge within ``hang_top`` under its level and their
    bottom at most ``hang`` under it (an apron, a drawer's front; not what the object stands
    on, whose top is the object's bottom); with ``deep``, whatever their bottom (the walls
    of a bin under its overhanging lid)."""
    margin, hang = p.join_distance, (np.inf if deep else p.hang)
    pts = P[regions == top]
    pts = pts[np.isfinite(pts).all(axis=1)]
    if len(pts) < 3:
        return set()
    hull = cv2.convexHull(pts[:, :2].astype(np.float32))
    level = float(np.median(pts[:, 2]))
    out = set()
    for r in np.nonzero(candidate)[0]:
        r = int(r)
        if r in members or not (level - hang <= z_min[r] and z_max[r] < level + 0.005):
            continue
        if z_max[r] < level - p.hang_top:
            continue
        x, y = float(mean_p[r, 0]), float(mean_p[r, 1])
        if cv2.pointPolygonTest(hull, (x, y), True) >= -margin:
            out.add(r)
    return out


def _ring_around(P: np.ndarray, inner: np.ndarray, outer: np.ndarray, width: float) -> np.ndarray:
    """The pixels of ``outer`` whose points lie within ``width`` (m, horizontally) of the
    points of ``inner``: a ring around its outline."""
    a = P[inner]
    a = a[np.isfinite(a).all(axis=1)][::4, :2]
    out = np.zeros(outer.shape, bool)
    if len(a) == 0:
        return out
    ys, xs = np.nonzero(outer)
    b = P[ys, xs]
    ok = np.isfinite(b).all(axis=1)
    d, _ = cKDTree(a).query(np.where(ok[:, None], b[:, :2], 1e6), distance_upper_bound=width)
    near = ok & np.isfinite(d)
    out[ys[near], xs[near]] = True
    return out


def depth_steps_of(
    d: np.ndarray, valid: np.ndarray, jump_min: float, jump_rel: float, plane_fraction=1.0
):
    """Pixels at a step of the depth image ``d`` (m), by threshold max(``jump_min``,
    ``jump_rel`` · d): where the depth jumps that much between neighbours (the 3×3
    morphological gradient) and the surface there is no plane, or where it bends like a step
    even between neighbours. The inverse depth is affine in the pixel coordinates over any
    plane, so its second difference (times d², in metres; along a row, a column, a diagonal)
    measures the bend: over ±1 px against the threshold, over ±2 px against
    ``plane_fraction`` of it. A plane seen at a grazing angle (a box's side, a counter's
    front: centimetres of depth from one pixel to the next) is no step; an occluding edge is,
    and so is a face only a few pixels wide (the side of a slab on a counter)."""
    d = np.asarray(d, np.float32)
    threshold = np.maximum(jump_min, jump_rel * d)
    inv = np.where(valid, 1.0 / np.maximum(d, 1e-6), np.nan).astype(np.float64)

    def bend(k):
        out = np.zeros(d.shape)
        for dy, dx in ((0, k), (k, 0), (k, k), (k, -k)):
            second = shifted(inv, dy, dx) - 2.0 * inv + shifted(inv, -dy, -dx)
            out = np.maximum(out, np.nan_to_num(np.abs(second), nan=0.0))
        return out * d.astype(np.float64) ** 2

    jump = cv2.morphologyEx(d, cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8)) > threshold
    return (bend(1) > threshold) | (jump & (bend(2) > plane_fraction * threshold))


def _lid(ids, area, z_min, z_max, level, horizontal, plane, lid_band) -> list[int]:
    """The lid's regions: its face is the horizontal member that is largest and highest
    (area × height over the support: a toilet's seat lid beats the smaller, higher top of its
    tank), with the other horizontal members at its level (a face split by noise) and the
    members hanging from it (its rim: at most ``lid_band``, and at most half the height of
    the face over the support, below it, and not above it). Heights are over the support
    under the object where one is seen (``plane``): a closed laptop shows its top, not its
    base. Without a horizontal face, the top slab of the object."""
    top = max(z_max[r] for r in ids)
    lowest = min(z_min[r] for r in ids)
    bottom = lowest
    if plane is not None and plane.height <= lowest + 0.02:
        bottom = min(plane.height, lowest)
    faces = [r for r in ids if r < len(horizontal) and horizontal[r] and area[r] > 0]
    if not faces:
        band = min(lid_band, 0.5 * (top - bottom))
        return [r for r in ids if z_min[r] > top - band]
    rise = max(top - bottom, 1e-6)
    face = max(faces, key=lambda r: area[r] * (level[r] - bottom) / rise)
    lv = level[face]
    band = min(lid_band, 0.5 * (lv - bottom))
    flat = [r for r in faces if abs(level[r] - lv) < 0.01]
    hanging = [r for r in ids if r not in flat and z_min[r] > lv - band and z_max[r] < lv + 0.01]
    return sorted(set(flat) | set(hanging))


def _clusters(adjacency: dict[int, set[int]], nodes) -> list[set[int]]:
    """The connected components of the region graph over ``nodes``."""
    nodes = {int(n) for n in nodes}
    out, seen = [], set()
    for n in nodes:
        if n in seen:
            continue
        cl, frontier = {n}, [n]
        while frontier:
            for m in adjacency.get(frontier.pop(), ()):
                if m in nodes and m not in cl:
                    cl.add(m)
                    frontier.append(m)
        seen |= cl
        out.append(cl)
    return out


def _standing_on(P, regions, area, horizontal, candidate, mean_p, p) -> np.ndarray | None:
    """The pixels of what stands on the largest counter in view (a horizontal candidate
    region above the table): higher than its top by more than ``stands_above`` (up to 1 m),
    inside its outline in the image, the largest 8-connected piece after a 3×3 opening (the
    noise's specks go); None without a counter."""
    counters = np.nonzero(
        candidate & horizontal & (mean_p[:, 2] > p.table_height + p.table_tolerance)
    )[0]
    if not len(counters):
        return None
    counter = int(max(counters, key=lambda r: area[r]))
    top = mean_p[counter, 2]
    ys, xs = np.nonzero(regions == counter)
    hull = cv2.convexHull(np.stack([xs, ys], axis=1).astype(np.int32))
    inside = np.zeros(regions.shape, np.uint8)
    cv2.fillConvexPoly(inside, hull, 1)
    z = np.nan_to_num(P[..., 2], nan=-np.inf)
    mask = (inside > 0) & (z > top + p.stands_above) & (z < top + 1.0)
    mask = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if n < 2:
        return None
    return labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))


def _carried(
    regions: np.ndarray, support, sizable: np.ndarray, level: np.ndarray, above: float
) -> list[int]:
    """Sizable regions mostly inside the outline (convex hull) of the horizontal ``support``
    regions (one level), and higher than it by more than ``above``: what it carries."""
    on = np.isin(regions, support)
    ys, xs = np.nonzero(on)
    hull = cv2.convexHull(np.stack([xs, ys], axis=1).astype(np.int32))
    inside = np.zeros(regions.shape, np.uint8)
    cv2.fillConvexPoly(inside, hull, 1)
    inside = (inside > 0) & ~on
    counts = np.bincount(regions[inside], minlength=len(level))
    return [
        int(r)
        for r in np.nonzero(counts)[0]
        if r
        and sizable[r]
        and counts[r] >= 0.5 * (regions == r).sum()
        and level[r] > level[support].max() + above
    ]


def _carried_slivers(regions, support, small, level, area, adjacency, above, sizable_px):
    """What the ``support`` carries when no one region of it is sizable: an object of slivers
    (a faucet's round column, its thin spout and lever, broken up where the normals turn).
    The ``small`` regions inside the support's outline and above it (``_carried``), joined
    among themselves in 3D; the largest such group if it is ``sizable_px`` together, else
    none."""
    inside = set(_carried(regions, support, small, level, above))
    groups = _clusters({r: adjacency.get(r, set()) & inside for r in inside}, sorted(inside))
    groups = [g for g in groups if sum(area[r] for r in g) >= sizable_px]
    return sorted(max(groups, key=lambda g: sum(area[r] for r in g))) if groups else []


def _adjacency(
    regions: np.ndarray, P: np.ndarray, candidate: np.ndarray, join: float
) -> dict[int, set[int]]:
    """Regions that touch across a thin boundary (≤ 7 px in the image) with their points
    within ``join`` (m) of each other there."""
    pairs: dict[int, set[int]] = {}
    for dy, dx in ((0, 7), (7, 0), (0, 4), (4, 0), (5, 5), (5, -5)):
        a = regions
        b = shifted(regions.astype(float), dy, dx)
        pb = shifted(P, dy, dx)
        ok = (a > 0) & np.isfinite(b) & (b > 0) & (a != b)
        ok &= np.linalg.norm(np.nan_to_num(P - pb, nan=1e3), axis=-1) < join
        ra, rb = a[ok], b[ok].astype(int)
        for i, j in set(zip(ra.tolist(), rb.tolist(), strict=True)):
            if candidate[i] and candidate[j]:
                pairs.setdefault(i, set()).add(j)
                pairs.setdefault(j, set()).add(i)
    return pairs


class GeometricSegmenter:
    """:class:`~relafford_drake.perception.segmentation.PartSegmenter` from geometry, colour
    and priors (see the module's docstring); needs ``depth``, ``K`` and ``X_WC``."""

    # The tracker does not ask again each frame: it crops by the predicted pose (tracking.py).
    segments_every_frame = False
    # It never reads the label image (a system may leave that port unevaluated).
    reads_label = False

    def __init__(self, params: GeometricParams | None = None, shapes=None):
        """``shapes`` (``cube_detection.Shapes``): the rigid tasks' known models, for their
        prompts ("red cube", "goal"); the task's defaults when None."""
        from relafford_drake.perception.cube_detection import ColourShapeSegmenter

        self._params = params or GeometricParams()
        self._cache: tuple | None = None
        self.rigid = ColourShapeSegmenter(shapes)

    def resolve(self, part: str) -> str | None:
        return part.lower().strip() or None

    def decomposition(self, color, depth, K, X_WC) -> Decomposition:
        # The same frame (its buffer, shape and a sample of its values) is decomposed once.
        key = (
            depth.__array_interface__["data"][0],
            depth.shape,
            float(np.nansum(depth[::37, ::41])),
        )
        if self._cache is None or self._cache[0] != key:
            self._cache = (key, decompose(color, depth, K, X_WC, self._params))
        return self._cache[1]

    def mask(self, part, color, label, depth=None, K=None, X_WC=None, prompts=(), shape=None, **_):
        """The part's mask; a body is the object less the roles of the other ``prompts``
        (the frame's other part names), or, without prompts, less the door and its handle
        where a handle was found, else less the lid. A rigid task's prompt (a cube, the goal,
        of ``shape`` where the caller knows it) is answered by colour and known shape
        (``cube_detection.ColourShapeSegmenter``)."""
        if depth is None or K is None or X_WC is None:
            raise ValueError("GeometricSegmenter needs the depth image and the calibration")
        depth = np.asarray(depth).reshape(depth.shape[0], depth.shape[1])
        if rigid_prompt(part) is not None:  # a rigid task's cube or goal: colour and shape
            return self.rigid.mask(part, color, depth=depth, K=K, X_WC=X_WC, shape=shape)
        dec = self.decomposition(color, depth, K, X_WC)
        role = role_of(part)
        others = {role_of(q) for q in prompts if q != part} - {"body"}
        if role != "body" or not others or role in dec.pixels:
            return dec.mask(role)
        taken = set().union(*(dec.roles.get(r, []) for r in others))
        body = np.isin(dec.regions, [r for r in dec.roles.get("object", []) if r not in taken])
        for r in others & dec.pixels.keys():
            body &= ~dec.pixels[r]  # a role given as pixels (the crown)
        return body
