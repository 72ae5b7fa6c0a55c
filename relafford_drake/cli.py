"""The ``relafford`` command line.

Subcommands:
  run ["INSTRUCTION"]    one simulated episode: the topology, the phases with their times, the
                         latencies and the outcome (``--json``: the EpisodeResult as JSON;
                         ``--quiet``: nothing but errors)
  topology "INSTRUCTION" the relational topology the reasoner infers
  objects                the articulated object categories the station can build
  eval topology          accuracy and latency of the reasoners on the evaluation set
  eval perception        first-frame perception per segmenter and sensor corruption
  bench --suite S        the benchmark suites, resumable (``relafford_drake.bench.suite``)

``run`` resolves one scenario, as Drake's ``hardware_sim`` does: the named scenario from
``--scenario_file`` (default: the package's scenarios.yaml), ``--scenario_text`` YAML laid on
top, then the flags (``--seed``, ``--object``, ...), each of which sets one scenario field.
``--print-scenario`` prints the result as YAML that reloads to the same scenario.

Errors a user can cause (bad flag, bad scenario setting, bad instruction, unknown object,
unreadable model) print one line on stderr, nothing on stdout, and exit with code 2 before
anything is simulated; an episode that fails still exits 0 and says why in its result.
"""

from __future__ import annotations

import importlib
import json
import os
import sys
from pathlib import Path

# Model loading progress bars would break the one-line error contract on stderr.
os.environ.setdefault("TQDM_DISABLE", "1")
os.environ.setdefault("HF_HUB_DISABLE_PROGRESS_BARS", "1")
os.environ.setdefault("TRANSFORMERS_VERBOSITY", "error")

from relafford_drake.config import SEGMENTERS
from relafford_drake.errors import ArgumentParser, CommandLineError, RelaffordError, one_line

# Meshcat serves its page (and accepts scene edits from it) on this address unless told
# otherwise: Drake's own default, "*", would expose it to every network the machine is on.
DEFAULT_MESHCAT_HOST = "localhost"


def make_meshcat(host: str = DEFAULT_MESHCAT_HOST):
    """A Meshcat server listening on ``host`` only ("localhost": the loopback interface).

    Raises CommandLineError when it cannot listen there (unknown name, an address this machine
    does not have, no free port). The name is resolved here first: Drake 1.51's Meshcat
    constructor never returns for a host name that does not resolve.
    """
    import socket

    from pydrake.geometry import Meshcat, MeshcatParams

    if host != "*":  # Drake's "every interface"
        try:
            socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
        except (OSError, UnicodeError) as e:
            raise CommandLineError(f"cannot serve Meshcat on host {host!r}: {e}") from e
    params = MeshcatParams(host=host)
    if ":" in host:  # an IPv6 literal goes in brackets in a URL
        params.web_url_pattern = "http://[{host}]:{port}"
    try:
        return Meshcat(params)
    except RuntimeError as e:
        raise CommandLineError(f"cannot serve Meshcat on host {host!r}: {e}") from e


