"""`relafford eval perception`: the first frame's perception, per segmenter and corruption.

    relafford eval perception [--scenes N] [--seed-base S] [--segmenter label|geometric]
                              [--corruption NAME] [--distractors N] [--object X ...]
                              [--instruction TEXT] [--objects DIR [--only ID,ID]]
                              [--json] [--out FILE.jsonl]

``--objects DIR`` runs every PartNet-Mobility folder under DIR (or the ``--only`` ids), one
scene each on ``--seed-base``, each with an instruction composed from the knowledge base's
default relation for its category (``meta.json``'s ``model_cat``), or, where K has none, the
instruction of DIR's README table. Its conditions are ``clean`` (the oracle, the reference of
the pose errors) and ``depth_noise`` (the segmenter under test on the depth sensor's noise
model, the scenario's own figures switched on explicitly), unless ``--corruption`` names one.
It prints a table per object (mask IoU of primary and anchor against the label image, both
parts' pose errors, the axis against the simulator's joint, the oracle's axis beside it) with
its medians over objects and how many were found. Where the primary is an "X handle" and the
segmenter finds no handle (real doors mostly carry theirs in the door's own mesh), the
primary is the panel X, as the caller falls back (``primary_fallback`` in the row).

For N scenes drawn across the procedural categories (scene i is category i mod 13 on seed S +
i; or across the ``--object`` categories and PartNet-Mobility folders), the station renders the
perception camera's first frame once. Then, for each condition, the relational graph is built
from that frame exactly as the PerceptionSystem builds it, with the sensor corruption applied
in between:

- ``clean``: noise-free depth, exact calibration, the oracle (label-image) masks: the reference;
- ``depth_noise``: the depth camera's noise and dropouts (``scenes/depth_sensor.py``);
- ``calibration``: depth noise and a camera calibration 1 cm and 1° off;
- ``erode``, ``dilate``, ``boundary``: depth noise and the masks eroded or dilated by 3 px,
  or with their boundary pixels flipped at random (a segmenter's usual errors);
- ``missed_part``: depth noise and the primary part not found at all (the expected outcome is
  a named perception failure, counted, never a pose);
- ``occlusion``: depth noise and a real occluder (``scenes/occluder.py``) hiding 30 % of the
  task (primary) part's pixels in the first frame: a station of its own (the same category and
  seed, ``Scenario.occlusion = 0.3``), rendered only when the condition is asked for. The row
  records the fraction the panel hid (``occluded_fraction``, as the station measured it);
- ``clutter``: depth noise and 3 more distractor objects than the other conditions' scene
  (``Scenario.distractors``; ``scenes/distractors.py`` stands them in the perception camera's
  view), again a station of its own. The row records how many were placed
  (``distractors_placed``) and how many distractor bodies the label image shows
  (``distractors_visible``);
- ``model_based`` and ``model_free``: part registration on noisy depth, a known mesh with no
  guess and fused models tracked through a joint step and a knock (``bench/registration.py``
  says what each measures); they add their own fields and table.

The occluder is welded and the distractors draw from a random stream of their own, so the
object stands exactly where it stands in the ``clean`` scene (checked per scene: the rows of
those two conditions record ``placement_identical``, the ground-truth root poses compared; where
they differ, the clean reference poses are carried to the object's new place, X_WO' X_WO⁻¹,
and the IoU against the clean frame is not computed, its pixels no longer lining up).

Measured per condition, for the primary and the anchor:
- pose error: the part's box centre (cm) and orientation (deg, the box's symmetries factored
  out) against the same estimator on the ``clean`` frame. A single view sees a part's front,
  so even the clean box is not the CAD part's box; this isolates what the corruption costs;
- the joint axis against the simulator's joint (angle, and line distance for a hinge), the
  figure that decides the task, absolute;
- mask IoU against the oracle's masks of the same image (1 for the oracle itself). Under
  ``occlusion`` and ``clutter`` that image is the condition's own, so the oracle's mask is what
  stays visible; ``{part}_iou_unoccluded`` is the same mask against the clean frame's oracle
  mask (the whole part), which is what the occluder costs the mask;
- registration success: a graph built, no PerceptionError;
- the tracker's rate: segmentation and ICP of one frame per part (rendering excluded).

Rows are appended to ``--out`` (one JSON line per scene and condition, fsync'd), so a killed
run resumes. Ground truth (the label image, the true joint) is read here for scoring only.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from relafford_drake.bench.axes import CATEGORY_INSTRUCTIONS
from relafford_drake.bench.registration import (
    REGISTRATION_CONDITIONS,
    format_registration_table,
    model_based_row,
    model_free_row,
    render_frame,
    summarize_registration,
)
from relafford_drake.bench.stats import median, p90
from relafford_drake.config import SEGMENTERS
from relafford_drake.errors import RelaffordError, ScenarioError

CONDITIONS = (
    "clean",
    "depth_noise",
    "calibration",
    "erode",
    "dilate",
    "boundary",
    "missed_part",
    "occlusion",
    "clutter",
    "model_based",
    "model_free",
)
OCCLUSION = 0.3  # the fraction of the task part the occlusion condition's panel hides
CLUTTER_DISTRACTORS = 3  # the clutter condition's distractors, beyond --distractors
CALIBRATION_ERROR = (0.01, 1.0)  # m, deg
MASK_PIXELS = 3


def box_rotation_error_deg(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Angle (deg) between two box orientations, minimised over the 24 rotations that map
    a box's axes onto each other (which axis is x is a labelling, not an orientation)."""
    from relafford_drake.perception.registration import AXIS_ROTATIONS, least_turn_deg

    return least_turn_deg(R_a, R_b, AXIS_ROTATIONS)


