"""Benchmark: many episodes, one JSON line each, resumable; prints the summary table.

    python -m relafford_drake.bench.episodes --seeds 0-9 --out results/microwave.jsonl

Each seed's scenario is resolved as ``relafford run`` resolves it (named scenario,
``--scenario_text``, then the flags). Every row carries that scenario as YAML
(``dump_scenario``) and its ``scenario_key``, the SHA-256 of the YAML, and a rerun skips
the scenarios whose key is already in the file: the key describes what was asked, so it
matches however the episode reports the object (a PartNet folder's category, a URDF arm's
model name, ``cabinet_drawer``'s knowledge-base category). Rows written before keys existed
are matched on (instruction, category, robot, seed), with the category and robot resolved
the way the episode reports them.

Each finished episode is appended as one line with a single ``write`` and an ``fsync``, so a
killed run loses at most the episode in progress; a truncated last line left by a kill is cut
off the file and its episode runs again. An episode that raises is recorded with its error as
the failure reason (and is not rerun).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import sys
from pathlib import Path

from relafford_drake.errors import ArgumentParser, RelaffordError, one_line


def parse_seeds(text: str) -> list[int]:
    """``"0-4,7"`` → ``[0, 1, 2, 3, 4, 7]``."""
    seeds: list[int] = []
    try:
        for part in text.split(","):
            if "-" in part.strip()[1:]:
                lo, hi = part.rsplit("-", 1)
                seeds.extend(range(int(lo), int(hi) + 1))
            elif part.strip():
                seeds.append(int(part))
    except ValueError as e:
        raise RelaffordError(f"--seeds {text!r}: use a list such as 0-9 or 0,3,5-7") from e
    return seeds


def scenario_key(scenario) -> str:
    """SHA-256 of the scenario's YAML: equal for equal scenarios, however they were given."""
    from relafford_drake.scenes.scenario import dump_scenario

    return hashlib.sha256(dump_scenario(scenario).encode()).hexdigest()


def _legacy_key(row: dict) -> tuple:
    return (row.get("instruction"), row.get("category", ""), row.get("robot", ""), row.get("seed"))


def _reported_names(scenario) -> tuple[set[str], set[str]]:
    """The category and robot names an episode of ``scenario`` may have written in a row
    (those of a row from an exception included), for rows that predate ``scenario_key``."""
    categories, robots = {scenario.object}, {scenario.robot}
    try:
        from relafford_drake.scenes.objects import load_object

        categories.add(load_object(scenario).category)
    except Exception:  # an object that does not load was recorded by its name
        pass
    try:
        from relafford_drake.scenes.robots import robot_spec

        robots.add(robot_spec(scenario.robot).name)
    except Exception:
        pass
    return categories, robots


