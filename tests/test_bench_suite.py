"""``relafford bench`` (bench/suite.py): trials, resumable results, summary and plots.

The harness is tested with stand-in runners (tests/bench_fakes.py) that run no episode; one
test runs a real trial through the command line."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from bench_fakes import fake_runner

from relafford_drake.bench import suite as bench_suite
from relafford_drake.bench.suite import (
    NOISY_DEPTH,
    NOT_AVAILABLE,
    SUITES,
    BenchError,
    Trial,
    run_bench,
    suite_trials,
)
from relafford_drake.cli import build_parser, main
from relafford_drake.scenes.objects import categories


def _rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_each_suite_lists_its_trials_with_distinct_stable_keys():
    articulated = suite_trials("articulated", 2, 500)
    assert len(articulated) == 2 * len(categories())
    keys = [t.key() for t in articulated]
    assert len(set(keys)) == len(keys)
    noisy = json.dumps(NOISY_DEPTH)
    assert Trial("articulated", "full", "microwave", 500, "microwave", noisy).key() in keys
    # The key is the resolved scenario's: another variant or override is another trial.
    a = Trial("ablation", "full", "microwave", 500)
    b = Trial("ablation", "open_loop", "microwave", 500, "moved_base",
              '{"replanner": {"enabled": false}}')  # fmt: skip
    assert a.key() != b.key()
    ablation = {t.variant for t in suite_trials("ablation", 1, 500)}
    assert {"full", "no_knowledge", "other_segmenter", "anchor_free", "open_loop"} <= ablation
    for suite in NOT_AVAILABLE:
        assert suite_trials(suite, 3, 500) == []
    with pytest.raises(BenchError, match="unknown suite"):
        suite_trials("everything", 1, 0)


def test_a_run_writes_results_tables_and_plots_and_resumes_without_repeating(tmp_path):
    out = tmp_path / "bench"
    summary = run_bench(
        list(SUITES), out, trials=2, seed_base=40, workers=2, runner=fake_runner, progress=False
    )
    rows = _rows(out / "results.jsonl")
    # The oracle suite's full-system column is the articulated suite's trials, run once.
    expected = len({t.key() for s in SUITES for t in suite_trials(s, 2, 40)})
    assert expected < sum(len(suite_trials(s, 2, 40)) for s in SUITES)
    assert len(rows) == expected and len({r["trial_key"] for r in rows}) == expected
    row = rows[0]
    for field in ("suite", "variant", "seed", "scenario_yaml", "result", "versions"):
        assert field in row
    assert row["versions"]["drake"]
    assert json.loads((out / "summary.json").read_text())["suites"].keys() == set(SUITES)
    md = (out / "summary.md").read_text()
    assert "Not available" not in md and "label image (oracle)" in md
    rigid = summary["suites"]["rigid"]["tasks"]
    assert set(rigid) == {"pick_cube", "stack_cube", "push_cube"}
    assert rigid["stack_cube"]["success"] == 0.5
    assert rigid["stack_cube"]["failures"] == [{"seed": 41, "reason": "grasp_lost: made up"}]
    assert "| stack_cube | 2 | 50 % |" in md and "stack_cube seed 41: grasp_lost" in md
    art = summary["suites"]["articulated"]
    assert art["categories"]["microwave"]["success"] == 0.5  # seeds 40 (ok) and 41 (failed)
    assert art["average_success"] == pytest.approx(0.5)
    assert summary["suites"]["latency"]["ours"]["tracker_hz"] == pytest.approx(50.0)
    oracle = summary["suites"]["oracle"]
    assert oracle["available"] and oracle["trials"] == 2 * len(categories())
    assert oracle["categories"]["microwave"]["oracle"]["success"] == 1.0
    assert oracle["categories"]["microwave"]["full"]["success"] == 0.5  # the articulated rows
    assert "| microwave | 2 | 50 % |" in md and "ground-truth poses and axis (oracle)" not in md
    for name in ("articulated_success.png", "latency.png", "disturbance.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # A second run without --resume refuses to touch the results; with it, runs nothing.
    with pytest.raises(BenchError, match="--resume"):
        run_bench(["articulated"], out, trials=2, seed_base=40, runner=fake_runner)
    run_bench(list(SUITES), out, trials=2, seed_base=40, resume=True, runner=fake_runner,
              progress=False)  # fmt: skip
    assert len(_rows(out / "results.jsonl")) == expected


def test_a_killed_run_resumes_and_loses_or_repeats_no_trial(tmp_path):
    out = tmp_path / "bench"
    tests = Path(__file__).parent
    code = (
        f"import sys; sys.path.insert(0, {str(tests)!r})\n"
        "from bench_fakes import slow_fake_runner\n"
        "from relafford_drake.bench.suite import run_bench\n"
        f"run_bench(['articulated'], {str(out)!r}, trials=2, seed_base=7, workers=1,"
        " runner=slow_fake_runner, progress=False)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], start_new_session=True)
    results = out / "results.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline:
        if results.exists() and len(results.read_text().splitlines()) >= 3:
            break
        time.sleep(0.1)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = _rows(results)
    total = len(suite_trials("articulated", 2, 7))
    assert 3 <= len(before) < total  # killed part-way
    run_bench(["articulated"], out, trials=2, seed_base=7, workers=2, resume=True,
              runner=fake_runner, progress=False)  # fmt: skip
    after = _rows(results)
    keys = [r["trial_key"] for r in after]
    assert len(after) == total and len(set(keys)) == total
    assert after[: len(before)] == before  # what was recorded stays as it was


def test_the_ray_executor_runs_the_same_trials_and_resumes(tmp_path):
    """On a Ray started on this machine (a cluster is ``ray.init(address=...)``)."""
    ray = pytest.importorskip("ray")
    tests = str(Path(__file__).parent)
    ray.init(num_cpus=2, include_dashboard=False, runtime_env={"env_vars": {"PYTHONPATH": tests}})
    try:
        out = tmp_path / "bench"
        kwargs = dict(trials=2, seed_base=3, workers=2, executor="ray", progress=False)
        run_bench(["disturbance"], out, runner=fake_runner, **kwargs)
        rows = _rows(out / "results.jsonl")
        assert (
            len(rows)
            == len(suite_trials("disturbance", 2, 3))
            == len({r["trial_key"] for r in rows})
        )
        run_bench(["disturbance"], out, runner=fake_runner, resume=True, **kwargs)
        assert _rows(out / "results.jsonl") == rows
    finally:
        ray.shutdown()


def test_the_command_runs_a_real_trial_and_bad_options_are_one_line_errors(tmp_path, capsys):
    out = tmp_path / "bench"
    argv = ["bench", "--suite", "latency", "--trials", "1", "--seed-base", "0", "--workers", "1"]
    assert main([*argv, "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    (row,) = _rows(out / "results.jsonl")
    assert row["result"]["success"] and row["result"]["failure_reason"] is None
    assert row["depth"] == "noisy" and "depth_noise:\n  enabled: true" in row["scenario_yaml"]
    ours = summary["suites"]["latency"]["ours"]
    assert ours["trials"] == 1 and ours["real_time_factor"] > 0
    assert ours["worker_max_rss_mb"] > 100 and ours["trials_per_hour_per_worker"] > 0
    assert main([*argv, "--out", str(out)]) == 2  # results in the way, no --resume
    assert "--resume" in capsys.readouterr().err
    assert main(["bench", "--executor", "slurm"]) == 2


@pytest.mark.parametrize(
    "extra",
    [
        ["--workers", "-1"],
        ["--workers", "0"],
        ["--trials", "0"],
        ["--trials", "two"],
        ["--seeds", "5-3"],
    ],
)
def test_counts_below_one_are_one_line_errors_before_any_trial(extra, tmp_path, capsys):
    out = tmp_path / "bench"
    assert main(["bench", "--suite", "latency", "--out", str(out), *extra]) == 2
    stdout, err = capsys.readouterr()
    assert stdout == "" and len(err.splitlines()) == 1 and err.startswith("relafford: error: ")
    assert not out.exists()


def test_the_oracle_suite_runs_every_category_with_the_oracle_beside_the_full_system(tmp_path):
    trials = suite_trials("oracle", 2, 60)
    oracle = [t for t in trials if t.suite == "oracle"]
    assert {t.object for t in oracle} == set(categories()) and len(oracle) == 2 * len(categories())
    for t in oracle:
        assert t.variant == "oracle" and t.resolve().oracle
    # The full system's column: exactly the articulated suite's own trials of those seeds.
    assert [t for t in trials if t.suite != "oracle"] == suite_trials("articulated", 2, 60)
    assert not any(t.resolve().oracle for t in suite_trials("articulated", 1, 60))

    out = tmp_path / "bench"
    summary = run_bench(["oracle"], out, trials=2, seed_base=60, runner=fake_runner,
                        progress=False)  # fmt: skip
    rows = _rows(out / "results.jsonl")
    oracles = {tuple(r["perception"]["oracles"]) for r in rows if r["suite"] == "oracle"}
    assert oracles == {("label image", "ground-truth poses and axis")}
    segmenters = {r["perception"]["segmenter"] for r in rows if r["suite"] == "articulated"}
    assert segmenters == {"label"}
    table = summary["suites"]["oracle"]
    cell = table["categories"]["microwave"]
    assert cell["oracle"]["segmenter"] == ["ground-truth poses and axis (oracle)"]
    assert cell["oracle"]["success"] == 1.0 and cell["full"]["success"] == 0.5
    assert cell["oracle"]["axis_error_deg"] == 0.0 and cell["oracle"]["trials"] == 2
    assert table["average"]["oracle"]["success"] == 1.0
    assert table["average"]["full"]["success"] == pytest.approx(0.5)
    md = (out / "summary.md").read_text()
    row = "| microwave | 2 | 50 % | 50 % | 0.05° / 0.50 cm | 2 | 100 % | 100 % | 0.00° / 0.00 cm |"
    assert row in md
    assert "oracle: the executor is handed the simulator's part poses and joint axis" in md


def test_the_latency_table_leaves_out_the_oracle_trials(tmp_path):
    out = tmp_path / "bench"
    summary = run_bench(["oracle", "latency"], out, trials=1, seed_base=60,
                        runner=fake_runner, progress=False)  # fmt: skip
    rows = _rows(out / "results.jsonl")
    not_oracle = [
        r for r in rows if "ground-truth poses and axis" not in r["perception"]["oracles"]
    ]
    assert summary["suites"]["latency"]["ours"]["trials"] == len(not_oracle) < len(rows)


def test_bench_trials_have_noisy_depth_unless_asked_for_exact_depth():
    for suite in SUITES:
        noisy = suite_trials(suite, 1, 500)
        exact = suite_trials(suite, 1, 500, depth_noise=False)
        assert noisy[0].resolve().depth_noise.enabled, suite
        assert not exact[0].resolve().depth_noise.enabled, suite
        # The flag is in the resolved scenario: the twins are different trials.
        assert not {t.key() for t in noisy} & {t.key() for t in exact}, suite
    # Noise is the scenario's default: a trial without overrides is the noisy one.
    assert Trial("articulated", "full", "microwave", 500).key() in {
        t.key() for t in suite_trials("articulated", 1, 500)
    }
    # The variants' own overrides stay: the ablation's label-image segmenter, with the noise.
    (other,) = [t for t in suite_trials("ablation", 1, 500) if t.variant == "other_segmenter"][:1]
    resolved = other.resolve()
    assert resolved.perception.segmenter == "label" and resolved.depth_noise.enabled


def test_rows_and_tables_say_which_depth_and_keep_the_modes_apart(tmp_path):
    out = tmp_path / "bench"
    kwargs = dict(trials=1, seed_base=40, runner=fake_runner, progress=False)
    summary = run_bench(["robustness"], out, **kwargs)
    rows = _rows(out / "results.jsonl")
    assert {r["depth"] for r in rows} == {"noisy"}
    assert summary["depth"] == "noisy" and summary["suites"]["robustness"]["depth"] == ["noisy"]
    assert all(c["depth"] == ["noisy"] for c in summary["suites"]["robustness"]["cells"].values())
    md = (out / "summary.md").read_text()
    assert "## robustness (depth: noisy)" in md and "Depth: noisy" in md
    # The same trials on exact depth in the same file: new keys, and a table of their own.
    summary = run_bench(["robustness"], out, depth_noise=False, resume=True, **kwargs)
    rows = _rows(out / "results.jsonl")
    assert len(rows) == 2 * len(suite_trials("robustness", 1, 40))
    assert summary["suites"]["robustness"]["trials"] == len(rows) // 2
    md = (out / "summary.md").read_text()
    assert "## robustness (depth: exact)" in md and "left out of these tables" in md


def test_the_clean_depth_switch_reaches_the_run(tmp_path, monkeypatch):
    assert not build_parser().parse_args(["bench"]).clean_depth
    seen = {}

    def fake_run_bench(suites, out, **kwargs):
        seen.update(kwargs)
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / "summary.md").write_text("")
        return {}

    monkeypatch.setattr(bench_suite, "run_bench", fake_run_bench)
    assert main(["bench", "--suite", "latency", "--out", str(tmp_path)]) == 0
    assert seen["depth_noise"] is True
    assert main(["bench", "--suite", "latency", "--clean-depth", "--out", str(tmp_path)]) == 0
    assert seen["depth_noise"] is False


# --- the partnet suite: real PartNet-Mobility folders, instructions from K ----------------

FIXTURES = Path(__file__).parent / "fixtures" / "partnet"


def _partnet_tree(root: Path) -> Path:
    """A tiny folder of PartNet-Mobility objects (the harness never loads their models):
    two K knows, one nested deeper, one K lacks, one without meta.json, and a non-object."""
    for rel, meta in [
        ("7119", {"model_cat": "Microwave"}),
        ("tables/19179", {"model_cat": "Table"}),
        ("555", {"model_cat": "Spaceship"}),
        ("666", None),
    ]:
        folder = root / rel
        folder.mkdir(parents=True)
        (folder / "mobility.urdf").write_text("<robot name='x'/>")
        if meta is not None:
            (folder / "meta.json").write_text(json.dumps(meta))
    (root / "notes").mkdir()
    (root / "notes" / "meta.json").write_text('{"model_cat": "Microwave"}')
    return root


def test_the_partnet_suite_finds_every_folder_and_takes_its_instruction_from_k(
    tmp_path, monkeypatch
):
    from relafford_drake.bench.suite import PARTNET, UnknownCategoryError, partnet_objects

    root = _partnet_tree(tmp_path / "objects")
    found = [(f.relative_to(root.resolve()).as_posix(), c, i) for f, c, i in partnet_objects(root)]
    assert found == [
        ("555", "Spaceship", ""),
        ("666", "", ""),
        ("7119", "Microwave", "open the microwave"),
        ("tables/19179", "Table", "open the table"),
    ]
    # A folder of links to some of them (a subset of a dataset), and a link back up.
    links = tmp_path / "subset"
    links.mkdir()
    (links / "7119").symlink_to(root / "7119")
    (links / "up").symlink_to(links)
    assert [(f.name, i) for f, _, i in partnet_objects(links)] == [("7119", "open the microwave")]
    # The repository's own fixtures: cabinets (StorageFurniture), K's name for them.
    assert {(f.name, i) for f, _, i in partnet_objects(FIXTURES)} == {
        ("cabinet_door", "open the cabinet"),
        ("cabinet_drawer", "open the cabinet"),
    }
    trials = suite_trials(PARTNET, 1, 0, seeds=[0, 2], objects=root, only=["7119", "555"])
    assert [(Path(t.object).name, t.seed) for t in trials] == [
        ("555", 0), ("555", 2), ("7119", 0), ("7119", 2)
    ]  # fmt: skip
    scenario = trials[2].resolve()
    assert scenario.instruction == "open the microwave" and scenario.object == trials[2].object
    assert scenario.random_seed == 0 and scenario.depth_noise.enabled
    with pytest.raises(UnknownCategoryError, match="'Spaceship'.*knowledge base K"):
        trials[0].resolve()
    assert len({t.key() for t in trials}) == 4  # an unresolvable trial has a key too
    for bad, match in [
        (dict(objects=tmp_path / "nowhere"), "is not a folder"),
        (dict(objects=root / "notes"), "holds no PartNet-Mobility folder"),
        (dict(objects=root, only=["7119", "999"]), "no PartNet-Mobility folder named 999"),
        (dict(), "needs --objects"),
    ]:
        with pytest.raises(BenchError, match=match):
            suite_trials(PARTNET, 1, 0, **bad)
    # The command line: --objects, --only, --seeds and --segmenter reach the run; --objects
    # without the partnet suite is an error of one line.
    assert main(["bench", "--suite", "rigid", "--objects", str(root)]) == 2
    seen = {}

    def fake_run_bench(suites, out, **kwargs):
        seen.update(kwargs, suites=suites)
        (Path(out) / "summary.md").write_text("")
        return {}

    monkeypatch.setattr(bench_suite, "run_bench", fake_run_bench)
    argv = ["bench", "--suite", "partnet", "--objects", str(root), "--only", "7119,555",
            "--seeds", "0-2", "--segmenter", "geometric", "--out", str(tmp_path)]  # fmt: skip
    assert main(argv) == 0
    assert seen["suites"] == [PARTNET] and seen["objects"] == str(root)
    assert seen["only"] == ["7119", "555"] and seen["seeds"] == [0, 1, 2]
    assert seen["segmenter"] == "geometric"
    assert main(["bench", "--suite", "all", "--objects", str(root), "--out", str(tmp_path)]) == 0
    assert seen["suites"] == [*SUITES, PARTNET]


def test_partnet_rows_name_their_perception_and_the_summary_keeps_oracles_apart(tmp_path):
    from bench_fakes import fake_partnet_runner

    from relafford_drake.bench.suite import PARTNET
    from relafford_drake.episode import perception_of
    from relafford_drake.scenes.scenario import load_scenario

    root = _partnet_tree(tmp_path / "objects")
    out = tmp_path / "bench"
    kwargs = dict(seeds=[0, 1, 2, 3], objects=root, runner=fake_partnet_runner, workers=1,
                  progress=False)  # fmt: skip
    summary = run_bench([PARTNET], out, segmenter="geometric", **kwargs)
    rows = _rows(out / "results.jsonl")
    assert len(rows) == 4 * 4
    for row in rows:
        trial = Trial(**row["trial"])
        try:  # the perception of the scenario the trial ran (or would have run)
            expected = perception_of(trial.resolve())
        except BenchError:
            expected = perception_of(load_scenario("microwave", None, trial.overrides))
        assert row["perception"] == expected
        assert row["perception"] == {"segmenter": "geometric", "depth_noise": True,
                                     "oracle": False, "oracles": []}  # fmt: skip
    unknown = [r for r in rows if Path(r["object"]).name in ("555", "666")]
    assert len(unknown) == 8 and all(
        r["result"]["failure_reason"].startswith("unknown_category: ") for r in unknown
    )
    (label,) = summary["suites"][PARTNET]["perceptions"]
    table = summary["suites"][PARTNET]["perceptions"][label]
    assert label == "geometric, noisy depth" and table["oracle"] is False
    microwave = table["objects"]["7119"]
    assert (microwave["category"], microwave["instruction"]) == ("Microwave", "open the microwave")
    # Seed 0 opens and reaches, seed 1 opens short, seed 2 moves < 0.1, seed 3 fails.
    assert (microwave["trials"], microwave["opened"], microwave["reached"]) == (4, 2, 1)
    assert table["overall"] == {
        "objects": 4, "trials": 16, "opened": 4, "reached": 2, "opened_a_twin": 0,
        "opened_rate": 0.25, "reached_rate": 0.125,
        "failure_reasons": {"unknown_category": 8, "grasp_failed": 2, "joint moved < 0.1": 2},
    }  # fmt: skip
    md = (out / "summary.md").read_text()
    assert "### perception: geometric, noisy depth (no oracle)" in md
    assert "| 7119 | Microwave | open the microwave | 4 | 2/4 | 1/4 |" in md
    assert "**4/16 (25 %)**" in md and "unknown_category 8" in md and "Seeds 0, 1, 2, 3" in md
    # The same objects with the label-image oracle, in the same file: a table of its own,
    # marked as an oracle's, after the product's.
    summary = run_bench([PARTNET], out, segmenter="label", resume=True, **kwargs)
    assert len(_rows(out / "results.jsonl")) == 2 * 16
    tables = summary["suites"][PARTNET]["perceptions"]
    assert list(tables) == ["geometric, noisy depth", "label image (oracle), noisy depth"]
    assert tables["label image (oracle), noisy depth"]["oracle"] is True
    assert tables["geometric, noisy depth"]["overall"]["trials"] == 16
    md = (out / "summary.md").read_text()
    assert "label image (oracle), noisy depth (ORACLE: not the product's figure)" in md


def test_a_row_judged_on_a_twin_of_the_task_part_is_counted_as_such():
    from relafford_drake.bench.suite import on_twin

    def row(judged, task):
        return {"result": {"judged_joint": judged, "task_joint": task}}

    assert on_twin(row("joint_4", "joint_3"))
    assert not on_twin(row("joint_3", "joint_3"))
    assert not on_twin(row(None, None))  # a hardware station, or an older record


def test_a_partnet_run_resumes_where_it_stopped_and_repeats_no_row(tmp_path):
    from bench_fakes import fake_partnet_runner

    from relafford_drake.bench.suite import PARTNET

    root = _partnet_tree(tmp_path / "objects")
    out = tmp_path / "bench"
    kwargs = dict(seeds=[0, 1], objects=root, runner=fake_partnet_runner, workers=1,
                  progress=False)  # fmt: skip
    run_bench([PARTNET], out, **kwargs)
    results = out / "results.jsonl"
    full = _rows(results)
    assert len(full) == 8
    # As a kill leaves it: three rows, and the fourth cut off in the middle of its line.
    lines = results.read_text().splitlines(keepends=True)
    results.write_text("".join(lines[:3]) + lines[3][:40])
    run_bench([PARTNET], out, resume=True, **kwargs)
    after = _rows(results)
    assert after[:3] == full[:3] and len(after) == 8
    assert sorted(r["trial_key"] for r in after) == sorted(r["trial_key"] for r in full)
    # Everything recorded: a rerun runs nothing (the file is unchanged).
    text = results.read_text()
    run_bench([PARTNET], out, resume=True, **kwargs)
    assert results.read_text() == text