def iou(a: np.ndarray, b: np.ndarray) -> float | None:
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    union = (a | b).sum()
    return None if union == 0 else float((a & b).sum() / union)


class CorruptedSegmenter:
    """A segmenter's masks with a seeded corruption: ``erode``/``dilate`` by ``pixels``,
    ``boundary`` (each boundary pixel flipped with probability 0.5), ``missed_part`` (the
    ``missed`` parts are never found: the primary, and the panel a missed handle falls back
    on)."""

    def __init__(self, base, kind: str, rng: np.random.Generator, missed=(), pixels=3):
        missed = (missed,) if isinstance(missed, str) else tuple(missed)
        self._base, self._kind, self._rng, self._missed = base, kind, rng, missed
        self._kernel = np.ones((2 * pixels + 1, 2 * pixels + 1), np.uint8)

    def __getattr__(self, name):  # resolve(), parts, ...
        return getattr(self._base, name)

    def _corrupt(self, part: str, mask: np.ndarray) -> np.ndarray:
        import cv2

        m = np.asarray(mask, np.uint8)
        if self._kind == "missed_part" and part in self._missed:
            return np.zeros(m.shape, bool)
        if self._kind == "erode":
            return cv2.erode(m, self._kernel) > 0
        if self._kind == "dilate":
            return cv2.dilate(m, self._kernel) > 0
        if self._kind == "boundary":
            ring = cv2.morphologyEx(m, cv2.MORPH_GRADIENT, self._kernel) > 0
            flip = ring & (self._rng.random(m.shape) < 0.5)
            return np.asarray(mask, bool) ^ flip
        return np.asarray(mask, bool)

    def mask(self, part, color, label, **frame):
        return self._corrupt(part, self._base.mask(part, color, label, **frame))

    def instances(self, part, color, label, **frame):
        from relafford_drake.perception.segmentation import instance_masks

        masks = instance_masks(self._base, part, color, label, **frame)
        return [self._corrupt(part, m) for m in masks]


def _graph_row(graph, reference, gt, X_WO, X_moved=None) -> dict:
    """The graph's figures; ``X_moved`` carries the reference's poses to where the object
    stands in this frame's scene (None: where it stood in the reference's)."""
    from relafford_drake.evaluation import axis_errors

    angle, dist = axis_errors(graph, gt.object.joint, X_WO)
    row = {"axis_error_deg": round(angle, 3), "axis_distance_cm": _r(dist)}
    if reference is not None:
        for part in ("primary", "anchor"):
            a, b = getattr(graph, part).X_WB, getattr(reference, part).X_WB
            if X_moved is not None:
                b = X_moved @ b
            row[f"{part}_translation_cm"] = round(
                100 * float(np.linalg.norm(a.translation() - b.translation())), 3
            )
            row[f"{part}_rotation_deg"] = round(
                box_rotation_error_deg(a.rotation().matrix(), b.rotation().matrix()), 3
            )
        X_WG_ref = reference.X_WG if X_moved is None else X_moved @ reference.X_WG
        row["grasp_cm"] = round(
            100 * float(np.linalg.norm(graph.X_WG.translation() - X_WG_ref.translation())), 3
        )
    return row


