"""The episode benchmark's resume (bench/episodes.py), with a fake episode runner.

A stand-in ``relafford_drake.episode.run_episode`` reports the object and robot the way the
real episode does (a PartNet folder by its category, a URDF arm by its model name,
``cabinet_drawer`` by its knowledge-base category), which is what broke the old resume key.
"""

from __future__ import annotations

import json
import sys
import types
from argparse import Namespace
from collections import Counter
from pathlib import Path

import pytest

import relafford_drake
from relafford_drake.bench import episodes as bench
from relafford_drake.errors import UnreachablePoseError
from relafford_drake.graph import EpisodeResult
from relafford_drake.scenes.scenario import load_scenario


def _reported(scenario) -> tuple[str, str]:
    category = {"cabinet_drawer": "cabinet"}.get(scenario.object, scenario.object)
    if scenario.object.endswith("partnet_drawer"):
        category = "StorageFurniture"
    robot = "my_arm" if scenario.robot.endswith("#tool0") else scenario.robot
    return category, robot


@pytest.fixture
def runner(monkeypatch):
    """Fake ``run_episode``; ``.calls`` counts (object, robot, seed); ``.fail`` maps a seed to
    the exception its episode raises."""
    fake = types.ModuleType("relafford_drake.episode")
    fake.calls = Counter()
    fake.fail = {}
    fake.scenarios = []

    def run_episode(scenario, meshcat=None, record=None):
        fake.calls[(scenario.object, scenario.robot, scenario.random_seed)] += 1
        fake.scenarios.append(scenario)
        if scenario.random_seed in fake.fail:
            raise fake.fail[scenario.random_seed]
        category, robot = _reported(scenario)
        return EpisodeResult(
            instruction=scenario.instruction,
            seed=scenario.random_seed,
            success=True,
            joint_type="prismatic",
            joint_delta=0.2,
            q_target=0.2,
            topology={},
            phases=[],
            replans=0,
            latency_ms={},
            failure_reason=None,
            robot=robot,
            category=category,
        )

    fake.run_episode = run_episode
    monkeypatch.setitem(sys.modules, "relafford_drake.episode", fake)
    monkeypatch.setattr(relafford_drake, "episode", fake, raising=False)
    return fake


def _args(out, seeds="0-1", **kw) -> Namespace:
    base = dict(
        seeds=seeds,
        instruction="open the drawer",
        scenario="microwave",
        scenario_file=None,
        scenario_text="{}",
        object=None,
        robot=None,
        out=str(out),
    )
    return Namespace(**{**base, **kw})


