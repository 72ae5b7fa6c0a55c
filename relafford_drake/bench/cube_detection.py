"""The rigid tasks' first-frame perception against the simulator: cube pose and goal errors.

    python -m relafford_drake.bench.cube_detection [--seeds 3000-3024] [--distractors N]
                                                   [--clean-depth] [--json]

For each task and seed, the static camera's first frame (with the depth sensor's noise unless
``--clean-depth``) is perceived twice: with the label image's masks (the oracle) and with the
geometric segmenter (colour and known shape, ``perception/cube_detection.py``), both through
the same pose estimators CubePerception uses. Each cube's centre (mm) and yaw (deg, modulo
90°) and the goal's centre (mm; PushCube's disc in xy) are compared with the simulator's
poses: ground truth read here for judging only, never by the pipeline.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics

import numpy as np
from pydrake.math import RollPitchYaw

CAMERA = "static_camera"


def _frame(task: str, seed: int, distractors: int, noisy: bool):
    from relafford_drake.scenes.cubes import make_cube_station
    from relafford_drake.scenes.scenario import load_scenario

    text = json.dumps({"depth_noise": {"enabled": noisy}})
    scenario = load_scenario(task, None, text, seed=seed, distractors=distractors or None)
    station = make_cube_station(scenario)
    context = station.diagram.CreateDefaultContext()

    def image(port):
        return station.diagram.GetOutputPort(f"{CAMERA}.{port}").Eval(context).data

    color = np.array(image("color_image"))
    depth = np.array(image("depth_image_32f"))[:, :, 0]
    label = np.array(image("label_image"))[:, :, 0]
    return station, context, scenario, color, depth, label


def perceive(task: str, seed: int, distractors: int = 0, noisy: bool = True) -> list[dict]:
    """One row per (segmenter, part) of the frame: the errors against the simulator."""
    from relafford_drake.errors import PerceptionError
    from relafford_drake.perception.cube_detection import Shapes
    from relafford_drake.perception.cubes import (
        estimate_cube,
        estimate_disc,
        estimate_sphere,
        wrap_quarter,
    )
    from relafford_drake.perception.pointcloud import depth_to_points
    from relafford_drake.perception.segmentation import make_segmenter

    station, context, scenario, color, depth, label = _frame(task, seed, distractors, noisy)
    c = scenario.cube_task
    shapes = Shapes(c.cube_half_size, c.goal_marker_radius, c.goal_disc_radius)
    calib = station.calibrations[CAMERA]
    K, X_WC = calib.intrinsics(), calib.X_PC
    truth = station.cubes
    rows = []
    for name in ("label", "geometric"):
        segmenter = make_segmenter(name, station.part_labels, shapes)
        for part in station.part_labels:
            shape = "cube" if "cube" in part else ("disc" if task == "push_cube" else "sphere")
            mask = segmenter.mask(part, color, label, depth=depth, K=K, X_WC=X_WC, shape=shape)
            P = depth_to_points(depth, K, X_WC, np.asarray(mask, bool))
            row = {"task": task, "seed": seed, "segmenter": name, "part": part}
            try:
                if shape == "cube":
                    est = estimate_cube(P, c.cube_half_size, c.min_points)
                    X = truth.pose(context, part.replace(" ", "_"))
                    row["centre_mm"] = 1e3 * float(
                        np.linalg.norm(est.X_WC.translation() - X.translation())
                    )
                    yaw = float(RollPitchYaw(X.rotation()).yaw_angle())
                    row["yaw_deg"] = math.degrees(abs(wrap_quarter(est.yaw - yaw)))
                else:
                    goal = np.asarray(truth.task.goal, float)
                    if shape == "disc":
                        p = estimate_disc(P, c.goal_disc_radius, c.min_points)
                        row["centre_mm"] = 1e3 * float(np.linalg.norm((p - goal)[:2]))
                    else:
                        p = estimate_sphere(P, c.goal_marker_radius, X_WC.translation())
                        row["centre_mm"] = 1e3 * float(np.linalg.norm(p - goal))
            except PerceptionError as e:
                row["error"] = str(e)
            rows.append(row)
    return rows


def _seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def summarize(rows: list[dict]) -> list[dict]:
    out = []
    keys = sorted({(r["task"], r["segmenter"], r["part"]) for r in rows})
    for task, segmenter, part in keys:
        rs = [r for r in rows if (r["task"], r["segmenter"], r["part"]) == (task, segmenter, part)]
        ok = [r for r in rs if "error" not in r]
        cell = {"task": task, "segmenter": segmenter, "part": part, "n": len(rs)}
        cell["found"] = len(ok)
        for field in ("centre_mm", "yaw_deg"):
            values = [r[field] for r in ok if field in r]
            if values:
                cell[f"{field}_median"] = round(statistics.median(values), 2)
                cell[f"{field}_max"] = round(max(values), 2)
        out.append(cell)
    return out


def main(argv=None) -> int:
    from relafford_drake.knowledge.rigid_tasks import RIGID_TASKS

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="3000-3024")
    p.add_argument("--distractors", type=int, default=0)
    p.add_argument("--clean-depth", action="store_true")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    rows = [
        row
        for task in RIGID_TASKS
        for seed in _seeds(args.seeds)
        for row in perceive(task, seed, args.distractors, not args.clean_depth)
    ]
    cells = summarize(rows)
    if args.json:
        print(json.dumps({"cells": cells, "rows": rows}, indent=1))
        return 0
    print(
        f"depth: {'exact' if args.clean_depth else 'noisy'}, distractors: {args.distractors}, "
        f"seeds {args.seeds}"
    )
    print(f"{'task':11s} {'segmenter':9s} {'part':10s} found  centre mm (med/max)  yaw deg")
    for c in cells:
        centre = f"{c.get('centre_mm_median', '–')} / {c.get('centre_mm_max', '–')}"
        yaw = f"{c.get('yaw_deg_median', '–')} / {c.get('yaw_deg_max', '–')}"
        print(
            f"{c['task']:11s} {c['segmenter']:9s} {c['part']:10s} {c['found']:2d}/{c['n']:<2d} "
            f"{centre:>20s}  {yaw if 'yaw_deg_median' in c else ''}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
