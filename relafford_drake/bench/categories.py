"""The procedural category suite: every category × seeds (× tilts), whole episodes, one table.

usage: python -m relafford_drake.bench.categories [--objects A,B] [--seeds 10-19] [--tilt 0,10]
                                                  [--jobs 2] [--out results/categories.jsonl]

Each case is one ``run_episode`` on the ``microwave`` scenario with the category's object and
instruction (``bench.axes.CATEGORY_INSTRUCTIONS``), the seed, and ``object_tilt_deg``. Rows are
appended to ``--out`` as they finish (one JSON line each, fsync'd), keyed by category, seed and
tilt, so a killed run resumes where it stopped. The table gives per category: success (the
part moved ≥ 0.1 rad or m the asked way while the robot held it), the strict rate (reached the
target), the median axis error of the perceived axis and, where online refinement replanned,
of the refined one, and the median wall time; then the averages beside the paper's, which are
on SAPIEN PartNet-Mobility objects, not on these Drake procedural ones.
"""

from __future__ import annotations

import argparse
import functools
import json
import statistics
from pathlib import Path

import yaml

from relafford_drake.bench import episodes
from relafford_drake.bench.axes import CATEGORY_INSTRUCTIONS
from relafford_drake.bench.episodes import parse_seeds
from relafford_drake.bench.stats import median

# RelAfford6D's Table 1 averages (success on SAPIEN PartNet-Mobility).
PAPER_AVERAGES = {
    "Where2Act": 0.27,
    "FlowBot3D": 0.40,
    "ManipLLM": 0.62,
    "RoboMamba": 0.68,
    "RelAfford6D": 0.74,
}


def run_case(case: tuple, overrides: str = "{}", distractors: int = 0) -> dict:
    """One episode: (category, seed, tilt_deg) → its result row; ``overrides`` is YAML laid
    over the scenario (e.g. ``{sequencer: {planner: {enabled: false}}}``)."""
    import logging

    from relafford_drake.episode import run_episode
    from relafford_drake.scenes.scenario import load_scenario

    logging.getLogger("drake").setLevel(logging.ERROR)
    category, seed, tilt = case
    text = yaml.safe_load(overrides) or {}
    text = {
        **text,
        "object_tilt_deg": tilt,
        **({"distractors": distractors} if distractors else {}),
    }
    scenario = load_scenario(
        "microwave",
        None,
        json.dumps(text),
        seed=seed,
        instruction=CATEGORY_INSTRUCTIONS[category],
        object=category,
    )
    try:
        row = run_episode(scenario).to_dict()
    except Exception as e:  # one episode's crash must not end the suite
        row = {"success": False, "failure_reason": f"error: {type(e).__name__}: {e}"}
    return {**row, "category": category, "seed": seed, "tilt_deg": float(tilt)}


def _key(row: dict) -> tuple:
    return (row["category"], int(row["seed"]), float(row["tilt_deg"]))


def read_done(out: Path) -> dict:
    return episodes.read_done(out, _key)


def _fmt(v, unit: str, digits: int = 2) -> str:
    return "–" if v is None else f"{v:.{digits}f}{unit}"


def _axis_cell(rows: list[dict], refined: bool) -> str:
    """'median angle / median distance' of the perceived axis, or with ``refined`` of the
    refined one where there is one (else the perceived)."""

    def pick(r, key, refined_key):
        v = r.get(refined_key) if refined else None
        return r.get(key) if v is None else v

    angle = median(pick(r, "axis_error_deg", "axis_error_refined_deg") for r in rows)
    dist = median(pick(r, "axis_distance_cm", "axis_distance_refined_cm") for r in rows)
    return _fmt(angle, "°") + " / " + _fmt(dist, " cm")