def _r(x, n=3):
    return None if x is None else round(float(x), n)


@dataclass
class _Frame:
    """A station's first frame from the perception camera, and what the simulator knows of
    it (scoring only)."""

    station: object
    rgb: np.ndarray
    depth: np.ndarray
    label: np.ndarray
    calib: object
    X_WO: object  # the object's true root pose


def _first_frame(scenario) -> _Frame:
    from relafford_drake.scenes.station import make_station

    station = make_station(scenario)
    camera = scenario.perception.camera
    context = station.diagram.CreateDefaultContext()
    rgb, depth, label = render_frame(station, context, camera)
    return _Frame(
        station=station,
        rgb=rgb,
        depth=depth,
        label=label,
        calib=station.calibrations[camera],
        X_WO=station.ground_truth.root_pose(context),
    )


def distractor_labels(station) -> list[int]:
    """The render labels (body indices) of the distractors ``scenes/distractors.py`` placed."""
    plant, out = station.plant, []
    while plant.HasBodyNamed(f"distractor_{len(out)}"):
        out.append(int(plant.GetBodyByName(f"distractor_{len(out)}").index()))
    return out


def evaluate_scene(
    category: str,
    seed: int,
    segmenter_name: str,
    conditions=CONDITIONS,
    distractors: int = 0,
    instruction: str | None = None,
) -> list[dict]:
    """One scene's rows, one per condition (see the module's docstring), with ``distractors``
    random objects scattered on the table around the object. The ``occlusion`` and ``clutter``
    conditions render a station of their own, built only when asked for. ``category`` is a
    procedural category or a PartNet-Mobility folder (then ``instruction`` names its task;
    a category's default is its benchmark instruction)."""
    import dataclasses

    from relafford_drake.knowledge.grounding import ground_topology
    from relafford_drake.perception.pointcloud import depth_to_points
    from relafford_drake.perception.relational import (
        build_relational_graph,
        graph_prompts,
        panel_part_name,
        primary_mask_or_panel,
    )
    from relafford_drake.perception.segmentation import LabelImageSegmenter, make_segmenter
    from relafford_drake.perception.tracking import TemplateTracker, predicted_part_points
    from relafford_drake.scenes.depth_sensor import (
        CalibrationError,
        DepthNoise,
        corrupt_depth,
        perturb_calibration,
    )
    from relafford_drake.scenes.scenario import load_scenario
    from relafford_drake.systems.topology_source import TopologySource

    if instruction is None:
        if category not in CATEGORY_INSTRUCTIONS:
            raise ScenarioError(f"{category!r} needs an instruction (--instruction)")
        instruction = CATEGORY_INSTRUCTIONS[category]
    # The frame is rendered noise-free whatever the scenario's default (the conditions add
    # the sensor model explicitly, with the scenario's own noise figures).
    scenario = load_scenario(
        "microwave",
        scenario_text="{depth_noise: {enabled: false}}",
        seed=seed,
        object=category,
        instruction=instruction,
        distractors=distractors,
    )
    scene_overrides = {
        "occlusion": {"occlusion": OCCLUSION},
        "clutter": {"distractors": distractors + CLUTTER_DISTRACTORS},
    }
    clean = _first_frame(scenario)
    station = clean.station
    oracle = LabelImageSegmenter(station.part_labels)
    topology = ground_topology(TopologySource(instruction).topology, instruction, oracle.resolve)
    noise = dataclasses.replace(scenario.depth_noise or DepthNoise(), enabled=True)
    parts = ("primary", "anchor")

    def scored(frame):
        """The frame, the oracle's masks of it, and the segmenter under test on its scene."""
        truth = {p: oracle.mask(getattr(topology, p), frame.rgb, frame.label) for p in parts}
        return frame, truth, make_segmenter(segmenter_name, frame.station.part_labels)

    frames = {"clean": scored(clean)}

    def frame_of(condition):
        name = condition if condition in scene_overrides else "clean"
        if name not in frames:
            frames[name] = scored(
                _first_frame(dataclasses.replace(scenario, **scene_overrides[name]))
            )
        return frames[name]

    base = {
        "category": category,
        "seed": seed,
        "segmenter": segmenter_name,
        "distractors": distractors,
    }
    reference = None
    rows = []
    for condition in conditions:
        frame, truth, segmenter = frame_of(condition)
        gt, calib, rgb, label = frame.station.ground_truth, frame.calib, frame.rgb, frame.label
        K = calib.intrinsics()
        row = {**base, "condition": condition}
        X_moved = None
        if condition in scene_overrides:
            same = bool(np.abs(frame.X_WO.GetAsMatrix4() - clean.X_WO.GetAsMatrix4()).max() < 1e-9)
            row["placement_identical"] = same
            if not same:
                X_moved = frame.X_WO @ clean.X_WO.inverse()
        if condition == "occlusion":
            row["occluded_fraction"] = _r(frame.station.occlusion)
        if condition == "clutter":
            ids = distractor_labels(frame.station)
            row["distractors_placed"] = len(ids)
            row["distractors_visible"] = int(np.isin(ids, np.unique(label)).sum())
        rng = np.random.default_rng([seed, CONDITIONS.index(condition)])
        d = frame.depth if condition == "clean" else corrupt_depth(frame.depth, rgb, noise, rng)
        X_WC = calib.X_PC
        if condition == "calibration":
            X_WC = perturb_calibration(calib, CalibrationError(*CALIBRATION_ERROR), rng).X_PC
        seg = oracle if condition == "clean" else segmenter
        if condition in ("erode", "dilate", "boundary", "missed_part"):
            missed = (topology.primary, panel_part_name(topology.primary) or topology.primary)
            seg = CorruptedSegmenter(seg, condition, rng, missed=missed)
        frame_args = {"depth": d, "K": K, "X_WC": X_WC}
        # The masks the graph is built from: asked with the graph's prompts (a segmenter that
        # splits an object answers its body with what the other prompts leave).
        prompts = graph_prompts(topology)
        t0 = time.perf_counter()
        masks = {
            p: seg.mask(getattr(topology, p), rgb, label, **frame_args, prompts=prompts)
            for p in truth
        }
        task = topology
        if condition != "missed_part":
            # The panel where no handle is seen, as the pipeline falls back.
            mask, shown = primary_mask_or_panel(
                topology, seg, rgb, label, {**frame_args, "prompts": prompts}
            )
            if shown != topology.primary and mask.any():
                task = dataclasses.replace(topology, primary=shown)
                masks["primary"] = mask
                row["primary_fallback"] = shown
        row["segment_ms"] = round(1e3 * (time.perf_counter() - t0), 2)
        for p, m in masks.items():
            row[f"{p}_iou"] = _r(iou(m, truth[p]))
            if condition in scene_overrides:
                whole = frames["clean"][1][p]
                row[f"{p}_iou_unoccluded"] = None if X_moved is not None else _r(iou(m, whole))
        try:
            t0 = time.perf_counter()
            graph = build_relational_graph(task, seg, rgb, d, label, K, X_WC)
            row["perception_ms"] = round(1e3 * (time.perf_counter() - t0), 2)
        except RelaffordError as e:
            rows.append({**row, "registered": False, "failure": f"{type(e).__name__}: {e}"})
            continue
        if condition == "clean":
            reference = graph
        row.update(
            registered=True, failure=None, **_graph_row(graph, reference, gt, frame.X_WO, X_moved)
        )
        if condition in REGISTRATION_CONDITIONS:
            context = frame.station.diagram.CreateDefaultContext()
            if condition == "model_based":
                measure = partial(
                    model_based_row, frame.station, context, task, seg, frame_args, rgb, label
                )
            else:
                measure = partial(
                    model_free_row,
                    scenario,
                    frame.station,
                    context,
                    task,
                    graph,
                    seg,
                    frame_args,
                    rgb,
                    label,
                    oracle,
                    rng,
                )
            try:
                row.update(measure())
            except (RelaffordError, RuntimeError) as e:  # RuntimeError: Open3D's, recorded
                row.update(model_registered=False, registration_failure=f"{type(e).__name__}: {e}")
        if condition == "depth_noise":
            # One tracker frame per part: segment, back-project, ICP from a 1 cm-off guess.
            from pydrake.math import RigidTransform

            # A segmenter of the first frame only is not asked again: the tracker crops the
            # frame by the predicted pose (as the PoseTracker does).
            by_prediction = not getattr(seg, "segments_every_frame", True)
            for p in parts:
                template = getattr(graph, p).points_W
                tracker = TemplateTracker(template)
                guess = RigidTransform([0.01, 0.0, 0.0])
                t0 = time.perf_counter()
                if by_prediction:
                    pts = predicted_part_points(
                        d, K, X_WC, tracker.points, guess, voxel=tracker.voxel
                    )
                else:
                    mask = seg.mask(getattr(task, p), rgb, label, **frame_args)
                    pts = depth_to_points(d, K, X_WC, mask)
                tracker.register(pts, guess)
                row[f"{p}_tracker_hz"] = round(1.0 / (time.perf_counter() - t0), 1)
        rows.append(row)
    return rows