def _lines(path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_resume_runs_each_trial_exactly_once(runner, tmp_path, capsys):
    folder = tmp_path / "partnet_drawer"
    folder.mkdir()
    urdf = str(tmp_path / "arm.urdf") + "#tool0"
    out = tmp_path / "results" / "bench.jsonl"
    trials = [
        dict(object=str(folder)),
        dict(robot=urdf),
        dict(object="cabinet_drawer"),
        dict(object="cabinet_drawer", robot=urdf),
    ]
    for _ in range(2):
        for kw in trials:
            bench.run(_args(out, **kw))
    assert sorted(runner.calls.values()) == [1] * 8, runner.calls
    rows = _lines(out)
    assert len(rows) == 8 and len({r["scenario_key"] for r in rows}) == 8
    for row in rows:
        s = load_scenario("", scenario_text=row["scenario"])
        assert bench.scenario_key(s) == row["scenario_key"] and s.random_seed == row["seed"]
    assert {r["category"] for r in rows} == {"StorageFurniture", "microwave", "cabinet"}


def test_scenario_text_is_part_of_the_key(runner, tmp_path):
    out = tmp_path / "bench.jsonl"
    bench.run(_args(out, seeds="0"))
    bench.run(_args(out, seeds="0", scenario_text="{tracker: {period: 0.2}}"))
    bench.run(_args(out, seeds="0", scenario_text="{tracker: {period: 0.2}}"))
    assert runner.calls[("microwave", "panda", 0)] == 2
    assert runner.scenarios[1].tracker.period == pytest.approx(0.2)


def test_an_episode_that_raises_is_recorded_with_its_reason_and_not_rerun(runner, tmp_path):
    out = tmp_path / "bench.jsonl"
    runner.fail = {1: UnreachablePoseError("no IK solution for the grasp"), 2: RuntimeError("x")}
    rows = bench.run(_args(out, seeds="0-2"))
    assert [r["success"] for r in rows] == [True, False, False]
    assert rows[1]["failure_reason"] == "no IK solution for the grasp"
    assert rows[2]["failure_reason"] == "RuntimeError: x"
    assert all(r.get("scenario_key") for r in _lines(out))
    bench.run(_args(out, seeds="0-2"))
    assert sum(runner.calls.values()) == 3
    assert "failure: no IK solution for the grasp" in bench.summarize(_lines(out))


def test_a_truncated_last_line_is_dropped_and_its_episode_rerun(runner, tmp_path, capsys):
    out = tmp_path / "bench.jsonl"
    bench.run(_args(out, seeds="0-2"))
    text = out.read_text()
    out.write_text(text[: len(text) - 40])  # killed while appending seed 2's line
    rows = bench.run(_args(out, seeds="0-2"))
    assert [r["seed"] for r in rows] == [0, 1, 2]
    assert runner.calls[("microwave", "panda", 2)] == 2 and sum(runner.calls.values()) == 4
    assert [r["seed"] for r in _lines(out)] == [0, 1, 2]  # every line parses again
    assert "truncated last line" in capsys.readouterr().err


def test_rows_without_a_key_are_matched_by_the_names_the_episode_reported(runner, tmp_path):
    """Rows from before scenario_key: cabinet_drawer was written as category "cabinet"."""
    out = tmp_path / "bench.jsonl"
    old = {"instruction": "open the drawer", "robot": "panda", "success": True}
    out.write_text(
        json.dumps({**old, "seed": 0, "category": "cabinet"})
        + "\n"
        + json.dumps({**old, "seed": 1, "category": "cabinet_drawer", "success": False})
        + "\n"
    )
    bench.run(_args(out, seeds="0-2", object="cabinet_drawer"))
    assert dict(runner.calls) == {("cabinet_drawer", "panda", 2): 1}


def test_rows_without_a_key_match_a_partnet_folder_and_a_urdf_arm(runner, tmp_path):
    """The real resolution: the fixture folder loads as category "cabinet", and the URDF arm
    is reported by its model instance name."""
    folder = str(Path(__file__).parent / "fixtures" / "partnet" / "cabinet_drawer")
    urdf = str(Path(relafford_drake.__file__).parent / "models" / "rm75" / "rm75.urdf")
    out = tmp_path / "bench.jsonl"
    old = {"instruction": "open the drawer", "seed": 0, "success": True}
    out.write_text(json.dumps({**old, "category": "cabinet", "robot": "rm75"}) + "\n")
    bench.run(_args(out, seeds="0-1", object=folder, robot=f"{urdf}#rm75_link7"))
    assert dict(runner.calls) == {(folder, f"{urdf}#rm75_link7", 1): 1}


def test_append_row_writes_the_whole_line_in_one_call(monkeypatch, tmp_path):
    import os

    writes, syncs = [], []
    real_write, real_fsync = os.write, os.fsync
    monkeypatch.setattr(os, "write", lambda fd, data: writes.append(data) or real_write(fd, data))
    monkeypatch.setattr(os, "fsync", lambda fd: syncs.append(fd) or real_fsync(fd))
    row = {"seed": 0, "scenario": "x: " + "y" * 100_000}
    bench.append_row(tmp_path / "b.jsonl", row)
    assert len(writes) == 1 and writes[0].endswith(b"\n") and len(syncs) == 1
    assert json.loads((tmp_path / "b.jsonl").read_text()) == row


def test_main_refuses_a_bad_scenario_text_in_one_line(runner, tmp_path, capsys):
    argv = ["--seeds", "0", "--out", str(tmp_path / "b.jsonl"), "--scenario_text", "{bogus: 1}"]
    assert bench.main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.splitlines()) == 1 and err.startswith("relafford-bench: error:")
    assert not runner.calls


def test_parse_seeds():
    assert bench.parse_seeds("0-2,5,7-8") == [0, 1, 2, 5, 7, 8]
    with pytest.raises(relafford_drake.errors.RelaffordError):
        bench.parse_seeds("a-b")


