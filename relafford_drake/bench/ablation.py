"""The paper's closed-loop ablation: full system, open loop and anchor-free, under the
movable-base disturbance (``moved_base``: 5–15 cm and 10–25° about the vertical, seeded).

usage: python -m relafford_drake.bench.ablation [--objects microwave,cabinet,cabinet_drawer]
           [--seeds 30-49] [--variants full,open_loop,anchor_free[,stiff]] [--jobs 2] [--out F]

``stiff`` (not one of the paper's rows, not run unless named) is the full system with the
held-part compliance off (``compliance: {enabled: false}``): the arm's joint PD alone.

One ``run_episode`` per (variant, object, seed), each row appended to ``--out`` (JSON lines,
fsynced) as it finishes, so a killed run resumes where it stopped. The table gives per
variant and object: success (≥ 0.1 rad or m in the asked direction, while held), reached
target, and the replans' latency (median of the episodes' means, and the largest p95).
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

from relafford_drake.bench.axes import CATEGORY_INSTRUCTIONS
from relafford_drake.bench.episodes import parse_seeds, run_cases

# What each variant lays over the scenario (the CLI's --open-loop and --anchor-free).
VARIANTS = {
    "full": {},
    "open_loop": {"replanner": {"enabled": False}},
    "anchor_free": {"tracker": {"track_anchor": False}},
    "stiff": {"compliance": {"enabled": False}},
}
DEFAULT_VARIANTS = ("full", "open_loop", "anchor_free")
# The paper's ablation (success, its suite).
PAPER = {"full": 0.744, "open_loop": 0.35, "anchor_free": 0.485}


def run_case(case: tuple) -> dict:
    """One episode: (variant, object, seed) → its result row."""
    import logging

    from relafford_drake.episode import run_episode
    from relafford_drake.scenes.scenario import load_scenario

    logging.getLogger("drake").setLevel(logging.ERROR)
    variant, obj, seed = case
    scenario = load_scenario(
        "moved_base",
        None,
        json.dumps(VARIANTS[variant]),
        seed=seed,
        instruction=CATEGORY_INSTRUCTIONS[obj],
        object=obj,
    )
    try:
        row = run_episode(scenario).to_dict()
    except Exception as e:  # one episode's crash must not end the suite
        row = {"success": False, "failure_reason": f"error: {type(e).__name__}: {e}"}
    return {**row, "variant": variant, "category": obj, "seed": seed}


def _key(row: dict) -> tuple:
    return (row["variant"], row["category"], int(row["seed"]))


def _replan_latency(rows: list[dict]) -> str:
    means, p95s = [], []
    for r in rows:
        detail = (r.get("latency_ms") or {}).get("detail") or {}
        replan = detail.get("replan")
        if replan:
            means.append(replan["mean"])
            p95s.append(replan["p95"])
    if not means:
        return "–"
    return f"{statistics.median(means):.2f} / {max(p95s):.2f} ms"


def table(rows: list[dict], variants, objects) -> str:
    lines = [
        "| variant | object | success | reached | displaced (median) | replans (median) "
        "| replan latency (median / max p95) |",
        "|---|---|---|---|---|---|---|",
    ]
    for v in variants:
        every = []
        for o in objects:
            rs = [r for r in rows if r["variant"] == v and r["category"] == o]
            if not rs:
                continue
            every += rs
            disp = [r.get("object_displacement_m") or 0.0 for r in rs]
            lines.append(
                f"| {v} | {o} | {sum(bool(r.get('success')) for r in rs)}/{len(rs)} "
                f"| {sum(bool(r.get('reached_target')) for r in rs)}/{len(rs)} "
                f"| {100 * statistics.median(disp):.1f} cm "
                f"| {statistics.median([r.get('replans') or 0 for r in rs]):g} "
                f"| {_replan_latency(rs)} |"
            )
        if every:
            n = len(every)
            lines.append(
                f"| **{v}** | all | **{sum(bool(r.get('success')) for r in every) / n:.2f}** "
                f"| **{sum(bool(r.get('reached_target')) for r in every) / n:.2f}** | | "
                f"| {_replan_latency(every)} |"
            )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--objects", default="microwave,cabinet,cabinet_drawer")
    ap.add_argument("--seeds", default="30-49")
    ap.add_argument("--variants", default=",".join(DEFAULT_VARIANTS))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default="results/ablation.jsonl")
    args = ap.parse_args(argv)
    objects, variants = args.objects.split(","), args.variants.split(",")
    unknown = [o for o in objects if o not in CATEGORY_INSTRUCTIONS]
    unknown += [v for v in variants if v not in VARIANTS]
    if unknown:
        ap.error(
            f"unknown {unknown}; objects {sorted(CATEGORY_INSTRUCTIONS)}, variants {list(VARIANTS)}"
        )
    cases = [(v, o, s) for o in objects for s in parse_seeds(args.seeds) for v in variants]
    done = run_cases(
        cases,
        run_case,
        Path(args.out),
        _key,
        args.jobs,
        lambda row: (
            f"{row['variant']} {row['category']} seed {row['seed']}: "
            f"{'ok' if row.get('success') else 'FAIL'} moved {row.get('joint_delta')} "
            f"reached {row.get('reached_target')} {row.get('failure_reason') or ''}"
        ),
    )
    rows = [done[c] for c in cases if c in done]
    print(f"\n## closed-loop ablation under the moved base ({len(rows)} episodes)\n")
    print(table(rows, variants, objects))
    print(
        "\nThe paper's ablation (its suite, SAPIEN): "
        + ", ".join(f"{k} {v:.3f}" for k, v in PAPER.items())
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