def summarize(rows: list[dict]) -> list[dict]:
    """Per segmenter and condition: medians and p90s of the figures, and the success rate."""
    out = []
    keys = sorted(
        {(r["segmenter"], r["condition"]) for r in rows},
        key=lambda k: (k[0], CONDITIONS.index(k[1]) if k[1] in CONDITIONS else 99),
    )
    for segmenter, condition in keys:
        rs = [r for r in rows if r["segmenter"] == segmenter and r["condition"] == condition]
        ok = [r for r in rs if r.get("registered")]
        s = {
            "segmenter": segmenter,
            "condition": condition,
            "n": len(rs),
            "registered": round(len(ok) / len(rs), 3) if rs else None,
        }
        for f in (
            "primary_translation_cm",
            "primary_rotation_deg",
            "anchor_translation_cm",
            "anchor_rotation_deg",
            "axis_error_deg",
            "axis_distance_cm",
            "grasp_cm",
        ):
            s[f"{f}_median"] = _r(median([r.get(f) for r in ok]))
            s[f"{f}_p90"] = _r(p90([r.get(f) for r in ok]))
        for f in (
            "primary_iou",
            "anchor_iou",
            "primary_tracker_hz",
            "anchor_tracker_hz",
            "segment_ms",
            "primary_iou_unoccluded",
            "anchor_iou_unoccluded",
            "occluded_fraction",
            "distractors_placed",
            "distractors_visible",
        ):
            s[f"{f}_median"] = _r(median([r.get(f) for r in rs]))
        # Scenes where the condition's own station put the object elsewhere than the clean one.
        s["placement_moved"] = sum(r.get("placement_identical") is False for r in rs)
        out.append(s)
    return out