def table(rows: list[dict]) -> str:
    """The Markdown table of a set of rows of one tilt."""
    lines = [
        "| category | success | reached | axis error (perceived) | after refinement "
        "| refined in | wall time |",
        "|---|---|---|---|---|---|---|",
    ]
    by_cat: dict[str, list[dict]] = {}
    for r in rows:
        by_cat.setdefault(r["category"], []).append(r)
    rates, reach = [], []
    for category, rs in by_cat.items():
        n = len(rs)
        ok = sum(bool(r.get("success")) for r in rs)
        reached = sum(bool(r.get("reached_target")) for r in rs)
        rates.append(ok / n)
        reach.append(reached / n)
        before = _axis_cell(rs, refined=False)
        # After refinement: the refined axis where a refinement replanned, else the perceived.
        after = _axis_cell(rs, refined=True)
        refined = sum(bool(r.get("refinements") or r.get("axis_switches")) for r in rs)
        wall = _fmt(median(r.get("wall_time_s") for r in rs), " s", 0)
        lines.append(
            f"| {category} | {ok}/{n} | {reached}/{n} | {before} | {after} | {refined}/{n} "
            f"| {wall} |"
        )
    if rates:
        lines.append(
            f"| **average** | **{statistics.mean(rates):.2f}** | **{statistics.mean(reach):.2f}**"
            " | | | | |"
        )
    return "\n".join(lines)


def reach_contacts(rows: list[dict]) -> str:
    """How many episodes had an arm link touch the object, or the table (or a distractor),
    during the reach, and for how long in total (evaluation.ReachContacts)."""
    obj = [r.get("reach_contact_object_s") for r in rows]
    other = [r.get("reach_contact_table_s") for r in rows]
    obj, other = [v for v in obj if v is not None], [v for v in other if v is not None]
    return (
        f"Contacts during the reach: arm–object in {sum(v > 0 for v in obj)}/{len(obj)} "
        f"episodes ({sum(obj):.2f} s in all), arm–table/other in "
        f"{sum(v > 0 for v in other)}/{len(other)} ({sum(other):.2f} s)."
    )


def failures(rows: list[dict]) -> list[str]:
    return [
        f"{r['category']} seed {r['seed']}: {r.get('failure_reason') or 'moved too little'} "
        f"(moved {r.get('joint_delta')})"
        for r in rows
        if not r.get("success")
    ]


def main(argv=None) -> int:
    from relafford_drake.scenes.objects import categories

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--objects", default=",".join(categories()))
    ap.add_argument("--seeds", default="10-19")
    ap.add_argument("--tilt", default="0", help="comma-separated object_tilt_deg values")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default="results/categories.jsonl")
    ap.add_argument("--distractors", type=int, default=0, help="distractor objects per scene")
    ap.add_argument(
        "--scenario_text",
        default="{}",
        help="YAML laid over every scenario, e.g. '{sequencer: {planner: {enabled: false}}}' "
        "(use one --out per variant: rows are keyed by category, seed and tilt)",
    )
    args = ap.parse_args(argv)
    tilts = [float(t) for t in args.tilt.split(",")]
    objects = args.objects.split(",")
    unknown = [o for o in objects if o not in CATEGORY_INSTRUCTIONS]
    if unknown:
        ap.error(f"no instruction for {unknown}; known: {sorted(CATEGORY_INSTRUCTIONS)}")
    cases = [(o, s, t) for t in tilts for o in objects for s in parse_seeds(args.seeds)]
    done = episodes.run_cases(
        cases,
        functools.partial(run_case, overrides=args.scenario_text, distractors=args.distractors),
        Path(args.out),
        _key,
        args.jobs,
        lambda row: (
            f"{row['category']} seed {row['seed']} tilt {row['tilt_deg']:g}: "
            f"{'ok' if row.get('success') else 'FAIL'} moved {row.get('joint_delta')} "
            f"{row.get('failure_reason') or ''}"
        ),
    )
    for tilt in tilts:
        rows = [done[c] for c in cases if c in done and c[2] == tilt]
        print(f"\n## tilt {tilt:g}° ({len(rows)} episodes)\n")
        print(table(rows))
        print(reach_contacts(rows))
        for line in failures(rows):
            print(f"- {line}")
    print(
        "\nThe paper's averages (SAPIEN PartNet-Mobility, not these Drake procedural objects): "
        + ", ".join(f"{k} {v:.2f}" for k, v in PAPER_AVERAGES.items())
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
