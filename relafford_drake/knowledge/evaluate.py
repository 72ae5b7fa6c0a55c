"""Evaluation of the reasoners on the project's labelled instruction set.

Metrics per reasoner (``relafford eval topology``):

- ``exact``: the item's full topology list is right — for every step the category, primary
  part (hence anchor, action, joint and axis rule, which K fixes per relation), direction and
  ``q_target`` (within 1e-3 absolute) — or, for a bad-input item, an InstructionError was raised;
- ``joint`` and ``direction``: per labelled step of the valid items (a raised error counts wrong);
- ``rejected``: bad-input items correctly refused; ``false_rejects``: valid items refused;
- latency per instruction (mean, median, p95, max; ms, warm: the reasoner is built first).
"""

from __future__ import annotations

import json
import math
import re
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from relafford_drake.errors import InstructionError, KnowledgeBaseError, RelaffordError
from relafford_drake.knowledge.kb import DATA_DIR, KnowledgeBase, load_knowledge_base

EVAL_PATH = DATA_DIR / "eval_topology.yaml"
Q_TOL = 1e-3


@dataclass(frozen=True)
class ExpectedStep:
    category: str
    primary: str
    joint: str
    direction: str
    q_target: float


@dataclass(frozen=True)
class EvalItem:
    text: str
    steps: tuple[ExpectedStep, ...]  # empty for an expected error

    @property
    def expects_error(self) -> bool:
        return not self.steps


def _q(label, default: float, direction: str, where: str) -> float:
    if label is None:
        mag = default
    elif isinstance(label, (int, float)):
        mag = float(label)
    else:
        m = re.fullmatch(r"\s*([0-9.]+)\s*(deg|cm|mm|m|rad|x)\s*", str(label))
        if not m:
            raise KnowledgeBaseError(f"eval set: {where}: cannot read target {label!r}")
        v, unit = float(m.group(1)), m.group(2)
        mag = {
            "deg": math.radians(v),
            "cm": v / 100,
            "mm": v / 1000,
            "m": v,
            "rad": v,
            "x": v * default,
        }[unit]
    return mag if direction == "open" else -mag


def load_eval_set(path: str | Path | None = None, kb: KnowledgeBase | None = None) -> list:
    """The labelled items, with labels checked against K (a typo is an error naming the item)."""
    kb = kb or load_knowledge_base()
    doc = yaml.safe_load(Path(path or EVAL_PATH).read_text())
    items = []
    for i, raw in enumerate(doc["items"]):
        if isinstance(raw, list):
            text, rows = raw[0], [raw[1:]]
        elif raw.get("error"):
            items.append(EvalItem(str(raw["text"]), ()))
            continue
        else:
            text, rows = raw["text"], raw["steps"]
        steps = []
        for row in rows:
            where = f"item {i} {text!r}"
            if len(row) != 4:
                raise KnowledgeBaseError(f"eval set: {where}: expected 4 label fields, got {row}")
            cat, primary, direction, q = row
            try:
                e = kb.entry(cat, primary)
            except KeyError as exc:
                raise KnowledgeBaseError(f"eval set: {where}: {exc.args[0]}") from None
            if direction not in ("open", "close"):
                raise KnowledgeBaseError(f"eval set: {where}: direction {direction!r}")
            r = e.relation
            default = r.open_target - r.close_target
            steps.append(
                ExpectedStep(r.category, r.primary, r.joint.value, direction,
                             _q(q, default, direction, where))
            )  # fmt: skip
        items.append(EvalItem(str(text), tuple(steps)))
    return items


def _step_ok(t, s: ExpectedStep) -> bool:
    return (
        t.category == s.category
        and t.primary == s.primary
        and t.direction.value == s.direction
        and abs(t.q_target - s.q_target) <= Q_TOL
    )


def _progress(items: list, name: str):
    """``items``, with a progress bar on stderr when a person is watching (a terminal): the
    SmolLM reasoners take seconds an instruction here."""
    if not sys.stderr.isatty():
        return items
    try:
        from tqdm import tqdm
    except ImportError:  # tqdm comes with the bench extra
        return items
    return tqdm(items, desc=name, unit="instr", file=sys.stderr, leave=False, disable=False)


