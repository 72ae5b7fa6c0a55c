"""Where an episode's wall time goes: one episode under cProfile, summed by stage.

usage: python -m relafford_drake.bench.profile [--scenario NAME] [--seed S] [--object X]
           [--instruction "..."] [--scenario_text YAML] [--renders 20] [--top 15] [--json]

It prints, in seconds and as a share of the simulation's wall time:

* **Drake C++ inside the step**: the time ``Simulator.AdvanceTo`` spends outside Python (the
  plant's SAP solve, geometry queries, rendering, the framework's own work);
* **rendering** (a part of that, estimated): the cost of one render of each camera image the
  pipeline reads, measured by rendering it ``--renders`` times at the default state, times
  the number of reads (the perception system's attempts read colour, depth and labels, each
  tracker frame depth and labels);
* **each Python LeafSystem's callbacks**: the cumulative time of the methods of each system
  class (a callback that evaluates another system's port counts that system's time too, so
  these can overlap);
* **perception and tracking** (from the pipeline's own latency log);
* **the simulator's overhead**: what is left of the step once the Python callbacks and the
  C++ time are taken out.

It is the tool for finding the next regression: keep its output beside a change.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import time
from collections import defaultdict
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]


def _owner(filename: str, function: str) -> str | None:
    """``module:Class`` for a method defined in this package's systems and station models, else
    None. cProfile names functions by file, line and name; a method is matched to its class by
    the source file's class definitions above that line."""
    path = Path(filename)
    try:
        rel = path.resolve().relative_to(PACKAGE)
    except ValueError:
        return None
    if rel.parts[0] not in ("systems", "scenes") and rel.name != "pipeline.py":
        return None
    return str(rel.with_suffix("")).replace("/", ".")


def _classes_by_line(path: Path) -> list[tuple[int, str]]:
    out = []
    for k, line in enumerate(path.read_text().splitlines(), start=1):
        if line.startswith("class "):
            out.append((k, line[6:].split("(")[0].split(":")[0].strip()))
    return out


def callback_times(stats: pstats.Stats) -> dict[str, float]:
    """Cumulative seconds of the LeafSystem callbacks of each class of the package's systems
    (methods whose names start with ``_`` and that Drake calls: ``_calc*``, ``_update``,
    ``_integrate``, ``_capture``, ...), keyed ``module.Class``."""
    classes: dict[str, list[tuple[int, str]]] = {}
    out: dict[str, float] = defaultdict(float)
    for (filename, line, name), (_, _, _, cumtime, callers) in stats.stats.items():
        module = _owner(filename, name)
        if module is None or not name.startswith("_") or name.startswith("__"):
            continue
        # Only the entry points Drake calls (callers from C++ show as built-in methods).
        if not any(c[0] == "~" for c in callers):
            continue
        if filename not in classes:
            classes[filename] = _classes_by_line(Path(filename))
        owner = next((c for k, c in reversed(classes[filename]) if k <= line), None)
        out[f"{module}.{owner or '?'}"] += cumtime
    return dict(out)


def render_costs(episode, root_context, renders: int) -> dict[str, float]:
    """Seconds per render of each camera output the episode's station exports, measured by
    re-rendering at the last state (the state is nudged between calls so nothing is cached)."""
    station = episode.station
    diagram = episode.diagram
    st = diagram.GetSubsystemByName("station")
    st_context = st.GetMyContextFromRoot(root_context)
    plant = station.plant
    plant_context = plant.GetMyMutableContextFromRoot(root_context)
    q = plant.GetPositions(plant_context).copy()
    pipeline = diagram.GetSubsystemByName("pipeline")
    consumed = {pipeline.get_input_port(i).get_name() for i in range(pipeline.num_input_ports())}
    costs = {}
    for name in ("color_image", "depth_image_32f", "label_image"):
        for camera in station.calibrations:
            port_name = f"{camera}.{name}"
            if not st.HasOutputPort(port_name) or port_name not in consumed:
                continue
            port = st.GetOutputPort(port_name)
            port.Eval(st_context)  # warm
            start = time.perf_counter()
            for k in range(renders):
                q[0] += 1e-6 * (1 if k % 2 else -1)
                plant.SetPositions(plant_context, q)
                port.Eval(st_context)
            costs[port_name] = (time.perf_counter() - start) / renders
    return costs