def _add_run_parser(sub) -> None:
    p = sub.add_parser(
        "run",
        help="run one simulated episode",
        description="Simulate one episode of a scenario (named, overridden by "
        "--scenario_text, then by the flags).",
    )
    p.add_argument(
        "instruction",
        nargs="?",
        default=None,
        help='e.g. "open the microwave door" (default: the scenario\'s instruction)',
    )
    p.add_argument(
        "--scenario",
        default=None,
        metavar="NAME",
        help="named scenario in the scenario file (default: microwave, or the --task's own; "
        "'' starts from the defaults)",
    )
    p.add_argument(
        "--scenario_file",
        default=None,
        metavar="FILE",
        help="YAML file of named scenarios (default: the package's)",
    )
    p.add_argument(
        "--scenario_text",
        default="{}",
        metavar="YAML",
        help="YAML mapping laid over the named scenario, e.g. '{tracker: {period: 0.2}}'",
    )
    p.add_argument(
        "--print-scenario",
        action="store_true",
        help="print the resolved scenario as YAML (reloadable with --scenario_text) and exit",
    )
    p.add_argument(
        "--seed", type=int, default=None, metavar="S", help="random seed (scene and noise)"
    )
    p.add_argument("--object", default=None, help="object category or PartNet-Mobility folder")
    p.add_argument(
        "--task",
        default=None,
        choices=["pick_cube", "stack_cube", "push_cube"],  # knowledge.rigid_tasks.RIGID_TASKS
        help="a rigid task instead of an articulated object (not with --object)",
    )
    p.add_argument(
        "--robot", default=None, help="robot: panda (default), rm75 or ARM.urdf#HAND_FRAME"
    )
    p.add_argument("--reasoner", default=None, help="topology reasoner (rules, smollm, openai)")
    p.add_argument(
        "--start",
        choices=["closed", "open"],
        default=None,
        help="the object's start state (open: partly open, for close tasks)",
    )
    p.add_argument(
        "--distractors", type=int, default=None, metavar="N", help="scatter N distractor objects"
    )
    p.add_argument(
        "--occlusion",
        type=float,
        default=None,
        metavar="F",
        help="hide fraction F of the task part from the camera behind a panel (e.g. 0.3)",
    )
    p.add_argument(
        "--disturb",
        type=float,
        default=None,
        metavar="M",
        help="knock the object by M metres during execution (tests replanning)",
    )
    p.add_argument(
        "--open-loop",
        action="store_true",
        help="ablation: plan once at the grasp; no replanning, completion, regrasp or refinement",
    )
    p.add_argument(
        "--anchor-free",
        action="store_true",
        help="ablation: track the primary alone; the anchor stays where it was first seen",
    )
    p.add_argument(
        "--oracle",
        action="store_true",
        help="evaluation only: hand the executor the simulator's part poses and joint axis "
        "(bench/oracle.py), the upper bound of the oracle suite",
    )
    p.add_argument(
        "--stiff",
        action="store_true",
        help="no compliance while the part is held: the arm's joint PD alone (tears the seal "
        "when the object is pushed)",
    )
    p.add_argument(
        "--no-reach-planner",
        action="store_true",
        help="reach in a straight joint-space move, without RRT-Connect's collision checking",
    )
    p.add_argument(
        "--segmenter",
        choices=SEGMENTERS,
        default=None,
        help="part masks from RGB-D geometry alone (geometric, the default) or from the "
        "simulator's label image (label: an oracle, for evaluation)",
    )
    depth = p.add_mutually_exclusive_group()
    depth.add_argument(
        "--depth-noise",
        action="store_true",
        help="the depth cameras' noise and dropouts (a structured-light sensor's; the default)",
    )
    depth.add_argument(
        "--exact-depth",
        action="store_true",
        help="evaluation only: the renderer's exact depth, without the sensor's noise",
    )
    output = p.add_mutually_exclusive_group()
    output.add_argument("--json", action="store_true", help="print the result as one JSON object")
    output.add_argument(
        "--quiet",
        action="store_true",
        help="print nothing but errors (the exit code still says whether the input was good)",
    )
    p.add_argument("--meshcat", action="store_true", help="serve a live Meshcat view on localhost")
    p.add_argument(
        "--meshcat-host",
        default=None,
        metavar="ADDR",
        help="serve Meshcat on ADDR instead of localhost (implies --meshcat); an address other "
        "than loopback, e.g. 0.0.0.0, exposes the viewer to that network, unauthenticated",
    )
    p.add_argument(
        "--record",
        default=None,
        metavar="FILE.html",
        help="save a self-contained Meshcat recording of the episode (serves Meshcat too)",
    )
    p.add_argument(
        "--show-truth-axis",
        action="store_true",
        help="with Meshcat: also draw the simulator's joint axis (evaluation, green)",
    )