def format_table(summary: list[dict]) -> str:
    def f(x, unit=""):
        return "-" if x is None else f"{x:.2f}{unit}"

    lines = [
        "pose errors vs the clean oracle frame (median / p90); axis vs the true joint (median);",
        "IoU vs the oracle's masks of the condition's own image (occlusion: what stays visible;",
        "IoU whole P: the primary vs its clean, unoccluded mask); scene: the fraction the",
        "occluder hid, or distractors seen / placed (medians)",
        f"{'segmenter':9s} {'condition':12s} {'n':>3s} {'reg':>5s} {'primary cm':>12s} "
        f"{'primary °':>12s} {'anchor cm':>12s} {'anchor °':>12s} {'axis °':>7s} "
        f"{'axis cm':>7s} {'IoU P/A':>10s} {'track Hz P/A':>13s} {'IoU whole P':>11s} "
        f"{'scene':>11s}",
    ]
    for s in summary:

        def mp(name, s=s):
            return f"{f(s[name + '_median'])}/{f(s[name + '_p90'])}"

        hz = (
            f"{f(s['primary_tracker_hz_median'])}/{f(s['anchor_tracker_hz_median'])}"
            if s["primary_tracker_hz_median"]
            else "-"
        )
        scene = "-"
        if s["occluded_fraction_median"] is not None:
            scene = f"hid {f(s['occluded_fraction_median'])}"
        elif s["distractors_placed_median"] is not None:
            scene = f"{f(s['distractors_visible_median'])}/{f(s['distractors_placed_median'])} seen"
        lines.append(
            f"{s['segmenter']:9s} {s['condition']:12s} {s['n']:3d} {f(s['registered']):>5s} "
            f"{mp('primary_translation_cm'):>12s} {mp('primary_rotation_deg'):>12s} "
            f"{mp('anchor_translation_cm'):>12s} {mp('anchor_rotation_deg'):>12s} "
            f"{f(s['axis_error_deg_median']):>7s} {f(s['axis_distance_cm_median']):>7s} "
            f"{f(s['primary_iou_median']) + '/' + f(s['anchor_iou_median']):>10s} {hz:>13s} "
            f"{f(s['primary_iou_unoccluded_median']):>11s} {scene:>11s}"
        )
    moved = [s for s in summary if s["placement_moved"]]
    for s in moved:
        lines.append(
            f"{s['condition']}: in {s['placement_moved']} scene(s) the object stood elsewhere "
            "than in the clean scene; its reference poses were moved with it"
        )
    return "\n".join(lines)