def main(argv=None) -> int:
    from relafford_drake.episode import make_episode_diagram, simulate
    from relafford_drake.scenes.scenario import load_scenario

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenario", default="microwave")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--object", default=None)
    ap.add_argument("--instruction", default=None)
    ap.add_argument("--scenario_text", default="{}")
    ap.add_argument("--renders", type=int, default=20, help="renders per camera output timed")
    ap.add_argument("--top", type=int, default=15, help="functions listed by own time")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    scenario = load_scenario(
        args.scenario,
        None,
        args.scenario_text,
        seed=args.seed,
        object=args.object,
        instruction=args.instruction,
    )
    t0 = time.perf_counter()
    episode = make_episode_diagram(scenario)
    build_s = time.perf_counter() - t0
    profiler = cProfile.Profile()
    profiler.enable()
    t1 = time.perf_counter()
    result = simulate(episode)
    wall = time.perf_counter() - t1
    profiler.disable()
    stats = pstats.Stats(profiler)

    advance = next(
        (v for k, v in stats.stats.items() if k[2].endswith("AdvanceTo' of 'pydrake")), None
    )
    if advance is None:  # the name depends on the pydrake build; match loosely
        advance = next((v for k, v in stats.stats.items() if "AdvanceTo" in k[2]), None)
    cpp = advance[2] if advance else float("nan")  # AdvanceTo's own time: outside Python
    callbacks = callback_times(stats)
    python_in_step = (advance[3] - advance[2]) if advance else float("nan")
    latency = episode.latency.summary()
    perception = sum(
        latency.get(k, {}).get("mean", 0.0) * latency.get(k, {}).get("count", 0)
        for k in ("perception",)
    )
    tracking = latency.get("tracking", {})
    tracking_s = tracking.get("mean", 0.0) * tracking.get("count", 0) / 1e3
    # Renders: the perception system reads colour, depth and labels once per attempt, the
    # tracker depth once per frame, and labels too when it segments every frame (their
    # latency-log counts). Nothing else renders: the station has no image publisher.
    costs = render_costs(episode, episode.diagram.CreateDefaultContext(), args.renders)
    attempts, frames = latency.get("perception", {}).get("count", 0), tracking.get("count", 0)
    pipeline = episode.diagram.GetSubsystemByName("pipeline")
    by_prediction = pipeline.HasSubsystemNamed("pose_tracker") and (
        pipeline.GetSubsystemByName("pose_tracker").tracks_by_prediction
    )
    reads = {
        "color_image": attempts,
        "depth_image_32f": attempts + frames,
        "label_image": attempts + (0 if by_prediction else frames),
    }
    rendering = {port: cost * reads[port.split(".", 1)[1]] for port, cost in costs.items()}
    sim_time = result.sim_time_s
    report = {
        "scenario": args.scenario,
        "seed": args.seed,
        "object": scenario.object,
        "success": result.success,
        "sim_time_s": sim_time,
        "build_s": round(build_s, 3),
        "wall_s": round(wall, 3),
        "real_time_factor": round(sim_time / wall, 3) if wall > 0 else None,
        "drake_cpp_in_step_s": round(cpp, 3),
        "python_in_step_s": round(python_in_step, 3),
        "rendering_estimate_s": {k: round(v, 3) for k, v in rendering.items()},
        "render_cost_ms": {k: round(1e3 * v, 2) for k, v in costs.items()},
        "leaf_system_callbacks_s": {
            k: round(v, 3) for k, v in sorted(callbacks.items(), key=lambda kv: -kv[1])
        },
        "perception_s": round(perception / 1e3, 3),
        "tracking_s": round(tracking_s, 3),
    }
    if args.json:
        print(json.dumps(report))
        return 0

    def line(label, seconds):
        share = 100.0 * seconds / wall if wall > 0 else float("nan")
        print(f"  {label:<58} {seconds:8.2f} s  {share:5.1f} %")

    print(
        f"{args.scenario} seed {args.seed} ({scenario.object}): {sim_time:.2f} s simulated in "
        f"{wall:.2f} s (real-time factor {report['real_time_factor']}), built in {build_s:.2f} s"
    )
    line("Drake C++ inside the step (physics, geometry, rendering)", cpp)
    for port, seconds in rendering.items():
        line(f"  of which rendering {port} ({1e3 * costs[port]:.1f} ms each)", seconds)
    line("Python called from the step", python_in_step)
    for name, seconds in sorted(callbacks.items(), key=lambda kv: -kv[1]):
        line(f"  {name}", seconds)
    line("  of which perception (latency log)", report["perception_s"])
    line("  of which tracking (latency log)", tracking_s)
    line("outside the step (simulator set-up, monitor, measuring)", wall - cpp - python_in_step)
    print(f"\nTop {args.top} functions by own time:")
    stats.sort_stats("tottime").print_stats(args.top)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
