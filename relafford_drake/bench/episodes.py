"""Benchmark: many episodes, one JSON line each, resumable; prints the summary table.

    python -m relafford_drake.bench.episodes --seeds 0-9 --out results/microwave.jsonl

Each finished episode is appended (and flushed) as one line, so a killed run loses at most the
episode in progress; a rerun skips (instruction, object, robot, seed) rows already present.
An episode that raises is recorded with its error as the failure reason.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

from relafford_drake.errors import RelaffordError


def parse_seeds(text: str) -> list[int]:
    seeds: list[int] = []
    for part in text.split(","):
        if "-" in part:
            lo, hi = part.split("-")
            seeds.extend(range(int(lo), int(hi) + 1))
        elif part:
            seeds.append(int(part))
    return seeds


def _key(row: dict) -> tuple:
    return (row["instruction"], row.get("category", ""), row.get("robot", ""), row["seed"])


def run(args) -> list[dict]:
    from relafford_drake.episode import run_episode
    from relafford_drake.scenes.scenario import load_scenario

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = [json.loads(line) for line in out.read_text().splitlines()] if out.exists() else []
    done = {_key(r) for r in rows}
    for seed in parse_seeds(args.seeds):
        scenario = load_scenario(
            args.scenario,
            seed=seed,
            instruction=args.instruction,
            object=args.object,
            robot=args.robot,
        )
        key = (scenario.instruction, scenario.object, scenario.robot, seed)
        if key in done:
            continue
        try:
            row = run_episode(scenario).to_dict()
        except RelaffordError as e:
            row = {
                "instruction": scenario.instruction,
                "seed": seed,
                "robot": scenario.robot,
                "category": scenario.object,
                "success": False,
                "failure_reason": str(e),
            }
        with out.open("a") as f:
            f.write(json.dumps(row) + "\n")
            f.flush()
        rows.append(row)
        print(
            f"seed {seed}: {'ok' if row['success'] else 'FAIL'} "
            f"delta {row.get('joint_delta')} {row.get('failure_reason') or ''}",
            flush=True,
        )
    return rows


def summarize(rows: list[dict]) -> str:
    n = len(rows)
    if n == 0:
        return "no episodes"
    ok = sum(r["success"] for r in rows)
    reached = sum(r.get("reached_target", False) for r in rows)
    walls = [r["wall_time_s"] for r in rows if "wall_time_s" in r]
    lines = [
        f"episodes {n}: success {ok}/{n} ({100 * ok / n:.0f} %), reached target {reached}/{n}",
        f"median wall time per episode: {statistics.median(walls):.1f} s" if walls else "",
    ]
    for stage in ("init", "topology", "perception", "tracking", "replan", "control"):
        values = [
            r["latency_ms"][stage]
            for r in rows
            if r.get("latency_ms") and r["latency_ms"].get(stage) is not None
        ]
        if values:
            lines.append(f"  {stage:<10} median {statistics.median(values):8.2f} ms")
    axis = [r["axis_error_deg"] for r in rows if r.get("axis_error_deg") is not None]
    dist = [r["axis_distance_cm"] for r in rows if r.get("axis_distance_cm") is not None]
    if axis:
        lines.append(
            f"axis error: median {statistics.median(axis):.2f} deg"
            + (f", {statistics.median(dist):.2f} cm" if dist else "")
        )
    failures = [r["failure_reason"] for r in rows if not r["success"]]
    for reason in failures:
        lines.append(f"  failure: {reason}")
    return "\n".join(line for line in lines if line)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", default="0-9")
    p.add_argument("--instruction", default="open the microwave door")
    p.add_argument("--scenario", default="microwave")
    p.add_argument("--object", default=None)
    p.add_argument("--robot", default=None)
    p.add_argument("--out", default="results/episodes.jsonl")
    args = p.parse_args(argv)
    import logging

    logging.getLogger("drake").setLevel(logging.ERROR)
    rows = run(args)
    print(summarize(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