def read_rows(path: Path) -> list[dict]:
    """The rows of a results file. A last line without its newline (a run killed while
    appending) is cut off the file, so that the next append starts on a line of its own."""
    if not path.exists():
        return []
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        keep = data.rfind(b"\n") + 1
        with path.open("r+b") as f:
            f.truncate(keep)
            f.flush()
            os.fsync(f.fileno())
        print(
            f"{path}: dropped a truncated last line ({len(data) - keep} bytes); rerunning it",
            file=sys.stderr,
        )
        data = data[:keep]
    rows = []
    for number, line in enumerate(data.decode("utf-8", errors="replace").splitlines(), 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            print(f"{path}:{number}: not a JSON row, ignored", file=sys.stderr)
            continue
        if isinstance(row, dict):
            rows.append(row)
    return rows


def append_row(path: Path, row: dict) -> None:
    """Append ``row`` as one JSON line: one ``write`` of the whole line, then ``fsync``."""
    data = (json.dumps(row) + "\n").encode()
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        written = os.write(fd, data)
        while written < len(data):  # only on a full disk or a signal; still in order
            written += os.write(fd, data[written:])
        os.fsync(fd)
    finally:
        os.close(fd)


# Fresh worker processes every CASES_PER_WORKER cases each: each station leaves about a
# dozen file descriptors open after it is gone (the render engine's), so a long run in one
# process ends in "FD_SETSIZE" aborts (not ``max_tasks_per_child``, with which Python 3.11's
# pool hung when its first worker retired).
CASES_PER_WORKER = 10


def read_done(path: Path, key) -> dict:
    """The rows of a results file (:func:`read_rows`) by ``key(row)``; a row without the
    key's fields (another file's) is skipped, so its case runs again."""
    done = {}
    for row in read_rows(path):
        try:
            done[key(row)] = row
        except (KeyError, TypeError, ValueError):
            continue
    return done


def run_cases(
    cases: list, run, path: Path, key, jobs: int, describe, case_key=None, on_start=None
) -> dict:
    """Run the ``cases`` not yet in the results file ``path`` (by ``key`` of a row, which
    must equal ``case_key(case)``, the case itself by default) with ``run(case) -> row`` in
    ``jobs`` spawned worker processes, appending each row as it finishes (:func:`append_row`)
    and printing ``describe(row)`` (nothing for None); a killed run loses only the cases in
    flight. ``on_start(todo)`` is told the cases that will run. Returns every row by key.
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    case_key = case_key or (lambda c: c)
    path.parent.mkdir(parents=True, exist_ok=True)
    done = read_done(path, key)
    todo = [c for c in cases if case_key(c) not in done]
    if on_start is not None:
        on_start(todo)
    context = multiprocessing.get_context("spawn")
    batch = max(1, jobs) * CASES_PER_WORKER
    for start in range(0, len(todo), batch):
        with ProcessPoolExecutor(max(1, jobs), mp_context=context) as pool:
            futures = [pool.submit(run, c) for c in todo[start : start + batch]]
            for future in as_completed(futures):
                row = future.result()
                append_row(path, row)
                done[key(row)] = row
                text = describe(row)
                if text is not None:
                    print(text, flush=True)
    return done


class ResumeIndex:
    """Which scenarios a results file already holds."""

    def __init__(self, rows: list[dict]):
        self._keys = {r["scenario_key"] for r in rows if r.get("scenario_key")}
        self._legacy = {_legacy_key(r) for r in rows if not r.get("scenario_key")}

    def __contains__(self, scenario) -> bool:
        if scenario_key(scenario) in self._keys:
            return True
        if not self._legacy:
            return False
        categories, robots = _reported_names(scenario)
        return any(
            (scenario.instruction, c, r, scenario.random_seed) in self._legacy
            for c in categories
            for r in robots
        )

    def add(self, key: str) -> None:
        self._keys.add(key)


def _error_row(scenario, error: Exception) -> dict:
    reason = str(error) if isinstance(error, RelaffordError) else f"{type(error).__name__}: {error}"
    return {
        "instruction": scenario.instruction,
        "seed": scenario.random_seed,
        "robot": scenario.robot,
        "category": scenario.object,
        "success": False,
        "reached_target": False,
        "failure_reason": reason,
        "error_type": type(error).__name__,
    }


def run(args) -> list[dict]:
    """Run every seed not yet in ``args.out``; returns all the file's rows (old and new)."""
    from relafford_drake.scenes.scenario import dump_scenario, load_scenario

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = read_rows(out)
    done = ResumeIndex(rows)
    scenarios = [
        load_scenario(
            args.scenario,
            getattr(args, "scenario_file", None),
            getattr(args, "scenario_text", "{}"),
            seed=seed,
            instruction=args.instruction,
            object=args.object,
            robot=args.robot,
        )
        for seed in parse_seeds(args.seeds)
    ]
    for scenario in scenarios:
        if scenario in done:
            continue
        from relafford_drake.episode import run_episode

        text = dump_scenario(scenario)
        key = hashlib.sha256(text.encode()).hexdigest()
        try:
            row = run_episode(scenario).to_dict()
        except Exception as e:  # one episode's crash must not end the benchmark
            row = _error_row(scenario, e)
        row["scenario_key"] = key
        row["scenario"] = text
        append_row(out, row)
        done.add(key)
        rows.append(row)
        print(
            f"seed {scenario.random_seed}: {'ok' if row['success'] else 'FAIL'} "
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


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(prog="relafford-bench", description=__doc__.split("\n")[0])
    p.add_argument("--seeds", default="0-9", help="e.g. 0-9 or 0,3,5-7")
    p.add_argument("--instruction", default=None, help="the instruction (default: the scenario's)")
    p.add_argument("--scenario", default="microwave", help="named scenario ('' for defaults)")
    p.add_argument("--scenario_file", default=None, help="YAML file of named scenarios")
    p.add_argument(
        "--scenario_text", default="{}", metavar="YAML", help="YAML laid over the scenario"
    )
    p.add_argument("--object", default=None)
    p.add_argument("--robot", default=None)
    p.add_argument("--out", default="results/episodes.jsonl")
    return p


def main(argv=None) -> int:
    import logging

    logging.getLogger("drake").setLevel(logging.ERROR)
    try:
        args = build_parser().parse_args(argv)
        rows = run(args)
    except SystemExit as e:  # --help
        return e.code if isinstance(e.code, int) else 0
    except RelaffordError as e:
        print(f"relafford-bench: error: {one_line(e)}", file=sys.stderr)
        return 2
    print(summarize(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
