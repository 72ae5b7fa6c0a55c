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


def main(argv=None, scenario_name: str = "microwave", description: str | None = None):
    p = argparse.ArgumentParser(description=description or __doc__.split("\n")[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scenario_text", default="{}")
    p.add_argument("--meshcat", action="store_true")
    p.add_argument("--record", default=None)
    p.add_argument("--graphviz", default=None, help="write the episode diagram (.dot/.svg/.png)")
    p.add_argument("--no-simulate", action="store_true", help="build (and draw) only")
    args = p.parse_args(argv)
    scenario = load_scenario(scenario_name, scenario_text=args.scenario_text, seed=args.seed)
    meshcat = None
    if args.meshcat or args.record:
        from pydrake.geometry import Meshcat, MeshcatParams

        meshcat = Meshcat(MeshcatParams(host="localhost"))
        print(f"Meshcat: {meshcat.web_url()}")
    episode = make_episode_diagram(scenario, meshcat)
    if args.graphviz:
        write_graphviz(episode.diagram, args.graphviz)
    if args.no_simulate:
        return None
    result = simulate(episode, record=args.record)
    verdict = "SUCCESS" if result.success else f"FAILED ({result.failure_reason})"
    print(
        f"joint moved {result.joint_delta:+.3f} (target {result.q_target:+.3f}); "
        f"{result.sim_time_s:.1f} s simulated: {verdict}"
    )
    return result


if __name__ == "__main__":
    main()