def test_category_table_counts_rates_and_prefers_the_refined_axis(tmp_path):
    from relafford_drake.bench.categories import failures, read_done, table

    rows = [
        {
            "category": "oven",
            "seed": 0,
            "tilt_deg": 0.0,
            "success": True,
            "reached_target": True,
            "axis_error_deg": 4.0,
            "axis_distance_cm": 2.0,
            "axis_error_refined_deg": 1.0,
            "axis_distance_refined_cm": 0.5,
            "refinements": 1,
            "wall_time_s": 30.0,
        },
        {
            "category": "oven",
            "seed": 1,
            "tilt_deg": 0.0,
            "success": False,
            "reached_target": False,
            "axis_error_deg": 2.0,
            "axis_distance_cm": 1.0,
            "refinements": 0,
            "failure_reason": "stalled",
            "joint_delta": 0.0,
            "wall_time_s": 40.0,
        },
    ]
    text = table(rows)
    assert "| oven | 1/2 | 1/2 | 3.00° / 1.50 cm | 1.50° / 0.75 cm | 1/2 | 35 s |" in text
    assert "**0.50**" in text
    assert failures(rows) == ["oven seed 1: stalled (moved 0.0)"]
    out = tmp_path / "c.jsonl"
    out.write_text("\n".join(json.dumps(r) for r in rows) + '\n{"category": "ov')
    assert sorted(read_done(out)) == [("oven", 0, 0.0), ("oven", 1, 0.0)]


def test_the_profile_sums_callback_time_by_leaf_system_class():
    """bench.profile attributes time in a package LeafSystem's callbacks (called from Drake)
    to its class."""
    import cProfile
    import pstats

    from pydrake.common.value import AbstractValue
    from pydrake.math import RigidTransform
    from pydrake.multibody.math import SpatialVelocity
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantValueSource

    from relafford_drake.bench.profile import callback_times
    from relafford_drake.graph import Phase, SequencerStatus
    from relafford_drake.scenes.disturbance import Pusher
    from relafford_drake.scenes.scenario import Disturbance

    builder = DiagramBuilder()
    from pydrake.multibody.tree import BodyIndex

    pusher = builder.AddSystem(Pusher(BodyIndex(0), Disturbance(delay=0.0, duration=10.0), 1.0))
    sources = {
        "sequencer_status": SequencerStatus(phase=Phase.EXECUTE),
        "body_poses": [RigidTransform()],
        "body_spatial_velocities": [SpatialVelocity()],
    }
    for name, value in sources.items():
        source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(value)))
        builder.Connect(source.get_output_port(), pusher.GetInputPort(name))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    port = pusher.GetOutputPort("spatial_forces")
    sub = pusher.GetMyContextFromRoot(context)
    profiler = cProfile.Profile()
    profiler.enable()
    for _ in range(200):
        context.SetTime(context.get_time() + 0.001)  # invalidates the cache: Eval calculates
        port.Eval(sub)
    profiler.disable()
    times = callback_times(pstats.Stats(profiler))
    assert "scenes.disturbance.Pusher" in times and times["scenes.disturbance.Pusher"] > 0


def _square(case: int) -> dict:
    return {"case": case, "square": case * case}


def test_run_cases_runs_what_is_missing_in_workers_and_resumes(tmp_path, capsys):
    from relafford_drake.bench.episodes import run_cases

    out = tmp_path / "rows.jsonl"
    out.write_text(json.dumps({"case": 2, "square": 4}) + "\n" + '{"case": 3, "squ')  # cut line

    def key(row):
        return row["case"]

    done = run_cases([1, 2, 3], _square, out, key, 1, lambda r: f"case {r['case']}")
    assert {k: r["square"] for k, r in done.items()} == {1: 1, 2: 4, 3: 9}
    assert sorted(capsys.readouterr().out.split("\n")[:2]) == ["case 1", "case 3"]  # not 2
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    assert sorted(r["case"] for r in lines) == [1, 2, 3]  # the cut line dropped, none twice
    assert run_cases([1, 2, 3], _square, out, key, 1, str) == done  # all done: nothing runs
    assert len(out.read_text().splitlines()) == 3
