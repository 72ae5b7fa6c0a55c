"""Runnable diagram script: one "open the microwave door" episode, optionally with Meshcat.

python diagrams/open_microwave.py --seed 3 [--meshcat] [--record out.html] [--graphviz out.dot]
"""

import argparse
import logging

from relafford_drake.episode import build_episode, run_episode
from relafford_drake.scenes.scenario import load_scenario


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--meshcat", action="store_true")
    p.add_argument("--record", default=None)
    p.add_argument("--graphviz", default=None, help="write the episode diagram as Graphviz")
    args = p.parse_args()
    logging.getLogger("drake").setLevel(logging.ERROR)
    scenario = load_scenario("microwave", seed=args.seed)
    if args.graphviz:
        ep = build_episode(scenario)
        with open(args.graphviz, "w") as f:
            f.write(ep.diagram.GetGraphvizString(max_depth=1))
    run_episode(scenario, meshcat=args.meshcat, record=args.record, verbose=True)


if __name__ == "__main__":
    main()
