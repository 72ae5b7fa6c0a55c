"""Part registration, measured: model-based (a known mesh) and model-free (fused RGB-D views).

Part of ``relafford eval perception`` (the ``model_based`` and ``model_free`` conditions);
``perception/registration.py`` holds the algorithms. Both use the perception camera's first
frame with the depth camera's noise and dropouts, and the masks of the run's segmenter.

- ``model_based``: each part's mesh (what the station renders for its links,
  ``scenes/part_meshes.py``) registered onto its masked points with no initial guess
  (FPFH/RANSAC and principal-axis candidates, ICP, the free-space check against the frame's
  depth). Scored against the simulator's link pose: translation of the mesh's centroid (cm)
  and rotation (deg, modulo the mesh's own symmetries). ``ok`` is the registration's own
  verdict; a pose it accepts more than 2 cm or 5° off is counted as a false acceptance;
- ``model_free``: each part's model fused (TSDF) from reference views: the static camera's
  frame alone, or with the wrist views from the pre-grasp (the hand 10 and 25 cm back from
  the perceived grasp, where the arm reaches, by its own IK; the wrist masks are the label
  image's, an oracle). The model's frame is where perception put the part. Then the scene
  changes: the task joint moves (0.25 rad, or 6 cm for a slide) and, for an object standing
  free, the object is knocked (3 cm, 2 cm and 8° about the vertical); a new static frame is
  rendered and each model registered onto its part's points from the previous pose, as the tracker
  does (ICP, then the global estimate if ICP fails). Scored: the motion the registration
  found against the simulator's motion of the part's link (translation of the model's
  centroid, cm; rotation, deg), and the same for the tracker's template (the first frame's
  points, ``TemplateTracker``) for comparison.

Ground truth (meshes, link poses, the joint and the knock) is read here for scoring and for
moving the scene only.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

from relafford_drake.bench.stats import median, p90
from relafford_drake.errors import RelaffordError

REGISTRATION_CONDITIONS = ("model_based", "model_free")
CORRECT = (2.0, 5.0)  # cm, deg: an accepted pose further off than this is a false acceptance
JOINT_MOTION = {"revolute": 0.25, "prismatic": 0.06}  # rad, m
KNOCK = RigidTransform(RollPitchYaw(0.0, 0.0, np.radians(8.0)), [0.03, 0.02, 0.0])
WRIST_STANDOFFS = (0.10, 0.25)  # m back from the grasp along the approach


def render_frame(station, context, camera: str):
    """``camera``'s colour, depth (H×W, m) and label images in ``context``."""

    def image(kind):
        return np.array(station.diagram.GetOutputPort(f"{camera}.{kind}").Eval(context).data)

    return image("color_image"), image("depth_image_32f")[..., 0], image("label_image")[..., 0]


def _motion_error(T_est: RigidTransform, T_true: RigidTransform, centre_W: np.ndarray):
    """Translation (cm) of ``centre_W`` and rotation (deg) between two world motions."""
    dt = np.linalg.norm((T_est @ centre_W) - (T_true @ centre_W))
    R = T_true.rotation().inverse() @ T_est.rotation()
    return round(100 * float(dt), 3), round(float(np.degrees(R.ToAngleAxis().angle())), 3)