# --objects DIR: the figures of the per-object table, from the condition under test's rows.
OBJECT_FIELDS = (
    "primary_iou",
    "anchor_iou",
    "primary_translation_cm",
    "primary_rotation_deg",
    "anchor_translation_cm",
    "anchor_rotation_deg",
    "axis_error_deg",
    "axis_distance_cm",
)
# The verb that asks for a relation's action in an instruction composed from K.
ACTION_VERBS = {"pull": "pull out", "twist": "unscrew", "rotate": "open", "lift": "lift"}


def partnet_folders(root: str | Path, only: list[str] | None = None) -> list[Path]:
    """The PartNet-Mobility folders (those with a ``mobility.urdf``) under ``root``: the
    ``only`` ids in that order, else all of them in the order of the folder's README table
    (``| id | ...`` rows) where it has one, then by name."""
    root = Path(root)
    if not root.is_dir():
        raise ScenarioError(f"--objects {str(root)!r} is not a folder")
    found = {f.name: f for f in sorted(root.iterdir()) if (f / "mobility.urdf").is_file()}
    if only:
        missing = [i for i in only if i not in found]
        if missing:
            raise ScenarioError(f"--only: no PartNet-Mobility folder {missing[0]!r} in {root}")
        return [found[i] for i in only]
    table = list(readme_instructions(root))
    return [found[i] for i in table if i in found] + [f for i, f in found.items() if i not in table]


def readme_instructions(root: Path) -> dict[str, str]:
    """id → instruction from the ``| id | category | ... | instruction |`` table of the
    folder's README.md (empty without one)."""
    readme = Path(root) / "README.md"
    out: dict[str, str] = {}
    if not readme.is_file():
        return out
    for line in readme.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 3 and cells[0].isdigit():
            out[cells[0]] = cells[-1]
    return out


def kb_instruction(folder: Path) -> str | None:
    """An instruction for the folder's category (``meta.json``'s ``model_cat``) from the
    knowledge base: its default relation, asked for in words that K resolves back to that
    relation; None where K has no such category or no words that do."""
    from relafford_drake.errors import RelaffordError
    from relafford_drake.knowledge import resolve_topology
    from relafford_drake.knowledge.kb import load_knowledge_base

    try:
        cat_name = json.loads((Path(folder) / "meta.json").read_text())["model_cat"]
    except (OSError, ValueError, KeyError):
        return None
    kb = load_knowledge_base()
    category = next((c for c in kb.categories.values() if c.partnet == cat_name), None)
    if category is None:
        return None
    entry = category.default
    r = entry.relation
    verb = ACTION_VERBS.get(r.action.value, "open")
    for word in (*entry.words, r.primary):
        noun = " ".join(w for w in word.split() if w not in category.name.split())
        for text in (f"{verb} the {category.name} {noun}".strip(), f"open the {category.name}"):
            try:
                t = resolve_topology(text)[0]
            except RelaffordError:
                continue
            if (t.category, t.primary, t.anchor, t.joint) == (
                category.name,
                r.primary,
                r.anchor,
                r.joint,
            ):
                return text
    return None


