"""``relafford topology`` and ``relafford eval topology``."""

from __future__ import annotations

import json

from relafford_drake.knowledge import resolve_topology


def topology_command(args) -> int:
    """Print the topologies of ``args.instruction`` (one line each, or JSON with ``--json``)."""
    topologies = resolve_topology(args.instruction, getattr(args, "reasoner", None))
    if getattr(args, "json", False):
        print(json.dumps([t.to_dict() for t in topologies]))
        return 0
    for i, t in enumerate(topologies, 1):
        # prismatic joints and the object-level edges (fixed, planar) have targets in metres
        unit = "rad" if t.joint.value in ("revolute", "helical") else "m"
        print(
            f"{i}. {t.category}: {t.primary} -> {t.anchor} | {t.action.value} {t.joint.value} "
            f"({t.axis_rule.value}) | {t.direction.value} q_target={t.q_target:+.4f} {unit} "
            f"| {t.source} conf={t.confidence:.2f}"
        )
    return 0


def eval_topology_command(args) -> int:
    from relafford_drake.knowledge.evaluate import run_eval_command

    return run_eval_command(args)