def model_based_row(station, context, topology, seg, frame, rgb, label) -> dict:
    """The ``model_based`` figures of one frame (see the module's docstring)."""
    from relafford_drake.perception.pointcloud import depth_to_points
    from relafford_drake.perception.registration import (
        MaskedView,
        mesh_model,
        model_symmetries,
        pose_error,
        register_model,
    )
    from relafford_drake.scenes.part_meshes import part_mesh

    plant = station.plant
    plant_context = plant.GetMyContextFromRoot(context)
    row = {}
    for role in ("primary", "anchor"):
        part = getattr(topology, role)
        mesh, body = part_mesh(station, part)
        model = mesh_model(mesh.vertices, mesh.faces)
        symmetries = model_symmetries(model)
        mask = seg.mask(part, rgb, label, **frame)
        points = depth_to_points(frame["depth"], frame["K"], frame["X_WC"], mask)
        t0 = time.perf_counter()
        est = register_model(
            model,
            points,
            view=MaskedView(frame["depth"], mask, frame["K"], frame["X_WC"]),
            symmetries=symmetries,
        )
        row[f"{role}_mb_register_ms"] = round(1e3 * (time.perf_counter() - t0), 1)
        dt, dr = pose_error(
            est.X_WM, plant.EvalBodyPoseInWorld(plant_context, body), model, symmetries
        )
        correct = 100 * dt <= CORRECT[0] and dr <= CORRECT[1]
        row.update(
            {
                f"{role}_mb_ok": est.ok,
                f"{role}_mb_correct": bool(est.ok and correct),
                f"{role}_mb_false_accept": bool(est.ok and not correct),
                f"{role}_mb_translation_cm": round(100 * dt, 3),
                f"{role}_mb_rotation_deg": round(dr, 3),
                f"{role}_mb_fitness": round(est.fitness, 3),
                f"{role}_mb_violation": round(est.violation, 3),
                f"{role}_mb_failure": est.failure,
                f"{role}_mb_symmetries": len(symmetries),
            }
        )
    row["model_registered"] = bool(row["primary_mb_ok"] and row["anchor_mb_ok"])
    return row


def _wrist_views(station, graph, depth_noise, rng):
    """Wrist views of the scene from the pre-grasp, one per reachable stand-off (the robot's
    own IK on the perceived grasp; the robot is put there in a copy of the context):
    [(depth, label, K, X_WC)]."""
    from relafford_drake.errors import UnreachablePoseError
    from relafford_drake.planning.grasp_ik import ik_starts, rolled_to, solve_pose_ik
    from relafford_drake.scenes.depth_sensor import corrupt_depth
    from relafford_drake.scenes.robots import home_positions, make_robot_plant
    from relafford_drake.scenes.scenario import WRIST_CAMERA

    spec = station.robot_spec
    robot, handles = make_robot_plant(spec)
    ee = handles.ee_frame(robot)
    hand = robot.GetFrameByName(spec.hand_link)
    # Multi-start, with the pipeline's grasp search's starts: home, then seeded random ones.
    seeds = ik_starts(robot, home_positions(spec))
    q_grasp = None
    for seed in seeds:
        try:
            q_grasp = solve_pose_ik(robot, ee, graph.X_WG, seed, what="grasp", free_roll=True)
            break
        except UnreachablePoseError:
            continue
    if q_grasp is None:
        raise UnreachablePoseError(
            f"no IK solution for the grasp at {np.round(graph.X_WG.translation(), 3).tolist()} "
            f"({len(seeds)} starts)"
        )
    robot_context = robot.CreateDefaultContext()
    robot.SetPositions(robot_context, q_grasp)
    X_WG = rolled_to(graph.X_WG, ee.CalcPoseInWorld(robot_context))
    calib = station.calibrations[WRIST_CAMERA]
    views = []
    for standoff in WRIST_STANDOFFS:
        q = None
        for seed in [q_grasp, *seeds]:
            try:
                q = solve_pose_ik(
                    robot, ee, X_WG @ RigidTransform([0.0, 0.0, -standoff]), seed, what="view"
                )
                break
            except UnreachablePoseError:
                continue
        if q is None:  # out of the arm's reach: one view fewer
            continue
        context = station.diagram.CreateDefaultContext()
        plant_context = station.plant.GetMyContextFromRoot(context)
        station.plant.SetPositions(plant_context, station.robot.instance, q)
        robot.SetPositions(robot_context, q)
        X_WC = hand.CalcPoseInWorld(robot_context) @ calib.X_PC
        rgb, depth, label = render_frame(station, context, WRIST_CAMERA)
        views.append((corrupt_depth(depth, rgb, depth_noise, rng), label, calib.intrinsics(), X_WC))
    return views


def _set_joint(joint, plant_context, q: float) -> None:
    """Put a revolute or prismatic ``joint`` at ``q``."""
    if hasattr(joint, "set_angle"):
        joint.set_angle(plant_context, q)
    else:
        joint.set_translation(plant_context, q)