def object_instruction(folder: Path, table: dict[str, str]) -> tuple[str, str]:
    """(instruction, where it came from: ``kb`` or ``readme``) for a PartNet-Mobility folder."""
    text = kb_instruction(folder)
    if text:
        return text, "kb"
    if folder.name in table:
        return table[folder.name], "readme"
    raise ScenarioError(f"no instruction for {str(folder)!r}: K has none for its category")


def object_rows(rows: list[dict], condition: str) -> list[dict]:
    """One row per object: the figures of ``condition`` (the segmenter under test), and the
    oracle's axis errors on the clean frame beside them (``oracle_axis_*``)."""
    clean = {(r["category"], r["seed"]): r for r in rows if r["condition"] == "clean"}
    out = []
    for r in rows:
        if r["condition"] != condition or "object" not in r:
            continue
        ref = clean.get((r["category"], r["seed"]), {})
        out.append(
            {
                **{k: r.get(k) for k in ("object", "partnet_category", "seed", "registered")},
                **{k: r.get(k) for k in OBJECT_FIELDS},
                "oracle_axis_error_deg": ref.get("axis_error_deg"),
                "oracle_axis_distance_cm": ref.get("axis_distance_cm"),
                "primary_fallback": r.get("primary_fallback"),
                "failure": r.get("failure"),
            }
        )
    return out


def format_object_table(per_object: list[dict], segmenter: str, condition: str) -> str:
    """The per-object table and its medians over objects (IoU over all of them, poses and
    axes over those whose graph was built)."""

    def f(x):
        return "-" if x is None else f"{x:.2f}"

    head = (
        f"{'object':>8s} {'category':14s} {'IoU P':>6s} {'IoU A':>6s} {'P cm':>6s} {'P °':>6s} "
        f"{'A cm':>6s} {'A °':>6s} {'axis °':>7s} {'axis cm':>7s} {'orc °':>6s} {'orc cm':>6s}  "
        "note"
    )
    lines = [
        f"per object: {segmenter} on {condition} (IoU vs the label image; P/A poses vs the "
        "clean oracle frame's; axis vs the simulator's joint; orc: the oracle on the clean frame)",
        head,
    ]
    for o in per_object:
        fallback = o["primary_fallback"]
        note = o["failure"] or (f"primary = {fallback}" if fallback else "")
        lines.append(
            f"{o['object']:>8s} {str(o['partnet_category'])[:14]:14s} {f(o['primary_iou']):>6s} "
            f"{f(o['anchor_iou']):>6s} {f(o['primary_translation_cm']):>6s} "
            f"{f(o['primary_rotation_deg']):>6s} {f(o['anchor_translation_cm']):>6s} "
            f"{f(o['anchor_rotation_deg']):>6s} {f(o['axis_error_deg']):>7s} "
            f"{f(o['axis_distance_cm']):>7s} {f(o['oracle_axis_error_deg']):>6s} "
            f"{f(o['oracle_axis_distance_cm']):>6s}  {note[:60]}"
        )
    found = [o for o in per_object if o["registered"]]

    def med(k, rs):
        return f(median([o[k] for o in rs]))

    lines.append(
        f"{'median':>8s} {f'{len(found)}/{len(per_object)} found':14s} "
        f"{med('primary_iou', per_object):>6s} {med('anchor_iou', per_object):>6s} "
        + " ".join(
            f"{med(k, found):>{w}s}"
            for k, w in zip(OBJECT_FIELDS[2:], (6, 6, 6, 6, 7, 7), strict=True)
        )
        + f" {med('oracle_axis_error_deg', per_object):>6s} "
        f"{med('oracle_axis_distance_cm', per_object):>6s}"
    )
    return "\n".join(lines)


def _key(row: dict) -> tuple:
    return (
        row["category"],
        int(row["seed"]),
        row["segmenter"],
        row["condition"],
        int(row.get("distractors", 0)),
    )