def evaluate_reasoner(name: str, items: list[EvalItem], verbose: bool = False) -> dict:
    """Run one reasoner over ``items``; returns the metrics dict (see module docstring)."""
    from relafford_drake.knowledge.reasoners import get_reasoner

    t0 = time.perf_counter()
    reasoner = get_reasoner(name)
    build_s = time.perf_counter() - t0
    exact = joint_ok = dir_ok = n_steps = rejected = false_rejects = crashes = 0
    latencies, failures = [], []
    n_bad = sum(1 for it in items if it.expects_error)
    for it in _progress(items, name):
        t = time.perf_counter()
        try:
            out = reasoner.resolve(it.text)
            err = None
        except InstructionError as e:
            out, err = [], e
        except RelaffordError as e:  # a reasoner error is a wrong answer, not a crash
            out, err = [], e
        except Exception as e:  # noqa: BLE001 — counted and reported, never hidden
            out, err = [], e
            crashes += 1
        latencies.append((time.perf_counter() - t) * 1000.0)
        if it.expects_error:
            ok = isinstance(err, InstructionError)
            rejected += ok
        else:
            if err is not None:
                false_rejects += 1
            ok = len(out) == len(it.steps) and all(map(_step_ok, out, it.steps))
            for k, s in enumerate(it.steps):
                n_steps += 1
                if k < len(out):
                    joint_ok += out[k].joint.value == s.joint
                    dir_ok += out[k].direction.value == s.direction
        exact += ok
        if not ok:
            got = str(err) if err else [
                f"{x.category}/{x.primary}/{x.direction.value}/{x.q_target:+.3f}" for x in out
            ]  # fmt: skip
            want = "error" if it.expects_error else [
                f"{s.category}/{s.primary}/{s.direction}/{s.q_target:+.3f}" for s in it.steps
            ]  # fmt: skip
            failures.append({"text": it.text, "expected": want, "got": got})
    lat = sorted(latencies)
    n = len(items)
    return {
        "reasoner": name,
        "items": n,
        "exact": exact / n,
        "joint": joint_ok / max(n_steps, 1),
        "direction": dir_ok / max(n_steps, 1),
        "rejected": f"{rejected}/{n_bad}",
        "false_rejects": false_rejects,
        "crashes": crashes,
        "latency_ms": {
            "mean": statistics.fmean(lat),
            "median": statistics.median(lat),
            "p95": lat[min(n - 1, int(0.95 * n))],
            "max": lat[-1],
        },
        "build_s": build_s,
        "failures": failures,
    }


def run_eval_command(args) -> int:
    from relafford_drake.knowledge.reasoners import REASONERS

    names = (
        [r.strip() for r in args.reasoner.split(",") if r.strip()]
        if getattr(args, "reasoner", None)
        else [r for r in REASONERS if r != "openai"]
    )
    for n in names:
        if n not in REASONERS:
            raise RelaffordError(f"unknown reasoner {n!r}; choose from {', '.join(REASONERS)}")
    items = load_eval_set()
    if getattr(args, "limit", None):
        items = items[: args.limit]
    results = [evaluate_reasoner(n, items) for n in names]
    if getattr(args, "json", False):
        print(json.dumps(results))
        return 0
    print(f"{len(items)} instructions ({sum(i.expects_error for i in items)} bad inputs)")
    print(f"{'reasoner':<12} {'exact':>7} {'joint':>7} {'dir':>7} {'rejected':>9} "
          f"{'falserej':>8} {'mean ms':>8} {'p95 ms':>8} {'build s':>8}")  # fmt: skip
    for r in results:
        lat = r["latency_ms"]
        print(
            f"{r['reasoner']:<12} {100 * r['exact']:6.1f}% {100 * r['joint']:6.1f}% "
            f"{100 * r['direction']:6.1f}% {r['rejected']:>9} {r['false_rejects']:>8} "
            f"{lat['mean']:8.2f} {lat['p95']:8.2f} {r['build_s']:8.2f}"
        )
    for r in results:
        if r["failures"]:
            print(f"\n{r['reasoner']}: {len(r['failures'])} wrong")
            for f in r["failures"][:40]:
                print(f"  {f['text']!r}: expected {f['expected']}, got {f['got']}")
    return 0