def model_free_row(
    scenario, station, context, topology, graph, seg, frame, rgb, label, oracle, rng
) -> dict:
    """The ``model_free`` figures of one frame (see the module's docstring)."""
    from relafford_drake.config import TrackerConfig
    from relafford_drake.perception.pointcloud import depth_to_points
    from relafford_drake.perception.registration import MaskedView, fuse_views, register_model
    from relafford_drake.perception.tracking import TemplateTracker
    from relafford_drake.scenes.depth_sensor import DepthNoise, corrupt_depth

    noise = DepthNoise(enabled=True)
    gt = station.ground_truth
    plant = station.plant
    row = {}
    try:
        wrist = _wrist_views(station, graph, noise, rng)
    except RelaffordError as e:
        wrist = []
        row["wrist_failure"] = f"{type(e).__name__}: {e}"
    row["wrist_views"] = len(wrist)
    # The scene after the change: the joint moved and (standing free) the object knocked.
    moved = station.diagram.CreateDefaultContext()
    plant_moved = plant.GetMyContextFromRoot(moved)
    plant_before = plant.GetMyContextFromRoot(context)
    joint = plant.GetJointByName(gt.object.joint.name, gt.object_instance)
    step = JOINT_MOTION.get(gt.object.joint.joint.value, JOINT_MOTION["revolute"])
    q0 = joint.GetOnePosition(plant_before)
    lo, hi = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
    q1 = q0 + gt.object.joint.sign * step
    q1 = float(np.clip(q1, lo, hi)) if np.isfinite(lo) and np.isfinite(hi) else q1
    _set_joint(joint, plant_moved, q1)
    root = gt.root_body()
    knocked = root.is_floating_base_body()
    if knocked:
        X_WO = plant.EvalBodyPoseInWorld(plant_before, root)
        X_new = RigidTransform(  # turned in place, then shifted
            KNOCK.rotation() @ X_WO.rotation(), KNOCK.translation() + X_WO.translation()
        )
        plant.SetFreeBodyPose(plant_moved, root, X_new)
    row["knocked"] = bool(knocked)
    rgb1, depth1, label1 = render_frame(station, moved, scenario.perception.camera)
    depth1 = corrupt_depth(depth1, rgb1, noise, rng)
    frame1 = {**frame, "depth": depth1}
    for role in ("primary", "anchor"):
        part = getattr(topology, role)
        obs = getattr(graph, role)
        body = plant.GetBodyByName(gt.object.parts[part][0], gt.object_instance)
        T_true = (
            plant.EvalBodyPoseInWorld(plant_moved, body)
            @ plant.EvalBodyPoseInWorld(plant_before, body).inverse()
        )
        mask0 = seg.mask(part, rgb, label, **frame)
        static = MaskedView(frame["depth"], mask0, frame["K"], frame["X_WC"])
        mask1 = seg.mask(part, rgb1, label1, **frame1)
        points1 = depth_to_points(depth1, frame["K"], frame["X_WC"], mask1)
        view1 = MaskedView(depth1, mask1, frame["K"], frame["X_WC"])
        centre = obs.points_W.mean(axis=0)
        variants = {"static": [static]}
        if wrist:
            variants["wrist"] = [static] + [
                MaskedView(d, oracle.mask(part, None, lab), K, X_WC) for d, lab, K, X_WC in wrist
            ]
        for name, views in variants.items():
            try:
                model = fuse_views(views, obs.X_WB)
            except RelaffordError as e:
                row[f"{role}_{name}_failure"] = f"{type(e).__name__}: {e}"
                continue
            row[f"{role}_{name}_model_points"] = len(model.points)
            t0 = time.perf_counter()
            est = register_model(model, points1, X_init=obs.X_WB, view=view1)
            row[f"{role}_{name}_register_ms"] = round(1e3 * (time.perf_counter() - t0), 1)
            T_est = est.X_WM @ obs.X_WB.inverse()
            dt, dr = _motion_error(T_est, T_true, centre)
            row.update(
                {
                    f"{role}_{name}_ok": est.ok,
                    f"{role}_{name}_method": est.method,
                    f"{role}_{name}_translation_cm": dt,
                    f"{role}_{name}_rotation_deg": dr,
                }
            )
        row[f"{role}_true_motion_cm"] = round(
            100 * float(np.linalg.norm((T_true @ centre) - centre)), 3
        )
        # The tracker's own template (the first frame's points), for comparison, given as
        # many points as the tracker needs (its ``min_primary_points``).
        if len(points1) < TrackerConfig().min_primary_points:
            row[f"{role}_template_failure"] = f"{len(points1)} points of the part in the frame"
            continue
        tracker = TemplateTracker(obs.points_W)
        reg = tracker.register(points1, RigidTransform())
        dt, dr = _motion_error(reg.T, T_true, centre)
        row[f"{role}_template_translation_cm"] = dt
        row[f"{role}_template_rotation_deg"] = dr
        row[f"{role}_template_fitness"] = round(reg.fitness, 3)
    row["model_registered"] = all(row.get(f"{r}_static_ok") for r in ("primary", "anchor"))
    return row