def _check_record_path(record: str | None) -> str | None:
    """Refuse a recording path that could not be written after the whole simulation."""
    if record is None:
        return None
    path = Path(record).expanduser()
    if path.is_dir():
        raise CommandLineError(f"--record {record!r} is a folder; give a file such as run.html")
    folder = path.parent
    if not folder.is_dir():
        raise CommandLineError(f"--record: folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK):
        raise CommandLineError(f"--record: folder {str(folder)!r} is not writable")
    return str(path)


def _variant_overrides(args) -> dict:
    """The scenario fields the ablation flags set."""
    out = {}
    if getattr(args, "open_loop", False):
        out["replanner"] = {"enabled": False}
    if getattr(args, "anchor_free", False):
        out["tracker"] = {"track_anchor": False}
    if getattr(args, "stiff", False):
        out["compliance"] = {"enabled": False}
    if getattr(args, "oracle", False):
        out["oracle"] = True
    if getattr(args, "no_reach_planner", False):
        out["sequencer"] = {"planner": {"enabled": False}}
    if getattr(args, "segmenter", None):
        out["perception"] = {"segmenter": args.segmenter}
    if getattr(args, "depth_noise", False):
        out["depth_noise"] = {"enabled": True}
    if getattr(args, "exact_depth", False):
        out["depth_noise"] = {"enabled": False}
    if getattr(args, "occlusion", None) is not None:
        out["occlusion"] = float(args.occlusion)
    return out


def _merged(text: str, overrides: dict) -> str:
    """``text`` (a YAML mapping) with ``overrides`` laid over it, nested mappings merged."""
    import yaml

    if not overrides:
        return text
    try:
        base = yaml.safe_load(text) or {}
    except yaml.YAMLError as e:
        raise CommandLineError(f"--scenario_text is not YAML: {e}") from e
    if not isinstance(base, dict):
        raise CommandLineError("--scenario_text must be a YAML mapping")

    def merge(a: dict, b: dict) -> dict:
        out = dict(a)
        for k, v in b.items():
            out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
        return out

    return json.dumps(merge(base, overrides))


def _scenario_from_args(args):
    from relafford_drake.scenes.scenario import load_scenario

    task = getattr(args, "task", None)
    if task and args.object:
        raise CommandLineError("--task and --object are exclusive: a rigid task has no object")
    name = args.scenario if args.scenario is not None else (task or "microwave")
    return load_scenario(
        name,
        args.scenario_file,
        _merged(args.scenario_text, _variant_overrides(args)),
        seed=args.seed,
        object=args.object,
        robot=args.robot,
        instruction=args.instruction,
        reasoner=args.reasoner,
        disturbance=args.disturb,
        object_state=args.start,
        distractors=args.distractors,
        task=task,
    )


def format_topology(t) -> str:
    """The one-line summary of a Topology that ``relafford run`` prints before simulating."""
    return (
        f"topology: {t.category}: primary '{t.primary}' -> anchor '{t.anchor}', "
        f"{t.joint.value} ({t.action.value}, {t.direction.value}, "
        f"q_target {t.q_target:+.3f}, axis rule {t.axis_rule.value})"
    )


def format_result(r) -> list[str]:
    """The lines ``relafford run`` prints for an EpisodeResult (phases, latency, outcome)."""
    lines = [
        "phases: "
        + " -> ".join(
            f"{p['phase']}@{p['t']:.2f}s" + (f" [{p['event']}]" if "event" in p else "")
            for p in r.phases
        )
    ]
    lines.append(
        "latency (ms): "
        + ", ".join(
            f"{k} {v:.1f}"
            for k, v in r.latency_ms.items()
            if isinstance(v, float | int) and not isinstance(v, bool) and k != "tracking_hz_sim"
        )
    )
    if r.axis_error_deg is not None:
        extra = f", {r.axis_distance_cm:.2f} cm" if r.axis_distance_cm is not None else ""
        lines.append(f"axis error: {r.axis_error_deg:.2f} deg{extra}")
    verdict = "SUCCESS" if r.success else f"FAILED ({r.failure_reason})"
    if r.task:
        metrics = ", ".join(f"{k} {v}" for k, v in (r.task_metrics or {}).items())
        lines.append(
            f"{r.task}: {metrics}; {r.sim_time_s:.1f} s simulated in {r.wall_time_s:.1f} s: "
            f"{verdict}"
        )
        return lines
    unit = "m" if r.joint_type == "prismatic" else "rad"
    lines.append(
        f"joint moved {r.joint_delta:+.3f} {unit} (target {r.q_target:+.3f}); replans {r.replans}; "
        f"{r.sim_time_s:.1f} s simulated in {r.wall_time_s:.1f} s: {verdict}"
    )
    return lines


def _cmd_run(args) -> int:
    scenario = _scenario_from_args(args)
    if args.print_scenario:
        from relafford_drake.scenes.scenario import dump_scenario

        sys.stdout.write(dump_scenario(scenario))
        return 0
    record = _check_record_path(args.record)
    if not args.json and not args.quiet and sys.stderr.isatty():
        # A person is watching: say what slow first-time work is going on.
        from relafford_drake.progress import show_on_stderr

        show_on_stderr()
    meshcat = None
    if args.meshcat or args.meshcat_host is not None or record is not None:
        meshcat = make_meshcat(args.meshcat_host or DEFAULT_MESHCAT_HOST)
    # Looked up at call time (not imported at the top) so that `relafford objects` and the
    # error paths above stay fast, and tests can stand in a fake episode module.
    episode = importlib.import_module("relafford_drake.episode")
    built = episode.make_episode_diagram(
        scenario, meshcat=meshcat, show_truth=getattr(args, "show_truth_axis", False)
    )
    # Only now that the episode is known to build: nothing is printed for a refused input.
    info = sys.stderr if args.json else sys.stdout
    if meshcat is not None and not args.quiet:
        print(f"Meshcat: {meshcat.web_url()}", file=info, flush=True)
    if not args.json and not args.quiet:
        print(format_topology(built.topology), flush=True)
    result = episode.simulate(built, record=record)
    if args.json:
        print(json.dumps(result.to_dict()))
    elif not args.quiet:
        print("\n".join(format_result(result)))
        if record is not None:
            print(f"recording: {record}")
    return 0


def _cmd_topology(args) -> int:
    from relafford_drake.knowledge.commands import topology_command

    return topology_command(args)


def _cmd_objects(args) -> int:
    from relafford_drake.knowledge.rigid_tasks import RIGID_RELATIONS
    from relafford_drake.scenes.objects import describe_categories

    rows = describe_categories()
    tasks = [
        {
            "task": r.task,
            "instruction": r.instruction,
            "primary": r.primary,
            "anchor": r.anchor,
            "joint": r.joint.value,
        }
        for r in RIGID_RELATIONS
    ]
    if args.json:
        print(json.dumps(rows if not args.tasks else tasks))
    else:
        for row in rows:
            print(f"{row['category']:<18} {row['primary']} -> {row['anchor']} ({row['joint']})")
        print("rigid tasks (relafford run --task NAME):")
        for t in tasks:
            edge = f"{t['primary']} -> {t['anchor']} ({t['joint']})"
            print(f"  {t['task']:<16} {edge}: {t['instruction']!r}")
    return 0


def _cmd_eval(args) -> int:
    if args.what == "perception":
        from relafford_drake.bench.perception import run

        return run(args)
    if args.what == "topology":
        from relafford_drake.knowledge.commands import eval_topology_command

        return eval_topology_command(args)
    raise RelaffordError(f"unknown evaluation {args.what!r}")


def build_parser() -> ArgumentParser:
    parser = ArgumentParser(prog="relafford", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    _add_run_parser(sub)

    p = sub.add_parser("topology", help="infer the relational topology of an instruction")
    p.add_argument("instruction")
    p.add_argument("--json", action="store_true")
    p.add_argument("--reasoner", default=None)

    p = sub.add_parser("objects", help="list the object categories and the rigid tasks")
    p.add_argument("--json", action="store_true")
    p.add_argument("--tasks", action="store_true", help="with --json: the rigid tasks instead")

    from relafford_drake.bench.suite import add_parser as add_bench_parser

    add_bench_parser(sub)

    p = sub.add_parser("eval", help="evaluations")
    p.add_argument("what", choices=["topology", "perception"])
    p.add_argument("--reasoner", default=None, help="topology: comma-separated reasoners")
    p.add_argument("--json", action="store_true")
    p.add_argument("--limit", type=int, default=None, help="topology: the first N instructions")
    p.add_argument("--scenes", type=int, default=13, help="perception: number of scenes")
    p.add_argument("--seed-base", type=int, default=100, help="perception: seed of scene 0")
    p.add_argument("--segmenter", default="label", help="perception: label or geometric")
    p.add_argument(
        "--corruption", default=None, help="perception: one condition (default: all of them)"
    )
    p.add_argument("--out", default=None, help="perception: JSON lines, appended, resumable")
    p.add_argument(
        "--distractors", type=int, default=0, help="perception: random objects around the object"
    )
    p.add_argument(
        "--object",
        action="append",
        default=None,
        help="perception: a category or a PartNet-Mobility folder (repeatable; default: all "
        "13 categories), scene i the (i mod n)-th",
    )
    p.add_argument(
        "--instruction", default=None, help="perception: the task of a PartNet-Mobility --object"
    )
    p.add_argument(
        "--objects",
        default=None,
        help="perception: every PartNet-Mobility folder under DIR, one scene each on --seed-base, "
        "its instruction from K by its category (else DIR's README table)",
    )
    p.add_argument("--only", default=None, help="perception: with --objects, these ids (ID,ID)")
    return parser


def _cmd_bench(args) -> int:
    from relafford_drake.bench.suite import command

    return command(args)


_COMMANDS = {
    "run": _cmd_run,
    "topology": _cmd_topology,
    "objects": _cmd_objects,
    "eval": _cmd_eval,
    "bench": _cmd_bench,
}


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code (0, 2 for a user error, 1 for an internal
    error, whose traceback goes to a file, 130 on Ctrl-C)."""
    import logging

    logging.getLogger("drake").setLevel(logging.ERROR)
    try:
        args = build_parser().parse_args(argv)
        return _COMMANDS[args.command](args)
    except SystemExit as e:  # --help
        return e.code if isinstance(e.code, int) else 0
    except RelaffordError as e:
        print(f"relafford: error: {one_line(e)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("relafford: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # a bug: one line here, the traceback kept in a file
        if os.environ.get("RELAFFORD_DEBUG"):
            raise
        path = _keep_traceback()
        print(
            f"relafford: internal error: {type(e).__name__}: {one_line(e)} (a bug; the "
            f"traceback is in {path}, RELAFFORD_DEBUG=1 prints it here)",
            file=sys.stderr,
        )
        return 1


def _keep_traceback() -> str:
    """Write the exception being handled to a new file in the temporary folder; its path."""
    import tempfile
    import traceback

    with tempfile.NamedTemporaryFile(
        "w", prefix="relafford-error-", suffix=".txt", delete=False
    ) as f:
        traceback.print_exc(file=f)
        return f.name


if __name__ == "__main__":
    sys.exit(main())
