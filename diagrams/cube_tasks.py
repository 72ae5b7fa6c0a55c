"""Runnable diagram script: one rigid-task episode (PickCube, StackCube or PushCube).

    python diagrams/cube_tasks.py --task stack_cube --seed 3 [--meshcat] [--record out.html]
        [--graphviz out.svg] [--scenario_text '{max_sim_time: 2.0}'] [--no-simulate]

Builds the whole episode through the one builder (``make_episode_diagram``): the cube station
(the Panda's fingers, the task's cubes and goal, the cameras) and the cube pipeline
(CubePerception → CubeTaskSequencer → desired state), writes its Graphviz picture when asked,
and simulates.
"""

import argparse
import sys
from pathlib import Path

from relafford_drake.episode import make_episode_diagram, simulate
from relafford_drake.scenes.scenario import load_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
from open_microwave import write_graphviz  # noqa: E402 (the diagrams' shared helper)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--task", default="stack_cube", choices=["pick_cube", "stack_cube", "push_cube"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scenario_text", default="{}")
    p.add_argument("--meshcat", action="store_true")
    p.add_argument("--record", default=None)
    p.add_argument("--graphviz", default=None, help="write the episode diagram (.dot/.svg/.png)")
    p.add_argument("--no-simulate", action="store_true", help="build (and draw) only")
    args = p.parse_args(argv)
    scenario = load_scenario(args.task, scenario_text=args.scenario_text, seed=args.seed)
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
        f"{args.task} seed {args.seed}: {result.task_metrics}; "
        f"{result.sim_time_s:.1f} s simulated: {verdict}"
    )
    return result


if __name__ == "__main__":
    main()