def _stats(values) -> tuple[float | None, float | None]:
    """Median and p90 (``bench/stats.py``), rounded."""
    m, q = median(values), p90(values)
    return (None if m is None else round(float(m), 3), None if q is None else round(float(q), 3))


def _share(rows, field) -> float | None:
    values = [r.get(field) for r in rows if r.get(field) is not None]
    return round(sum(bool(v) for v in values) / len(values), 3) if values else None


def summarize_registration(rows: list[dict]) -> list[dict]:
    """Per segmenter, registration condition, part and model: the share registered (``ok``),
    correct and falsely accepted (model-based), and the median / p90 errors of the accepted
    (model-based) or of all (model-free motions, and the tracker's template beside them)."""
    out = []
    for segmenter in sorted({r["segmenter"] for r in rows}):
        for condition in REGISTRATION_CONDITIONS:
            rs = [r for r in rows if r["segmenter"] == segmenter and r["condition"] == condition]
            if not rs:
                continue
            for role in ("primary", "anchor"):
                models = ("mb",) if condition == "model_based" else ("static", "wrist", "template")
                for m in models:
                    key = f"{role}_{m}"
                    have = [r for r in rs if r.get(f"{key}_translation_cm") is not None]
                    accepted = [r for r in have if r.get(f"{key}_ok", True)]
                    s = {
                        "segmenter": segmenter,
                        "condition": condition,
                        "part": role,
                        "model": {"mb": "mesh"}.get(m, m),
                        "n": len(have),
                        "ok": _share(have, f"{key}_ok") if m != "template" else None,
                        "correct": _share(have, f"{key}_correct") if m == "mb" else None,
                        "false_accept": _share(have, f"{key}_false_accept") if m == "mb" else None,
                    }
                    pool = accepted if m == "mb" else have
                    s["translation_cm"] = _stats([r[f"{key}_translation_cm"] for r in pool])
                    s["rotation_deg"] = _stats([r[f"{key}_rotation_deg"] for r in pool])
                    s["register_ms"] = _stats([r.get(f"{key}_register_ms") for r in have])[0]
                    out.append(s)
    return out


def format_registration_table(summary: list[dict]) -> str:
    def f(x):
        return "-" if x is None else f"{x:.2f}"

    def mp(pair):
        return f"{f(pair[0])}/{f(pair[1])}"

    lines = [
        "registration (noisy depth): model_based = the part's mesh, no initial guess, against",
        "the simulator's pose (errors of the accepted, median / p90; correct: accepted within",
        f"{CORRECT[0]:g} cm and {CORRECT[1]:g}°); model_free = a model fused from the static",
        "view (static) or with wrist views from the pre-grasp (wrist), tracked from its last",
        "pose through a joint step and a knock, against the true motion (template: the",
        "tracker's first-frame points)",
        f"{'segmenter':9s} {'condition':11s} {'part':7s} {'model':8s} {'n':>3s} {'ok':>5s} "
        f"{'correct':>7s} {'false':>6s} {'cm':>11s} {'°':>11s} {'ms':>7s}",
    ]
    for s in summary:
        lines.append(
            f"{s['segmenter']:9s} {s['condition']:11s} {s['part']:7s} {s['model']:8s} "
            f"{s['n']:3d} {f(s['ok']):>5s} {f(s['correct']):>7s} {f(s['false_accept']):>6s} "
            f"{mp(s['translation_cm']):>11s} {mp(s['rotation_deg']):>11s} "
            f"{f(s['register_ms']):>7s}"
        )
    return "\n".join(lines)
