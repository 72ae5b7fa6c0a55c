"""Runnable diagram script: one "open the microwave door" episode, optionally with Meshcat.

    python diagrams/open_microwave.py --seed 3 [--meshcat] [--record out.html]
        [--graphviz out.svg] [--scenario_text '{max_sim_time: 2.0}']

Builds the whole episode through the one builder (``make_episode_diagram``), writes its
Graphviz picture when asked (``.dot``, or ``.svg``/``.png`` when Graphviz's ``dot`` is
installed), and simulates.
"""

import argparse
import shutil
import subprocess
from pathlib import Path

from relafford_drake.cli import format_result
from relafford_drake.episode import make_episode_diagram, simulate
from relafford_drake.scenes.scenario import load_scenario


def write_graphviz(diagram, path: str, max_depth: int = 2) -> None:
    """The diagram as Graphviz: DOT text, or rendered by ``dot`` for .svg/.png."""
    text = diagram.GetGraphvizString(max_depth=max_depth)
    out = Path(path)
    if out.suffix == ".dot":
        out.write_text(text)
        return
    if shutil.which("dot") is None:
        raise SystemExit(f"Graphviz's 'dot' is not installed; write {out.with_suffix('.dot')}")
    subprocess.run(
        ["dot", f"-T{out.suffix[1:]}", "-o", str(out)], input=text, text=True, check=True
    )


def main(
    argv=None,
    scenario_name: str = "microwave",
    description: str | None = None,
    tasks: tuple[str, ...] = (),
    hardware: bool = False,
):
    """Parse ``argv``, build the episode of ``scenario_name`` (or, with ``tasks``, of the
    ``--task`` chosen among them), draw it when asked and simulate it; with ``hardware``, on
    the hardware station against the simulated LCM driver (``scenes/hardware_station.py``)."""
    p = argparse.ArgumentParser(description=description or __doc__.split("\n")[0])
    if tasks:
        p.add_argument("--task", default=scenario_name, choices=list(tasks))
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scenario_text", default="{}")
    p.add_argument("--meshcat", action="store_true")
    p.add_argument("--record", default=None)
    p.add_argument("--graphviz", default=None, help="write the episode diagram (.dot/.svg/.png)")
    p.add_argument("--no-simulate", action="store_true", help="build (and draw) only")
    args = p.parse_args(argv)
    name = args.task if tasks else scenario_name
    scenario = load_scenario(name, scenario_text=args.scenario_text, seed=args.seed)
    meshcat = None
    if args.meshcat or args.record:
        from pydrake.geometry import Meshcat, MeshcatParams

        meshcat = Meshcat(MeshcatParams(host="localhost"))
        print(f"Meshcat: {meshcat.web_url()}")
    if hardware:
        from relafford_drake.scenes.hardware_station import (
            make_simulated_robot_episode,
            simulate_with_driver,
        )

        episode, driver = make_simulated_robot_episode(scenario, meshcat)
    else:
        episode = make_episode_diagram(scenario, meshcat)
    if args.graphviz:
        write_graphviz(episode.diagram, args.graphviz)
    if args.no_simulate:
        return None
    if not hardware:
        result = simulate(episode, record=args.record)
    else:
        run = simulate_with_driver(episode, driver, record=args.record)
        result = run.result
        # What the pipeline estimated (it has no ground truth), then what the driver's
        # simulation says happened.
        print(f"the driver's simulated joint moved {run.joint_delta:+.3f} (ground truth)")
    # The outcome line `relafford run` prints (the joint's, or a rigid task's measures).
    print(format_result(result)[-1])
    return result


if __name__ == "__main__":
    main()
