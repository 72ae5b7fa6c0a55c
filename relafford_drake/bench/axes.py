"""Benchmark: joint-axis accuracy of perception alone, per category, level and tilted.

    python -m relafford_drake.bench.axes --seeds 0-9 --tilt 0,10 --out results/axes.jsonl

For each category, seed and tilt (``object_tilt_deg``: a seeded roll and pitch of up to that
many degrees, the object standing on a wedge), builds the station, renders the first frame
of the perception camera and instantiates the relational graph from it exactly as the
pipeline's PerceptionSystem does (grounded topology, label-image segmenter, support plane),
then measures the perceived axis against the simulator's joint (angle, and line distance for
hinges). No robot motion: this isolates the axis rules and boxes from grasping and control.
``--gravity-prior`` keeps every box gravity-aligned even on a tilted support (the ablation
of the support-aligned boxes). One JSON line per case, appended with an fsync, resumable:
cases already in ``--out`` are skipped.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import statistics
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from relafford_drake.bench.episodes import CASES_PER_WORKER, parse_seeds

# One instruction per procedural category.
CATEGORY_INSTRUCTIONS = {
    "microwave": "open the microwave door",
    "cabinet": "open the cabinet door",
    "cabinet_drawer": "open the cabinet drawer",
    "refrigerator": "open the fridge",
    "oven": "open the oven door",
    "dishwasher": "open the dishwasher",
    "safe": "open the safe",
    "laptop": "open the laptop",
    "box": "open the box",
    "toilet": "lift the toilet seat lid",
    "faucet": "turn the faucet handle",
    "table": "pull out the table drawer",
    "window": "slide the window open",
}


def measure_axis(category: str, seed: int, tilt_deg: float, gravity_prior: bool = False) -> dict:
    """The perceived axis's error on one case (a dict row; ``failure`` when perception fails)."""
    from relafford_drake.errors import RelaffordError
    from relafford_drake.evaluation import axis_errors
    from relafford_drake.knowledge.grounding import ground_topology
    from relafford_drake.perception.relational import build_relational_graph
    from relafford_drake.perception.segmentation import LabelImageSegmenter
    from relafford_drake.perception.support import SupportParams
    from relafford_drake.scenes.scenario import load_scenario
    from relafford_drake.scenes.station import make_station
    from relafford_drake.systems.topology_source import TopologySource

    instruction = CATEGORY_INSTRUCTIONS.get(category, "open the door")
    row = {"category": category, "seed": seed, "tilt_deg": tilt_deg, "gravity_prior": gravity_prior}
    try:
        scenario = load_scenario(
            "microwave",
            scenario_text=f"{{object_tilt_deg: {tilt_deg}, depth_noise: {{enabled: false}}}}",
            seed=seed,
            object=category,
            instruction=instruction,
        )
        station = make_station(scenario)
        segmenter = LabelImageSegmenter(station.part_labels)
        topology = ground_topology(
            TopologySource(instruction).topology, instruction, segmenter.resolve
        )
        camera = scenario.perception.camera
        calib = station.calibrations[camera]
        context = station.diagram.CreateDefaultContext()

        def image(kind):
            port = station.diagram.GetOutputPort(f"{camera}.{kind}")
            return np.array(port.Eval(context).data, copy=True)

        depth, label = image("depth_image_32f"), image("label_image")
        depth = depth.reshape(depth.shape[0], depth.shape[1])
        label = label.reshape(label.shape[0], label.shape[1])
        support = SupportParams(level_below_deg=90.0) if gravity_prior else None
        graph = build_relational_graph(
            topology,
            segmenter,
            None,
            depth,
            label,
            calib.intrinsics(),
            calib.X_PC,
            support=support,
        )
        gt = station.ground_truth
        root = station.diagram.CreateDefaultContext()
        angle, dist = axis_errors(graph, gt.object.joint, gt.root_pose(root))
        row.update(
            tilt_rpy_deg=station.object.params.get("tilt_rpy_deg"),
            axis_error_deg=round(angle, 3),
            axis_distance_cm=None if dist is None else round(dist, 3),
            failure=None,
        )
    except RelaffordError as e:
        row.update(axis_error_deg=None, axis_distance_cm=None, failure=f"{type(e).__name__}: {e}")
    return row


def _measure(case: tuple) -> dict:
    return measure_axis(*case)


def _key(row: dict) -> tuple:
    return (row["category"], row["seed"], float(row["tilt_deg"]), bool(row["gravity_prior"]))


def main(argv=None) -> int:
    from relafford_drake.scenes.objects import categories

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--objects", default=",".join(categories()))
    ap.add_argument("--seeds", default="0-9")
    ap.add_argument("--tilt", default="0,10", help="comma-separated object_tilt_deg values")
    ap.add_argument("--gravity-prior", action="store_true")
    ap.add_argument("--out", default="results/axes.jsonl")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    done = {}
    if out.exists():
        for line in out.read_text().splitlines():
            try:
                row = json.loads(line)
            except ValueError:
                continue  # a line cut by a kill: that case runs again
            done[_key(row)] = row
    tilts = [float(t) for t in args.tilt.split(",")]
    todo = [
        (category, seed, tilt, args.gravity_prior)
        for category in args.objects.split(",")
        for tilt in tilts
        for seed in parse_seeds(args.seeds)
        if (category, seed, tilt, args.gravity_prior) not in done
    ]
    # Each station leaves about a dozen file descriptors open after it is gone (the render
    # engine's), so a long run in one process ends in "FD_SETSIZE" aborts: the cases run in a
    # fresh worker process per CASES_PER_WORKER cases (not ``max_tasks_per_child``, with
    # which Python 3.11's pool hung when its first worker retired).
    context = multiprocessing.get_context("spawn")
    for start in range(0, len(todo), CASES_PER_WORKER):
        chunk = todo[start : start + CASES_PER_WORKER]
        with ProcessPoolExecutor(1, mp_context=context) as pool:
            for key, row in zip(chunk, pool.map(_measure, chunk), strict=True):
                with open(out, "a") as f:
                    f.write(json.dumps(row) + "\n")
                    f.flush()
                    os.fsync(f.fileno())
                done[key] = row
    print(f"{'category':15s} {'tilt':>5s}  {'n':>3s}  median angle  median dist  failures")
    for category in args.objects.split(","):
        for tilt in tilts:
            rows = [
                r
                for k, r in done.items()
                if k[0] == category and k[2] == tilt and k[3] == args.gravity_prior
            ]
            ok = [r for r in rows if r["failure"] is None]
            ang = [r["axis_error_deg"] for r in ok]
            dist = [r["axis_distance_cm"] for r in ok if r["axis_distance_cm"] is not None]
            a = f"{statistics.median(ang):8.2f}°" if ang else "       -"
            d = f"{statistics.median(dist):8.2f} cm" if dist else "         -"
            print(
                f"{category:15s} {tilt:5.1f}  {len(rows):3d}  {a:>12s}  {d:>11s}  "
                f"{len(rows) - len(ok)}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