def run(args: argparse.Namespace) -> int:
    """The command (``relafford eval perception``); exit 2 with one line for bad arguments."""
    from relafford_drake.scenes.objects import categories

    if args.scenes <= 0:
        raise ScenarioError(f"--scenes must be positive, got {args.scenes}")
    distractors = int(getattr(args, "distractors", 0) or 0)
    if distractors < 0:
        raise ScenarioError(f"--distractors must be ≥ 0, got {distractors}")
    if args.segmenter not in SEGMENTERS:
        raise ScenarioError(f"unknown segmenter {args.segmenter!r}; use {', '.join(SEGMENTERS)}")
    objects_dir = getattr(args, "objects", None)
    # Over a folder of real objects the segmenter is measured on the noisy sensor (beside the
    # clean oracle frame, the reference of the pose errors) unless a corruption is named.
    default = ("clean", "depth_noise") if objects_dir else CONDITIONS
    conditions = default if args.corruption in (None, "all") else ("clean", args.corruption)
    if any(c not in CONDITIONS for c in conditions):
        raise ScenarioError(f"unknown corruption {args.corruption!r}; use {', '.join(CONDITIONS)}")
    cats = list(getattr(args, "object", None) or [])
    instruction = getattr(args, "instruction", None)
    instructions: dict[str, tuple[str, str]] = {}
    if objects_dir:
        if cats:
            raise ScenarioError("--objects and --object exclude each other")
        only = [i for i in (getattr(args, "only", None) or "").split(",") if i]
        table = readme_instructions(Path(objects_dir))
        for folder in partnet_folders(objects_dir, only):
            instructions[str(folder)] = object_instruction(folder, table)
        scenes = [(c, args.seed_base) for c in instructions]
    else:
        if not cats:
            cats = [c for c in categories() if c in CATEGORY_INSTRUCTIONS]
        for c in cats:
            if c not in CATEGORY_INSTRUCTIONS and not Path(c).is_dir():
                raise ScenarioError(f"--object {c!r} is neither a category nor a folder")
            if c not in CATEGORY_INSTRUCTIONS and not instruction:
                raise ScenarioError(f"--object {c!r} needs --instruction")
        scenes = [(cats[i % len(cats)], args.seed_base + i) for i in range(args.scenes)]
    out = Path(args.out) if args.out else None
    done: dict = {}
    if out is not None and out.exists():
        for line in out.read_text().splitlines():
            try:
                row = json.loads(line)
                done[_key(row)] = row
            except (ValueError, KeyError):
                continue  # a line cut by a kill: that scene runs again
    rows = []
    for category, seed in scenes:
        keys = [(category, seed, args.segmenter, c, distractors) for c in conditions]
        if all(k in done for k in keys):
            rows += [done[k] for k in keys]
            continue
        if category in instructions:
            text, source = instructions[category]
            try:
                cat = json.loads((Path(category) / "meta.json").read_text()).get("model_cat")
            except (OSError, ValueError):
                cat = None
            extra = {
                "object": Path(category).name,
                "partnet_category": cat,
                "instruction": text,
                "instruction_source": source,
            }
            new = [
                {**row, **extra}
                for row in evaluate_scene(
                    category, seed, args.segmenter, conditions, distractors, text
                )
            ]
        else:
            new = evaluate_scene(
                category,
                seed,
                args.segmenter,
                conditions,
                distractors,
                None if category in CATEGORY_INSTRUCTIONS else instruction,
            )
        rows += new
        if out is not None:
            out.parent.mkdir(parents=True, exist_ok=True)
            with open(out, "a") as f:
                for row in new:
                    f.write(json.dumps(row) + "\n")
                f.flush()
                os.fsync(f.fileno())
    summary = summarize(rows)
    registration = summarize_registration(rows)
    tested = next((c for c in conditions if c != "clean"), "clean")
    per_object = object_rows(rows, tested) if objects_dir else []
    if args.json:
        out_doc = {"summary": summary, "registration": registration, "rows": rows}
        if objects_dir:
            out_doc["objects"] = per_object
        print(json.dumps(out_doc))
    else:
        if objects_dir:
            print(format_object_table(per_object, args.segmenter, tested))
            print()
        print(format_table(summary))
        if registration:
            print()
            print(format_registration_table(registration))
    return 0
