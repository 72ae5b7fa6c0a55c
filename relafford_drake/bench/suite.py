"""``relafford bench``: the paper's tables on our Drake tasks, in one resumable command.

    relafford bench --suite {articulated,rigid,ablation,robustness,disturbance,oracle,latency,
                             partnet,all}
                    [--trials N] [--seed-base S | --seeds LIST] [--workers W]
                    [--executor local|ray] [--out DIR] [--resume] [--clean-depth]
                    [--segmenter label|geometric] [--objects DIR [--only ID,ID]] [--json]

``--suite partnet --objects DIR`` runs every PartNet-Mobility folder under DIR (one holding
``mobility.urdf``) with the instruction K gives its category (``meta.json`` ``model_cat``;
a category K lacks is a recorded ``unknown_category`` failure), and tables, per object and
overall, how many opened (success and the joint moved ≥ 0.1 rad or m), how many of those
reached the target, and every failure reason counted.

Every row names its perception (``perception``: ``segmenter``, ``depth_noise``, ``oracle``
and which ``oracles``), read from the scenario the trial ran; every table says which
perception each figure used, and the partnet table keeps each perception's figures apart,
an oracle's marked as such.

A suite is a list of independent trials (:class:`Trial`: suite, variant, object, seed, the
named scenario and the YAML laid over it). Every trial's depth camera has the sensor model's
seeded noise and dropouts (``depth_noise.enabled: true``, scenes/depth_sensor.py) laid over
its scenario; ``--clean-depth`` runs them on exact rendered depth instead. Each row and each
table says which (``depth``: ``noisy`` or ``exact``). Each trial runs one ``run_episode`` in
a worker process (a local process pool, or Ray tasks with ``--executor ray``: ``ray.init()``
starts Ray on this machine, ``RAY_ADDRESS=ray://HEAD:10001`` or ``ray start --address`` joins
a cluster). Every finished trial is appended to ``DIR/results.jsonl`` as one JSON line (one
``write`` then ``fsync``: a killed run loses only the trials in flight) with the suite,
variant, seed, the resolved scenario as YAML, the result (latencies and failure reason
included) and the package, Drake and Python versions. Trials are keyed by a hash of the
suite, the variant and the resolved scenario, so ``--resume`` skips exactly what is recorded;
without it an existing non-empty results file is refused, never overwritten. The noise flag is
part of the resolved scenario, so a noisy trial and its exact twin have different keys; a
run's tables hold the rows of its own depth mode only (rows of the other mode in the same file
are counted, not mixed in). A trial that raises is recorded as a failure with its error and
the run goes on.

From the results file it writes ``summary.md`` and ``summary.json`` (the tables, every
figure naming its suite, segmentation backend and seeds) and PNG plots. A suite whose
capability is not built says "not available" and why; it never makes up a number.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import os
import statistics
import sys
from dataclasses import dataclass
from pathlib import Path

from relafford_drake.bench.stats import median
from relafford_drake.errors import RelaffordError
from relafford_drake.knowledge.rigid_tasks import RIGID_TASKS

SUITES = ("articulated", "rigid", "ablation", "robustness", "disturbance", "oracle", "latency")
# Real PartNet-Mobility objects from a folder the user has (--objects DIR): not one of the
# procedural SUITES, so ``--suite all`` runs it only when given --objects.
PARTNET = "partnet"
# An object counts as opened when its episode succeeded and the joint moved this much (rad
# or m), the paper's threshold.
OPENED_THRESHOLD = 0.1
# Suites whose capability the project does not have yet: what each would need (none now).
NOT_AVAILABLE: dict[str, str] = {}
# Seeds used while developing the methods (not for reported figures; see summary.md).
DEVELOPMENT_SEEDS = "0–29 (categories, objects, ablations), 100–112 (perception)"
DEFAULT_SEED_BASE = 1000
DEFAULT_TRIALS = 30
# Laid under every trial's overrides unless the run asks for exact depth (--clean-depth): the
# issue's "seeded, on by default in the benchmark scenarios, with a switch to turn it off".
NOISY_DEPTH = {"depth_noise": {"enabled": True}}
# The renderer's exact depth (an evaluation condition; noise is the scenario's default).
EXACT_DEPTH = {"depth_noise": {"enabled": False}}
# The paper's figures (RelAfford6D; SAPIEN PartNet-Mobility, not our Drake tasks).
PAPER_ARTICULATED = {
    "Where2Act": 0.27,
    "FlowBot3D": 0.40,
    "ManipLLM": 0.62,
    "RoboMamba": 0.68,
    "RelAfford6D": 0.74,
}
# PickCube / StackCube / PushCube success (ManiSkill3, SAPIEN; 250 trials each in the paper).
PAPER_RIGID = {
    "RelAfford6D": {"pick_cube": 1.0, "stack_cube": 1.0, "push_cube": 1.0},
    "RDT": {"pick_cube": 0.772, "stack_cube": 0.74, "push_cube": 1.0},
    "Diffusion Policy": {"pick_cube": 0.40, "stack_cube": 0.80, "push_cube": 0.88},
}
PAPER_ABLATION = {
    "full": 0.744,
    "no_knowledge": 0.65,
    "other_segmenter": 0.685,
    "anchor_free": 0.485,
    "open_loop": 0.35,
}
PAPER_ROBUSTNESS = {
    "microwave": {"clean": 0.78, "distractors": 0.75, "occlusion": 0.72},
    "cabinet_drawer": {"clean": 0.82, "distractors": 0.79, "occlusion": 0.74},
    "stack_cube": {"clean": 1.0, "distractors": 1.0, "occlusion": 0.85},
}
PAPER_LATENCY = {
    "init": "20.7 s",
    "tracking": "5 Hz",
    "replan": "< 50 ms",
    "control": "< 10 ms",
}
# Objects of the ablation and robustness suites (the paper's microwave and drawer, and a
# cabinet door), and their variants: the named scenario and what is laid over it.
ABLATION_OBJECTS = ("microwave", "cabinet", "cabinet_drawer")
ABLATION_VARIANTS = {
    "full": ("microwave", {}),
    "no_knowledge": ("microwave", {"reasoner": "rules-nok"}),
    # The product segments by geometry; the ablation's other segmenter is the label-image
    # oracle (a stand-in for a text-prompted model that knows the scene's part names).
    "other_segmenter": ("microwave", {"perception": {"segmenter": "label"}}),
    # Under the movable-base disturbance, where tracking and replanning matter:
    "full_disturbed": ("moved_base", {}),
    "anchor_free": ("moved_base", {"tracker": {"track_anchor": False}}),
    "open_loop": ("moved_base", {"replanner": {"enabled": False}}),
}
# The rigid suite's variants: ``full``, the scenario's own perception (its default segmenter),
# and ``label``, the label-image oracle of the segmentation, beside it.
RIGID_VARIANTS = {"full": {}, "label": {"perception": {"segmenter": "label"}}}
ROBUSTNESS_OBJECTS = ("microwave", "cabinet_drawer", "stack_cube")
ROBUSTNESS_VARIANTS = {
    "clean": ("microwave", {}),
    "distractors": ("microwave", {"distractors": 3}),
    # A real panel hides 30 % of the task part from the camera (scenes/occluder.py).
    "occlusion": ("microwave", {"occlusion": 0.3}),
}
ROBUSTNESS_MISSING: dict[str, str] = {}
DISTURBANCE_VARIANTS = {
    "replanning": ("moved_base", {}),
    "open_loop": ("moved_base", {"replanner": {"enabled": False}}),
}
# The oracle suite (evaluation only, bench/oracle.py): the articulated trials with the
# simulator's part poses and joint axis handed to the executor, reported beside the full
# system's (the articulated suite's own trials, run once for both suites).
ORACLE_VARIANTS = {"oracle": ("microwave", {"oracle": True})}
ORACLE_NOTE = (
    "oracle: the executor is handed the simulator's part poses and joint axis (evaluation "
    "only, bench/oracle.py), the rest of the pipeline unchanged; full: the pipeline's own "
    "perception. The gap is what perception and axis errors cost; what the oracle still "
    "fails is control and grasping"
)


PARTNET_NOTE = (
    f"opened: the episode succeeded and the joint moved at least {OPENED_THRESHOLD} (rad or "
    "m); reached: opened and within 5° / 5 cm of the target; each object's instruction is "
    "K's for its category (meta.json model_cat)"
)


class BenchError(RelaffordError):
    """A benchmark run that cannot start (an unknown suite, a results file in the way, no
    Ray, no PartNet-Mobility folder)."""


class UnknownCategoryError(BenchError):
    """A PartNet-Mobility folder whose category K has no relation for (or that names none):
    its trial is a recorded failure, not a crash."""


@dataclass(frozen=True)
class Trial:
    """One independent episode of a suite."""

    suite: str
    variant: str
    object: str
    seed: int
    scenario: str = "microwave"  # the named scenario
    overrides: str = "{}"  # JSON laid over it
    # A PartNet-Mobility trial's instruction, from K by the folder's category ("": none, the
    # category is not in K), and that category (meta.json ``model_cat``).
    instruction: str = ""
    category: str = ""

    def resolve(self):
        """The Scenario this trial runs (a rigid trial's object is its task). Raises
        UnknownCategoryError for a PartNet-Mobility folder without an instruction from K."""
        from relafford_drake.bench.axes import CATEGORY_INSTRUCTIONS
        from relafford_drake.scenes.scenario import load_scenario

        if self.object in RIGID_TASKS:  # the task's own scenario and instruction
            return load_scenario(self.object, None, self.overrides, seed=self.seed)
        if self.suite == PARTNET and not self.instruction:
            raise UnknownCategoryError(_unknown_category(self.object, self.category))
        return load_scenario(
            self.scenario,
            None,
            self.overrides,
            seed=self.seed,
            object=self.object,
            instruction=self.instruction or CATEGORY_INSTRUCTIONS.get(self.object, "open the door"),
        )

    def key(self, scenario_yaml: str | None = None) -> str:
        """The trial's identity: its suite and variant and the resolved scenario's YAML
        (``scenario_yaml`` when the caller has it already, else resolved here). A trial that
        does not resolve (a category K lacks, a scenario setting refused) is keyed by its
        own fields: it is recorded as a failure, once."""
        from relafford_drake.scenes.scenario import dump_scenario

        if scenario_yaml is None:
            try:
                scenario_yaml = dump_scenario(self.resolve())
            except RelaffordError:
                scenario_yaml = "unresolved: " + json.dumps(dataclasses.asdict(self))
        text = f"{self.suite}\n{self.variant}\n{scenario_yaml}"
        return hashlib.sha256(text.encode()).hexdigest()


def _unknown_category(folder: str, category: str) -> str:
    if not category:
        return (
            f"unknown_category: {folder} names no category (meta.json 'model_cat'), so K "
            "gives it no instruction"
        )
    return (
        f"unknown_category: {folder} is a {category!r}, a category the knowledge base K does "
        "not have, so K gives it no instruction"
    )


def _model_cat(folder: Path) -> str:
    """A PartNet-Mobility folder's category (meta.json ``model_cat``; "" when it has none)."""
    try:
        meta = json.loads((folder / "meta.json").read_text())
    except (OSError, ValueError):
        return ""
    category = meta.get("model_cat") if isinstance(meta, dict) else None
    return category.strip() if isinstance(category, str) else ""


def _urdf_folders(root: Path) -> list[Path]:
    """The folders holding a ``mobility.urdf`` under ``root``, sorted, through symbolic links
    as well (a subset of a dataset is often a folder of links to it), each real folder once."""
    found, seen = set(), set()
    for folder, subfolders, files in os.walk(root, followlinks=True):
        real = os.path.realpath(folder)
        if real in seen:  # a link back up, or a second link to the same folder
            subfolders[:] = []
            continue
        seen.add(real)
        if "mobility.urdf" in files:
            found.add(Path(folder))
    return sorted(found)


def partnet_objects(root, only: list[str] | None = None) -> list[tuple[Path, str, str]]:
    """Every PartNet-Mobility folder (one holding ``mobility.urdf``) under ``root``, sorted,
    as (folder, category, instruction): the category from its ``meta.json`` ``model_cat``,
    the instruction K's for that category (:attr:`Category.instruction`; "" when K lacks the
    category). ``only``: the folders of those names (ids) alone. Raises BenchError for a
    ``root`` that is no folder, one that holds no object, and an ``only`` name not found."""
    from relafford_drake.knowledge import load_knowledge_base

    root = Path(root).expanduser()
    if not root.is_dir():
        raise BenchError(f"--objects {str(root)!r} is not a folder")
    root = root.resolve()
    folders = _urdf_folders(root)
    if not folders:
        raise BenchError(
            f"--objects {str(root)!r} holds no PartNet-Mobility folder (one with mobility.urdf)"
        )
    if only:
        missing = sorted(set(only) - {f.name for f in folders})
        if missing:
            raise BenchError(f"--only: no PartNet-Mobility folder named {', '.join(missing)} "
                             f"under {root}")  # fmt: skip
        folders = [f for f in folders if f.name in only]
    kb = load_knowledge_base()
    out = []
    for folder in folders:
        category = _model_cat(folder)
        try:
            instruction = kb.category(category).instruction if category else ""
        except KeyError:
            instruction = ""
        out.append((folder, category, instruction))
    return out


def _overrides(over: dict, depth_noise: bool, segmenter: str | None = None) -> str:
    """A trial's overrides: the variant's, over the depth noise when the run has it and over
    the run's segmenter when it names one (a variant's own segmenter stays)."""
    base = {**(NOISY_DEPTH if depth_noise else EXACT_DEPTH)}
    if segmenter:
        base["perception"] = {"segmenter": segmenter}
    return json.dumps({**base, **over})


def _trials(suite, variants: dict, objects, seeds, depth_noise=True, segmenter=None):
    return [
        Trial(suite, v, o, s, scenario, _overrides(over, depth_noise, segmenter))
        for v, (scenario, over) in variants.items()
        for o in objects
        for s in seeds
    ]


def suite_trials(
    suite: str,
    trials: int,
    seed_base: int,
    depth_noise: bool = True,
    *,
    seeds: list[int] | None = None,
    objects: str | Path | None = None,
    only: list[str] | None = None,
    segmenter: str | None = None,
) -> list[Trial]:
    """The trials of ``suite``: ``trials`` seeds from ``seed_base`` (or the ``seeds`` listed)
    per object and variant, with the depth sensor's noise (``depth_noise``, the default) or
    exact depth, and the scenario's segmenter or ``segmenter``. The ``partnet`` suite runs
    every PartNet-Mobility folder under ``objects`` (the ``only`` names alone, if given) with
    K's instruction for its category (:func:`partnet_objects`)."""
    from relafford_drake.scenes.objects import categories

    seeds = list(range(seed_base, seed_base + trials)) if seeds is None else list(seeds)
    noise, seg = depth_noise, segmenter
    if suite == "articulated":
        return _trials(suite, {"full": ("microwave", {})}, categories(), seeds, noise, seg)
    if suite == "oracle":  # beside the articulated suite's own trials of the same seeds
        return [
            *_trials(suite, ORACLE_VARIANTS, categories(), seeds, noise, seg),
            *suite_trials("articulated", trials, seed_base, noise, seeds=seeds, segmenter=seg),
        ]
    if suite == "ablation":
        return _trials(suite, ABLATION_VARIANTS, ABLATION_OBJECTS, seeds, noise, seg)
    if suite == "robustness":
        return _trials(suite, ROBUSTNESS_VARIANTS, ROBUSTNESS_OBJECTS, seeds, noise, seg)
    if suite == "disturbance":
        return _trials(suite, DISTURBANCE_VARIANTS, ("microwave",), seeds, noise, seg)
    if suite == "rigid":
        return [
            Trial(suite, v, t, s, t, _overrides(over, noise, seg))
            for v, over in RIGID_VARIANTS.items()
            for t in RIGID_TASKS
            for s in seeds
        ]
    if suite == "latency":  # its own microwave episodes (and every other suite's rows)
        return _trials(suite, {"full": ("microwave", {})}, ("microwave",), seeds, noise, seg)
    if suite == PARTNET:
        if objects is None:
            raise BenchError("--suite partnet needs --objects DIR (PartNet-Mobility folders)")
        over = _overrides({}, noise, seg)
        return [
            Trial(suite, "full", str(folder), s, "microwave", over, instruction, category)
            for folder, category, instruction in partnet_objects(objects, only)
            for s in seeds
        ]
    if suite in NOT_AVAILABLE:
        return []
    raise BenchError(
        f"unknown suite {suite!r}; choose one of {', '.join((*SUITES, PARTNET, 'all'))}"
    )


def versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": sys.version.split()[0]}
    for name in ("relafford-drake", "drake"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def _simulate(scenario) -> dict:
    from relafford_drake.episode import run_episode

    return run_episode(scenario).to_dict()


def run_trial(trial: Trial, episode=_simulate) -> dict:
    """One trial → its results row (an error is a failed row, not an exception).
    ``episode(scenario) -> result dict`` runs the episode (tests stand in a fake)."""
    import logging

    from relafford_drake.scenes.scenario import dump_scenario

    logging.getLogger("drake").setLevel(logging.ERROR)
    scenario = None
    try:
        scenario = trial.resolve()
        result = episode(scenario)
    except UnknownCategoryError as e:  # a recorded failure of its own name
        result = {"success": False, "reached_target": False, "failure_reason": str(e)}
    except Exception as e:  # one trial's crash must not end the benchmark
        reason = str(e) if isinstance(e, RelaffordError) else f"{type(e).__name__}: {e}"
        result = {"success": False, "reached_target": False, "failure_reason": f"error: {reason}"}
        result["error_type"] = type(e).__name__
    text = None if scenario is None else dump_scenario(scenario)
    # The scenario resolved once: its YAML is both the row's record and the trial's key.
    perception = None if scenario is None else _perception_of(scenario)
    row = trial_row(trial, result, text, None if text is None else trial.key(text), perception)
    row["worker_max_rss_mb"] = _max_rss_mb()
    return row


def _max_rss_mb() -> float:
    """The worker process's peak resident memory so far (MiB)."""
    import resource

    return round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1)


def trial_row(
    trial: Trial,
    result: dict,
    scenario_yaml: str | None,
    key: str | None = None,
    perception: dict | None = None,
) -> dict:
    """The results row of ``trial``: who it is, what it ran, what came out, on what.
    ``key`` is ``trial.key()`` when the caller has it already; ``perception``
    (``episode.perception_of`` the scenario run) the result's own, else the trial's
    (:func:`trial_perception`)."""
    perception = perception or result.get("perception") or trial_perception(trial)
    return {
        "trial": dataclasses.asdict(trial),
        "trial_key": key or trial.key(),
        "suite": trial.suite,
        "variant": trial.variant,
        "object": trial.object,
        "seed": trial.seed,
        "category": trial.category or result.get("category"),
        "instruction": trial.instruction or result.get("instruction"),
        "perception": perception,
        "depth": depth_mode(trial, scenario_yaml),
        "scenario_yaml": scenario_yaml,
        "versions": versions(),
        "result": result,
    }


def _perception_of(scenario) -> dict:
    from relafford_drake.episode import perception_of

    return perception_of(scenario)


def trial_perception(trial: Trial) -> dict:
    """What ``trial``'s perception is (``episode.perception_of``), read from the scenario it
    resolves to. A trial that does not resolve (a category K lacks) has the perception of
    its named scenario under its overrides, which is what it would have run; one whose
    scenario does not load either has ``None`` for each field, never a default."""
    from relafford_drake.scenes.scenario import load_scenario

    try:
        return _perception_of(trial.resolve())
    except RelaffordError:
        pass
    try:
        name = trial.object if trial.object in RIGID_TASKS else trial.scenario
        return _perception_of(load_scenario(name, None, trial.overrides, seed=trial.seed))
    except RelaffordError:
        return {"segmenter": None, "depth_noise": None, "oracle": None, "oracles": []}


def perception_backend(trial: Trial, scenario_yaml: str | None) -> str | None:
    """For rows written before rows named their perception: what the executor's part poses
    and axis came from, ``oracle`` (the simulator's ground truth, bench/oracle.py) or the
    segmenter perception used (``label``, ``geometric``), read from the row's scenario
    (None: unknown)."""
    import yaml

    scenario = yaml.safe_load(scenario_yaml or "") or {}
    if scenario_yaml is None:  # the trial did not resolve: what it asked for
        scenario = json.loads(trial.overrides or "{}")
    if scenario.get("oracle"):
        return "oracle"
    return (scenario.get("perception") or {}).get("segmenter")


def depth_mode(trial: Trial, scenario_yaml: str | None) -> str:
    """``noisy`` when the trial's depth camera had the sensor model's noise and dropouts
    (``depth_noise.enabled``), else ``exact`` (the renderer's depth)."""
    import yaml

    scenario = yaml.safe_load(scenario_yaml or "") or {}
    if scenario_yaml is None:  # the trial did not resolve: what it asked for
        scenario = json.loads(trial.overrides or "{}")
    return "noisy" if (scenario.get("depth_noise") or {}).get("enabled") else "exact"


def _row_key(row: dict) -> str:
    return row["trial_key"]


class Progress:
    """A tqdm bar over the trials that run, with the running success rate."""

    def __init__(self, enabled: bool = True):
        self._enabled = enabled
        self._bar = None
        self._ok = self._n = 0

    def start(self, todo: list) -> None:
        from tqdm import tqdm

        self._bar = tqdm(total=len(todo), unit="trial", disable=not self._enabled, file=sys.stderr)

    def describe(self, row: dict):
        self._n += 1
        self._ok += bool(row["result"].get("success"))
        if self._bar is not None:
            self._bar.set_postfix_str(f"success {self._ok}/{self._n}")
            self._bar.update(1)
        return None

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def run_local(trials: list[Trial], path: Path, workers: int, runner, progress: Progress) -> None:
    from relafford_drake.bench.episodes import run_cases

    keys = {t: t.key() for t in trials}
    run_cases(
        trials,
        runner,
        path,
        _row_key,
        workers,
        progress.describe,
        case_key=keys.__getitem__,
        on_start=progress.start,
    )


def run_ray(trials: list[Trial], path: Path, workers: int, runner, progress: Progress) -> None:
    """The same as :func:`run_local` on Ray: each trial a task (one CPU), at most ``workers``
    in flight, each row appended here as its task finishes. ``ray.init()`` joins the cluster
    that ``RAY_ADDRESS`` names, else starts one on this machine."""
    try:
        import ray
    except ImportError as e:
        raise BenchError(
            "--executor ray needs Ray: pip install 'ray[default]>=2.40' (or use --executor local)"
        ) from e
    from relafford_drake.bench.episodes import append_row, read_done

    done = read_done(path, _row_key)
    todo = [t for t in trials if t.key() not in done]
    progress.start(todo)
    if not ray.is_initialized():
        ray.init(include_dashboard=False, logging_level="ERROR")
    remote = ray.remote(num_cpus=1)(runner)
    pending, queue = [], list(todo)
    while queue or pending:
        while queue and len(pending) < max(1, workers):
            pending.append(remote.remote(queue.pop(0)))
        finished, pending = ray.wait(pending, num_returns=1)
        for ref in finished:
            row = ray.get(ref)
            append_row(path, row)
            progress.describe(row)


def run_bench(
    suites: list[str],
    out: Path,
    trials: int = DEFAULT_TRIALS,
    seed_base: int = DEFAULT_SEED_BASE,
    workers: int = 2,
    executor: str = "local",
    resume: bool = False,
    runner=run_trial,
    progress: bool = True,
    depth_noise: bool = True,
    *,
    seeds: list[int] | None = None,
    objects: str | Path | None = None,
    only: list[str] | None = None,
    segmenter: str | None = None,
) -> dict:
    """Run ``suites`` into ``out`` (results.jsonl, summary.md, summary.json, plots); returns
    the summary. ``runner(trial) -> row`` runs one trial (a module-level function: it is sent
    to worker processes). ``depth_noise``: the trials' depth camera has the sensor model's
    noise (the default), else exact depth; the tables hold that mode's rows. ``seeds``
    replaces ``trials`` seeds from ``seed_base``; ``objects``, ``only``: the partnet suite's
    folder and ids (:func:`suite_trials`); ``segmenter``: every trial's, over the scenario's."""
    from relafford_drake.bench.episodes import read_rows

    out = Path(out)
    path = out / "results.jsonl"
    if path.exists() and path.stat().st_size > 0 and not resume:
        raise BenchError(f"{path} already holds results: add --resume, or choose another --out")
    if executor not in ("local", "ray"):
        raise BenchError(f"unknown executor {executor!r}; use 'local' or 'ray'")
    if seeds is not None and not seeds:
        raise BenchError("--seeds lists no seed")
    options = dict(seeds=seeds, objects=objects, only=only, segmenter=segmenter)
    # A trial two suites share (the oracle suite's full-system column is the articulated
    # suite's trials) runs once.
    todo = list(
        dict.fromkeys(
            t for s in suites for t in suite_trials(s, trials, seed_base, depth_noise, **options)
        )
    )
    out.mkdir(parents=True, exist_ok=True)
    path.touch()
    bar = Progress(progress)
    try:
        (run_local if executor == "local" else run_ray)(todo, path, workers, runner, bar)
    finally:
        bar.close()
    rows = [r for r in read_rows(path) if "trial_key" in r]
    summary = summarize(
        rows, suites, trials, seed_base, "noisy" if depth_noise else "exact", seeds=seeds
    )
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    (out / "summary.md").write_text(summary_markdown(summary))
    summary["plots"] = plot(rows, summary, out)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary


# --- summary ------------------------------------------------------------------------------


def _rate(rows, field="success") -> float | None:
    return sum(bool(r["result"].get(field)) for r in rows) / len(rows) if rows else None


def _backend(row: dict) -> str:
    """What a row's part poses and axis came from: ``oracle`` (the ground-truth poses mode)
    or its segmenter's name (``unknown`` when not known). Rows written before ``perception``
    was a mapping have the name itself, older ones none (read from the scenario)."""
    p = row.get("perception")
    if isinstance(p, dict):
        if "ground-truth poses and axis" in (p.get("oracles") or []):
            return "oracle"
        return p.get("segmenter") or "unknown"
    if p is None:
        p = perception_backend(Trial(**row["trial"]), row.get("scenario_yaml"))
    return p or "unknown"


def perception_label(row: dict) -> str:
    """The perception of a row as a table names it, oracles said as such: "geometric,
    noisy depth", "label image (oracle), exact depth", "ground-truth poses and axis
    (oracle), noisy depth"."""
    p = row.get("perception")
    noise = p.get("depth_noise") if isinstance(p, dict) else None
    if noise is None:
        noise = {"noisy": True, "exact": False}.get(_depth(row))
    depth = {True: "noisy depth", False: "exact depth"}.get(noise, "depth unknown")
    return f"{_segmenter(row)}, {depth}"


def is_oracle(row: dict) -> bool | None:
    """Whether any oracle stood in for perception in a row (None: not known)."""
    p = row.get("perception")
    if isinstance(p, dict) and p.get("oracle") is not None:
        return bool(p["oracle"])
    name = _backend(row)
    return None if name == "unknown" else name in ("oracle", "label")


def _depth(row: dict) -> str:
    """A row's ``depth`` (rows written before it: read from its scenario)."""
    if "depth" in row:
        return row["depth"]
    return depth_mode(Trial(**row["trial"]), row.get("scenario_yaml"))


def _segmenter(row: dict) -> str:
    """The perception backend a row's scenario used, as tables name it: the label image is
    an oracle of the segmentation only, the oracle suite's of the poses and axis."""
    name = _backend(row)
    if name == "oracle":
        return "ground-truth poses and axis (oracle)"
    return "label image (oracle)" if name == "label" else name


def _group(rows, *fields) -> dict:
    out: dict = {}
    for r in rows:
        out.setdefault(tuple(r[f] for f in fields), []).append(r)
    return out


def _cell(rows) -> dict:
    return {
        "trials": len(rows),
        "success": _rate(rows),
        "reached": _rate(rows, "reached_target"),
        "axis_error_deg": median(r["result"].get("axis_error_deg") for r in rows),
        "axis_distance_cm": median(r["result"].get("axis_distance_cm") for r in rows),
        "segmenter": sorted({_segmenter(r) for r in rows}),
        "depth": sorted({_depth(r) for r in rows}),
        "seeds": sorted({r["seed"] for r in rows}),
        "failures": sorted(
            f"{r['object']} seed {r['seed']}: {r['result'].get('failure_reason')}"
            for r in rows
            if not r["result"].get("success")
        ),
    }


def _latency(rows) -> dict:
    """Per stage: the median over trials of each trial's mean (ms), and the largest p95."""
    stages: dict[str, dict] = {}
    for name in ("init", "first_motion", "topology", "perception", "tracking", "replan", "control"):
        means = [((r["result"].get("latency_ms") or {}).get(name)) for r in rows]
        p95 = [
            ((r["result"].get("latency_ms") or {}).get("detail") or {}).get(name, {}).get("p95")
            for r in rows
        ]
        m = median(means)
        stages[name] = {
            "median_ms": m,
            "max_p95_ms": max([v for v in p95 if v is not None], default=None),
        }
    rtf = [
        r["result"]["sim_time_s"] / r["result"]["wall_time_s"]
        for r in rows
        if r["result"].get("sim_time_s") and r["result"].get("wall_time_s")
    ]
    tracking = stages["tracking"]["median_ms"]
    wall = median(r["result"].get("wall_time_s") for r in rows)
    rss = [r.get("worker_max_rss_mb") for r in rows if r.get("worker_max_rss_mb") is not None]
    return {
        "stages": stages,
        "tracker_hz": None if not tracking else 1000.0 / tracking,
        "real_time_factor": median(rtf),
        "wall_time_s": wall,
        # Trials an hour per worker at the median wall time (the run's workers share the
        # machine, so its wall times already include their contention).
        "trials_per_hour_per_worker": None if not wall else 3600.0 / wall,
        "worker_max_rss_mb": max(rss, default=None),
        "trials": len(rows),
    }


def summarize(
    rows: list[dict],
    suites: list[str],
    trials: int,
    seed_base: int,
    depth: str | None = None,
    seeds: list[int] | None = None,
) -> dict:
    """The tables of ``suites`` from the results ``rows`` (a suite's own rows only; with
    ``depth``, ``noisy`` or ``exact``, only the rows of that depth mode). ``seeds``: the
    run's seeds when it listed them (instead of ``trials`` from ``seed_base``)."""
    other = [] if depth is None else [r for r in rows if _depth(r) != depth]
    rows = rows if depth is None else [r for r in rows if _depth(r) == depth]
    by_suite = _group(rows, "suite")
    out = {
        "trials_per_cell": trials if seeds is None else len(seeds),
        "seed_base": seed_base if seeds is None else None,
        "seeds": list(seeds) if seeds is not None else list(range(seed_base, seed_base + trials)),
        "development_seeds": DEVELOPMENT_SEEDS,
        "versions": versions(),
        "depth": depth,
        "other_depth_rows": len(other),
        "suites": {},
    }
    for suite in suites:
        mine = by_suite.get((suite,), [])
        if suite in NOT_AVAILABLE:
            out["suites"][suite] = {"available": False, "why": NOT_AVAILABLE[suite]}
            continue
        modes = sorted({_depth(r) for r in mine}) or ([depth] if depth else [])
        table: dict = {"available": True, "trials": len(mine), "depth": modes}
        if suite == "articulated":
            cells = {o: _cell(rs) for (o,), rs in sorted(_group(mine, "object").items())}
            table["categories"] = cells
            rates = [c["success"] for c in cells.values()]
            reach = [c["reached"] for c in cells.values()]
            table["average_success"] = statistics.mean(rates) if rates else None
            table["average_reached"] = statistics.mean(reach) if reach else None
            table["paper"] = PAPER_ARTICULATED
            table["note"] = "their suite is SAPIEN PartNet-Mobility, ours is Drake procedural"
        elif suite in ("ablation", "robustness", "disturbance"):
            cells = {
                f"{v} / {o}": _cell(rs)
                for (v, o), rs in sorted(_group(mine, "variant", "object").items())
            }
            variants = {v: _cell(rs) for (v,), rs in sorted(_group(mine, "variant").items())}
            table["cells"], table["variants"] = cells, variants
            if suite == "ablation":
                table["paper"] = PAPER_ABLATION
            if suite == "robustness":
                table["paper"] = PAPER_ROBUSTNESS
                table["not_available"] = ROBUSTNESS_MISSING
            if suite == "disturbance":
                table["by_displacement"] = _by_displacement(mine)
        if suite == "rigid":
            table["tasks"] = {
                o: _rigid_cell(rs)
                for (o,), rs in sorted(_group(_variant(mine, "full"), "object").items())
            }
            table["label_oracle"] = {
                o: _rigid_cell(rs)
                for (o,), rs in sorted(_group(_variant(mine, "label"), "object").items())
            }
            table["paper"] = PAPER_RIGID
            table["note"] = (
                "their tasks are ManiSkill3's in SAPIEN, ours the same definitions in Drake; "
                "(oracle): the label image segments the cubes and the goal, beside the "
                "scenario's own segmenter"
            )
        if suite == "oracle":
            table.update(_oracle_table(rows))
        if suite == PARTNET:
            table.update(_partnet_table(mine))
        if suite == "latency":
            # Every suite's trials of this run but the oracle's (which runs no tracker).
            table["ours"] = _latency([r for r in rows if _backend(r) != "oracle"])
            table["paper"] = PAPER_LATENCY
        out["suites"][suite] = table
    return out


def _oracle_table(rows: list[dict]) -> dict:
    """Per category, the oracle's cell beside the full system's (the articulated suite's
    rows of the same results file), and both averages over the categories that have rows."""
    full = _group([r for r in rows if r["suite"] == "articulated"], "object")
    oracle = _group([r for r in rows if r["suite"] == "oracle"], "object")
    categories = sorted({o for (o,) in (*full, *oracle)})
    cells = {
        o: {"full": _cell(full.get((o,), [])), "oracle": _cell(oracle.get((o,), []))}
        for o in categories
    }

    def average(system, field):
        rates = [c[system][field] for c in cells.values() if c[system]["trials"]]
        return statistics.mean(rates) if rates else None

    return {
        "categories": cells,
        "average": {
            system: {"success": average(system, "success"), "reached": average(system, "reached")}
            for system in ("full", "oracle")
        },
        "note": ORACLE_NOTE,
    }


def opened(row: dict) -> bool:
    """A PartNet row's object opened: the episode succeeded and the joint moved at least
    OPENED_THRESHOLD (rad or m; ground truth, judged by the bench only)."""
    r = row["result"]
    return r.get("success") is True and abs(float(r.get("joint_delta") or 0.0)) >= OPENED_THRESHOLD


def on_twin(row: dict) -> bool:
    """Whether a row was judged on a twin of the task part (``EpisodeResult.judged_joint``:
    a double oven's other door), not on the task joint."""
    r = row["result"]
    judged, task = r.get("judged_joint"), r.get("task_joint")
    return bool(judged and task and judged != task)


def failure_kind(row: dict) -> str:
    """A failed row's reason as counted: its name before the first colon
    ("perception_failed", "grasp_lost", "unknown_category"), "error (Type)" for a crash."""
    r = row["result"]
    reason = r.get("failure_reason")
    if not reason:
        return f"joint moved < {OPENED_THRESHOLD}"
    kind = reason.split(":", 1)[0].strip()
    if kind == "error":
        return f"error ({r.get('error_type') or 'unknown'})"
    return kind


def _partnet_cell(rows) -> dict:
    delta = [r["result"].get("joint_delta") for r in rows]
    return {
        "category": next((r.get("category") for r in rows if r.get("category")), ""),
        "instruction": next((r.get("instruction") for r in rows if r.get("instruction")), ""),
        "trials": len(rows),
        "opened": sum(opened(r) for r in rows),
        "reached": sum(opened(r) and bool(r["result"].get("reached_target")) for r in rows),
        "median_joint_delta": median(delta),
        "axis_error_deg": median(r["result"].get("axis_error_deg") for r in rows),
        "axis_distance_cm": median(r["result"].get("axis_distance_cm") for r in rows),
        "seeds": sorted({r["seed"] for r in rows}),
        "failures": [
            {"seed": r["seed"], "reason": r["result"].get("failure_reason") or failure_kind(r)}
            for r in sorted(rows, key=lambda r: r["seed"])
            if not opened(r)
        ],
    }


def _partnet_table(rows: list[dict]) -> dict:
    """The partnet suite's table, one per perception (an oracle's never mixed with the
    product's, the product's first): per object (folder name) over its seeds and overall,
    how many opened, how many of those reached the target, every failure reason counted."""
    groups = _group([{**r, "_perception": perception_label(r)} for r in rows], "_perception")
    order = sorted(groups, key=lambda k: (bool(is_oracle(groups[k][0])), k))
    out = {}
    for (label,) in order:
        rs = groups[(label,)]
        objects = {
            Path(o).name: _partnet_cell(cell) for (o,), cell in sorted(_group(rs, "object").items())
        }
        n = len(rs)
        n_open = sum(opened(r) for r in rs)
        n_reach = sum(opened(r) and bool(r["result"].get("reached_target")) for r in rs)
        kinds: dict[str, int] = {}
        for r in rs:
            if not opened(r):
                kinds[failure_kind(r)] = kinds.get(failure_kind(r), 0) + 1
        out[label] = {
            "oracle": is_oracle(rs[0]),
            "perception": rs[0].get("perception"),
            "objects": objects,
            "overall": {
                "objects": len(objects),
                "trials": n,
                "opened": n_open,
                "reached": n_reach,
                "opened_a_twin": sum(opened(r) and on_twin(r) for r in rs),
                "opened_rate": n_open / n if n else None,
                "reached_rate": n_reach / n if n else None,
                "failure_reasons": dict(sorted(kinds.items(), key=lambda kv: (-kv[1], kv[0]))),
            },
        }
    return {"perceptions": out, "note": PARTNET_NOTE}


def _variant(rows, variant: str) -> list[dict]:
    return [r for r in rows if r["variant"] == variant]


def _rigid_cell(rows) -> dict:
    """A rigid task's figures: success, median final error and wall time, every failure,
    and the segmenter and depth mode they were measured with."""
    errors = [(r["result"].get("task_metrics") or {}).get("final_error_m") for r in rows]
    return {
        "trials": len(rows),
        "segmenter": sorted({_segmenter(r) for r in rows}),
        "depth": sorted({_depth(r) for r in rows}),
        "success": _rate(rows),
        "median_final_error_m": median(errors),
        "median_wall_time_s": median(r["result"].get("wall_time_s") for r in rows),
        "failures": [
            {"seed": r["seed"], "reason": r["result"].get("failure_reason")}
            for r in rows
            if not r["result"].get("success")
        ],
    }


DISPLACEMENT_BINS = (0.0, 0.05, 0.10, 0.15, 1.0)  # m


def _by_displacement(rows) -> dict:
    """Success per variant against how far the object was pushed (ground truth, m)."""
    out = {}
    for (v,), rs in sorted(_group(rows, "variant").items()):
        cells = []
        for lo, hi in zip(DISPLACEMENT_BINS[:-1], DISPLACEMENT_BINS[1:], strict=True):
            inside = [r for r in rs if lo <= (r["result"].get("object_displacement_m") or 0.0) < hi]
            cells.append(
                {"from_m": lo, "to_m": hi, "trials": len(inside), "success": _rate(inside)}
            )
        out[v] = cells
    return out


def _pct(v) -> str:
    return "–" if v is None else f"{100 * v:.0f} %"


def _num(v, unit="", digits=2) -> str:
    return "–" if v is None else f"{v:.{digits}f}{unit}"


def summary_markdown(summary: dict) -> str:
    if summary.get("seed_base") is None and summary.get("seeds"):
        seeds = f"Seeds {', '.join(map(str, summary['seeds']))}"
    else:
        seeds = f"Seeds {summary['seed_base']}…"
    lines = [
        "# relafford bench",
        "",
        f"{seeds} ({summary['trials_per_cell']} per cell). Seeds used "
        f"while developing the methods: {summary['development_seeds']}. "
        f"Versions: {summary['versions']}.",
        "",
    ]
    if summary.get("depth"):
        lines += [
            f"Depth: {summary['depth']} ("
            + (
                "the depth sensor model's seeded noise and dropouts, scenes/depth_sensor.py; "
                "--clean-depth for exact depth"
                if summary["depth"] == "noisy"
                else "the renderer's exact depth, --clean-depth"
            )
            + ")."
            + (
                f" {summary['other_depth_rows']} rows of the other depth mode in the results "
                "file are left out of these tables."
                if summary.get("other_depth_rows")
                else ""
            ),
            "",
        ]
    for suite, t in summary["suites"].items():
        depth = ", ".join(t.get("depth") or []) or "–"
        lines.append(f"## {suite} (depth: {depth})" if t["available"] else f"## {suite}")
        lines.append("")
        if not t["available"]:
            lines += [f"Not available: {t['why']}.", ""]
            continue
        if suite == "articulated":
            lines += [
                "| category | trials | success | reached | axis error | segmentation |",
                "|---|---|---|---|---|---|",
            ]
            for c, cell in t["categories"].items():
                lines.append(
                    f"| {c} | {cell['trials']} | {_pct(cell['success'])} | "
                    f"{_pct(cell['reached'])} | {_num(cell['axis_error_deg'], '°')} / "
                    f"{_num(cell['axis_distance_cm'], ' cm')} | {', '.join(cell['segmenter'])} |"
                )
            lines.append(
                f"| **average** | | **{_pct(t['average_success'])}** | "
                f"**{_pct(t['average_reached'])}** | | |"
            )
            paper = ", ".join(f"{k} {v:.2f}" for k, v in t["paper"].items())
            lines += ["", f"The paper's averages ({t['note']}): {paper}.", ""]
        elif suite in ("ablation", "robustness", "disturbance"):
            lines += [
                "| variant / object | trials | success | reached | segmentation |",
                "|---|---|---|---|---|",
            ]
            for name, cell in t["cells"].items():
                lines.append(
                    f"| {name} | {cell['trials']} | {_pct(cell['success'])} | "
                    f"{_pct(cell['reached'])} | {', '.join(cell['segmenter'])} |"
                )
            for name, cell in t["variants"].items():
                paper = t.get("paper", {}).get(name) if suite == "ablation" else None
                ref = "" if paper is None else f" (paper {_pct(paper)})"
                lines.append(
                    f"| **{name}** | {cell['trials']} | **{_pct(cell['success'])}**{ref} | "
                    f"{_pct(cell['reached'])} | |"
                )
            for name, why in t.get("not_available", {}).items():
                lines.append(f"| {name} | – | not available: {why} | | |")
            if suite == "robustness":
                paper = "; ".join(
                    f"{o} " + " / ".join(f"{k} {_pct(v)}" for k, v in cells.items())
                    for o, cells in t["paper"].items()
                )
                lines += ["", f"The paper: {paper}."]
            lines.append("")
        if suite == "rigid":
            methods = list(t["paper"])
            lines += [
                "| task | trials | success | median final error | median wall time | "
                "segmenter | " + " | ".join(f"{m} (paper)" for m in methods) + " |",
                "|---|---|---|---|---|---|" + "---|" * len(methods),
            ]
            cells = [(t["tasks"], ""), (t.get("label_oracle", {}), " (oracle)")]
            for task in RIGID_TASKS:
                for table, suffix in cells:
                    cell = table.get(task)
                    if cell is None:
                        continue
                    paper = " | ".join(_pct(t["paper"][m][task]) for m in methods)
                    error = cell["median_final_error_m"]
                    lines.append(
                        f"| {task}{suffix} | {cell['trials']} | {_pct(cell['success'])} | "
                        f"{_num(None if error is None else 1000 * error, ' mm', 1)} | "
                        f"{_num(cell['median_wall_time_s'], ' s', 1)} | "
                        f"{', '.join(cell['segmenter'])} | {paper} |"
                    )
            lines += ["", f"{t['note']}.", ""]
            for table, suffix in cells:
                for task, cell in table.items():
                    for f in cell["failures"]:
                        lines.append(f"- {task}{suffix} seed {f['seed']}: {f['reason']}")
            lines.append("")
        if suite == "oracle":
            lines += [
                "| category | full: trials | success | reached | axis error "
                "| oracle: trials | success | reached | axis error |",
                "|---|---|---|---|---|---|---|---|---|",
            ]
            for c, both in t["categories"].items():
                row = [c]
                for system in ("full", "oracle"):
                    cell = both[system]
                    row += [
                        str(cell["trials"]),
                        _pct(cell["success"]),
                        _pct(cell["reached"]),
                        f"{_num(cell['axis_error_deg'], '°')} / "
                        f"{_num(cell['axis_distance_cm'], ' cm')}",
                    ]
                lines.append("| " + " | ".join(row) + " |")
            avg = t["average"]
            lines.append(
                f"| **average** | | **{_pct(avg['full']['success'])}** | "
                f"**{_pct(avg['full']['reached'])}** | | | **{_pct(avg['oracle']['success'])}** "
                f"| **{_pct(avg['oracle']['reached'])}** | |"
            )
            segmenters = sorted(
                {s for both in t["categories"].values() for s in both["full"]["segmenter"]}
            )
            lines += [
                "",
                f"{t['note']}. The full system's segmentation: {', '.join(segmenters) or '–'}.",
                "",
            ]
            failures = [f for both in t["categories"].values() for f in both["oracle"]["failures"]]
            if failures:
                lines += ["Oracle failures (segmentation, grasp, control):", ""]
                lines += [f"- {f}" for f in failures]
                lines.append("")
        if suite == PARTNET:
            lines += _partnet_markdown(t)
        if suite == "latency":
            ours = t["ours"]
            lines += ["| stage | ours (median of means / max p95) | paper |", "|---|---|---|"]
            for name, v in ours["stages"].items():
                lines.append(
                    f"| {name} | {_num(v['median_ms'], ' ms')} / {_num(v['max_p95_ms'], ' ms')} "
                    f"| {t['paper'].get(name, '–')} |"
                )
            lines += [
                f"| tracker rate | {_num(ours['tracker_hz'], ' Hz', 1)} | 5 Hz |",
                f"| real-time factor | {_num(ours['real_time_factor'])} | – |",
                "",
                f"Over {ours['trials']} trials of this run; median wall time per trial "
                f"{_num(ours['wall_time_s'], ' s', 1)} "
                f"({_num(ours['trials_per_hour_per_worker'], '', 0)} trials an hour per worker); "
                f"a worker's peak memory {_num(ours['worker_max_rss_mb'], ' MiB', 0)}.",
                "",
            ]
    return "\n".join(lines) + "\n"


def _partnet_markdown(t: dict) -> list[str]:
    lines = []
    for label, group in t["perceptions"].items():
        if group["oracle"] is None:
            says = "oracle or not unknown"
        else:
            says = "ORACLE: not the product's figure" if group["oracle"] else "no oracle"
        lines += [
            f"### perception: {label} ({says})",
            "",
            "| object | category | instruction | trials | opened | reached | joint moved "
            "(median) | axis error |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for name, c in group["objects"].items():
            lines.append(
                f"| {name} | {c['category'] or '–'} | {c['instruction'] or '–'} | "
                f"{c['trials']} | {c['opened']}/{c['trials']} | {c['reached']}/{c['trials']} | "
                f"{_num(c['median_joint_delta'], '', 3)} | {_num(c['axis_error_deg'], '°')} / "
                f"{_num(c['axis_distance_cm'], ' cm')} |"
            )
        o = group["overall"]
        lines += [
            f"| **overall** | {o['objects']} object{'' if o['objects'] == 1 else 's'} | | "
            f"{o['trials']} | "
            f"**{o['opened']}/{o['trials']} ({_pct(o['opened_rate'])})** | "
            f"**{o['reached']}/{o['trials']} ({_pct(o['reached_rate'])})** | | |",
            "",
        ]
        if o.get("opened_a_twin"):
            lines += [
                f"Of those opened, {o['opened_a_twin']} opened a twin of the task part (the same "
                "label and joint type: a double oven's other door), which the instruction names "
                "as well.",
                "",
            ]
        if o["failure_reasons"]:
            counted = ", ".join(f"{k} {n}" for k, n in o["failure_reasons"].items())
            lines += [f"Not opened ({label}): {counted}.", ""]
            for name, c in group["objects"].items():
                lines += [f"- {name} seed {f['seed']}: {f['reason']}" for f in c["failures"]]
            lines.append("")
    lines += [f"{t['note']}.", ""]
    return lines


def plot(rows: list[dict], summary: dict, out: Path) -> list[str]:
    """PNG plots of what the run holds; returns their file names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    art = summary["suites"].get("articulated")
    if art and art.get("available") and art["categories"]:
        names = list(art["categories"])
        fig, ax = plt.subplots(figsize=(10, 4))
        x = range(len(names))
        ax.bar([i - 0.2 for i in x], [art["categories"][n]["success"] for n in names], 0.4,
               label="success")  # fmt: skip
        ax.bar([i + 0.2 for i in x], [art["categories"][n]["reached"] for n in names], 0.4,
               label="reached target")  # fmt: skip
        for k, (method, v) in enumerate(art["paper"].items()):
            ax.axhline(v, ls="--", lw=0.8, color=f"C{k + 2}", label=f"{method} (paper) {v:.2f}")
        ax.set_xticks(list(x), names, rotation=40, ha="right")
        ax.set_ylim(0, 1.05)
        ax.set_ylabel("rate")
        ax.set_title("articulated: ours on Drake procedural, the paper's on SAPIEN PartNet")
        ax.legend(fontsize=7, ncol=2)
        fig.tight_layout()
        fig.savefig(out / "articulated_success.png", dpi=110)
        plt.close(fig)
        written.append("articulated_success.png")
    stages = ("perception", "tracking", "replan", "control")
    data = [
        [
            (r["result"].get("latency_ms") or {}).get(s)
            for r in rows
            if (r["result"].get("latency_ms") or {}).get(s) is not None
        ]
        for s in stages
    ]
    if any(data):
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.boxplot([d or [0.0] for d in data])
        ax.set_xticks(range(1, len(stages) + 1), stages)
        ax.set_yscale("log")
        ax.set_ylabel("per-trial mean latency (ms)")
        ax.set_title("latency, every trial of the run")
        fig.tight_layout()
        fig.savefig(out / "latency.png", dpi=110)
        plt.close(fig)
        written.append("latency.png")
    dist = summary["suites"].get("disturbance")
    if dist and dist.get("available") and dist.get("by_displacement"):
        fig, ax = plt.subplots(figsize=(6, 4))
        for variant, cells in dist["by_displacement"].items():
            xs = [(c["from_m"] + min(c["to_m"], 0.2)) / 2 for c in cells if c["trials"]]
            ys = [c["success"] for c in cells if c["trials"]]
            ax.plot(xs, ys, "o-", label=variant)
        ax.set_xlabel("object displacement (m, ground truth)")
        ax.set_ylabel("success")
        ax.set_ylim(-0.05, 1.05)
        ax.legend()
        ax.set_title("disturbance: success against push size")
        fig.tight_layout()
        fig.savefig(out / "disturbance.png", dpi=110)
        plt.close(fig)
        written.append("disturbance.png")
    return written


def command(args) -> int:
    """``relafford bench``."""
    from relafford_drake.bench.episodes import parse_seeds

    if args.suite == "all":  # the procedural suites, and the real objects when given
        suites = [*SUITES, *([PARTNET] if args.objects else [])]
    else:
        suites = [args.suite]
    if (args.objects or args.only) and PARTNET not in suites:
        raise BenchError("--objects and --only are the partnet suite's (--suite partnet)")
    only = [o.strip() for o in args.only.split(",") if o.strip()] if args.only else None
    summary = run_bench(
        suites,
        Path(args.out),
        trials=args.trials,
        seed_base=args.seed_base,
        workers=args.workers,
        executor=args.executor,
        resume=args.resume,
        depth_noise=not args.clean_depth,
        seeds=None if args.seeds is None else parse_seeds(args.seeds),
        objects=args.objects,
        only=only,
        segmenter=args.segmenter,
    )
    if args.json:
        print(json.dumps(summary))
    else:
        print((Path(args.out) / "summary.md").read_text())
    return 0


def _positive_int(text: str) -> int:
    """argparse type of --trials and --workers: a count of at least one."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{n} is not at least 1")
    return n


def add_parser(sub) -> None:
    p = sub.add_parser("bench", help="the benchmark suites (resumable, parallel, with tables)")
    from relafford_drake.config import SEGMENTERS

    p.add_argument("--suite", default="articulated", choices=[*SUITES, PARTNET, "all"])
    p.add_argument("--trials", type=_positive_int, default=DEFAULT_TRIALS, help="seeds per cell")
    p.add_argument("--seed-base", type=int, default=DEFAULT_SEED_BASE)
    p.add_argument(
        "--seeds",
        default=None,
        metavar="LIST",
        help="the seeds, e.g. 0-2 or 0,5 (instead of --trials from --seed-base)",
    )
    p.add_argument(
        "--objects",
        default=None,
        metavar="DIR",
        help="partnet: every PartNet-Mobility folder (with mobility.urdf) under DIR",
    )
    p.add_argument(
        "--only", default=None, metavar="ID,ID", help="partnet: those folders of DIR alone"
    )
    p.add_argument(
        "--segmenter",
        default=None,
        choices=SEGMENTERS,
        help="every trial's segmenter (default: the scenario's; 'label' is an oracle)",
    )
    p.add_argument("--workers", type=_positive_int, default=2)
    p.add_argument("--executor", default="local", choices=["local", "ray"])
    p.add_argument("--out", default="results/bench")
    p.add_argument("--resume", action="store_true", help="skip the trials already recorded")
    p.add_argument(
        "--clean-depth",
        action="store_true",
        help="exact rendered depth (default: the depth sensor's seeded noise and dropouts)",
    )
    p.add_argument("--json", action="store_true", help="print summary.json instead")
