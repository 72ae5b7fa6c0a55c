"""The ``relafford`` command line.

Subcommands:
  run "INSTRUCTION"      one simulated episode (``--json`` prints the EpisodeResult)
  topology "INSTRUCTION" the relational topology the reasoner infers
  objects                the articulated object categories the station can build
  eval topology          accuracy and latency of the reasoners on the evaluation set

Errors a user can cause (bad instruction, unknown object, unreadable model) print one line on
stderr and exit with code 2; an episode that fails still exits 0 and says why in its result.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

# Model loading progress bars would break the one-line error contract on stderr.
os.environ.setdefault("TQDM_DISABLE", "1")
os.environ.setdefault("HF_HUB_DISABLE_PROGRESS_BARS", "1")
os.environ.setdefault("TRANSFORMERS_VERBOSITY", "error")

from relafford_drake.errors import RelaffordError


def _add_run_parser(sub) -> None:
    p = sub.add_parser("run", help="run one simulated episode")
    p.add_argument("instruction", help='e.g. "open the microwave door"')
    p.add_argument("--scenario", default="microwave", help="named scenario in scenarios.yaml")
    p.add_argument("--scenario_file", default=None, help="YAML file of named scenarios")
    p.add_argument("--seed", type=int, default=None, help="random seed (scene and noise)")
    p.add_argument("--object", default=None, help="object category or PartNet-Mobility folder")
    p.add_argument("--robot", default=None, help="robot: panda (default) or rm75")
    p.add_argument("--reasoner", default=None, help="topology reasoner (rules, smollm, openai)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.add_argument("--meshcat", action="store_true", help="serve a live Meshcat view")
    p.add_argument("--record", default=None, metavar="FILE.html", help="save a Meshcat recording")
    p.add_argument(
        "--start",
        choices=["closed", "open"],
        default=None,
        help="the object's start state (open: partly open, for close tasks)",
    )
    p.add_argument("--distractors", type=int, default=None, help="scatter N distractor objects")
    p.add_argument(
        "--disturb",
        type=float,
        default=None,
        metavar="M",
        help="knock the object by M metres during execution (tests replanning)",
    )


def _cmd_run(args) -> int:
    from relafford_drake.episode import run_episode
    from relafford_drake.scenes.scenario import load_scenario

    scenario = load_scenario(
        name=args.scenario,
        filename=args.scenario_file,
        seed=args.seed,
        object=args.object,
        robot=args.robot,
        instruction=args.instruction,
        reasoner=args.reasoner,
        disturbance=args.disturb,
        object_state=args.start,
        distractors=args.distractors,
    )
    result = run_episode(scenario, meshcat=args.meshcat, record=args.record, verbose=not args.json)
    if args.json:
        print(json.dumps(result.to_dict()))
    return 0


def _cmd_topology(args) -> int:
    from relafford_drake.knowledge.commands import topology_command

    return topology_command(args)


def _cmd_objects(args) -> int:
    from relafford_drake.scenes.objects import describe_categories

    rows = describe_categories()
    if args.json:
        print(json.dumps(rows))
    else:
        for row in rows:
            print(f"{row['category']:<18} {row['primary']} -> {row['anchor']} ({row['joint']})")
    return 0


def _cmd_eval(args) -> int:
    if args.what == "topology":
        from relafford_drake.knowledge.commands import eval_topology_command

        return eval_topology_command(args)
    raise RelaffordError(f"unknown evaluation {args.what!r}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="relafford", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    _add_run_parser(sub)

    p = sub.add_parser("topology", help="infer the relational topology of an instruction")
    p.add_argument("instruction")
    p.add_argument("--json", action="store_true")
    p.add_argument("--reasoner", default=None)

    p = sub.add_parser("objects", help="list the object categories")
    p.add_argument("--json", action="store_true")

    p = sub.add_parser("eval", help="evaluations")
    p.add_argument("what", choices=["topology"])
    p.add_argument("--reasoner", default=None, help="comma-separated reasoners (default: all)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--limit", type=int, default=None, help="evaluate the first N instructions")
    return parser


_COMMANDS = {"run": _cmd_run, "topology": _cmd_topology, "objects": _cmd_objects, "eval": _cmd_eval}


def main(argv: list[str] | None = None) -> int:
    import logging

    logging.getLogger("drake").setLevel(logging.ERROR)
    args = build_parser().parse_args(argv)
    try:
        return _COMMANDS[args.command](args)
    except RelaffordError as e:
        print(f"relafford: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("relafford: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
