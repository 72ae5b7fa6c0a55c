"""Tilted objects (``object_tilt_deg``): the object stands on a wedge, and perception's boxes
stand on the support plane it finds instead of assuming gravity."""

import numpy as np
import pytest

from relafford_drake.bench.axes import measure_axis
from relafford_drake.errors import ScenarioError
from relafford_drake.perception.support import estimate_support_plane
from relafford_drake.scenes.objects import load_object
from relafford_drake.scenes.scenario import load_scenario


def test_tilt_is_seeded_bounded_and_keeps_the_object_on_its_wedge():
    level = load_object(load_scenario("microwave", seed=1))
    a = load_object(load_scenario("microwave", scenario_text="{object_tilt_deg: 10}", seed=1))
    b = load_object(load_scenario("microwave", scenario_text="{object_tilt_deg: 10}", seed=1))
    assert a.X_WO.IsExactlyEqualTo(b.X_WO) and a.sdf == level.sdf
    roll, pitch = a.params["tilt_rpy_deg"]
    assert max(abs(roll), abs(pitch)) <= 10.0 and np.hypot(roll, pitch) > 1.0
    up = a.X_WO.rotation().matrix()[:, 2]
    assert np.degrees(np.arccos(up[2])) == pytest.approx(
        np.degrees(np.arccos(np.cos(np.radians(roll)) * np.cos(np.radians(pitch)))), abs=0.01
    )
    assert a.X_WO.translation()[2] > level.X_WO.translation()[2]  # raised onto its wedge
    with pytest.raises(ScenarioError, match="object_tilt_deg"):
        load_scenario("microwave", scenario_text="{object_tilt_deg: 25}")


def test_a_sloping_support_is_found_with_its_normal():
    rng = np.random.default_rng(0)
    n_true = np.array([np.sin(np.radians(8.0)), 0.0, np.cos(np.radians(8.0))])
    xy = rng.uniform([-0.1, -0.1], [0.5, 0.5], (5000, 2))
    z = -(n_true[0] * xy[:, 0] + n_true[1] * xy[:, 1]) / n_true[2] + 0.2
    counter = np.column_stack([xy, z])
    # The anchor: a box standing on that slope (its bottom follows it).
    base = rng.uniform([0.0, 0.0], [0.4, 0.4], (800, 2))
    bottom = -(n_true[0] * base[:, 0]) / n_true[2] + 0.2
    anchor = np.column_stack([base, bottom + rng.uniform(0.0, 0.3, len(base))])
    plane = estimate_support_plane(counter, anchor)
    assert plane is not None
    assert np.degrees(np.arccos(plane.normal_W @ n_true)) < 0.5
    assert plane.tilt_deg == pytest.approx(8.0, abs=0.5)


def test_boxes_on_a_tilted_support_keep_the_hinge_axis():
    """Seed 1's microwave tilted (2.7° roll, 7.7° pitch): aligned with the perceived support
    its hinge is within 1°; with gravity-aligned boxes it is off by about the tilt."""
    tilted = measure_axis("microwave", 1, 10.0)
    assert tilted["failure"] is None and tilted["axis_error_deg"] < 1.0
    prior = measure_axis("microwave", 1, 10.0, gravity_prior=True)
    assert prior["axis_error_deg"] > 5.0


def test_the_axis_benchmark_writes_one_row_per_case_and_resumes(tmp_path, capsys):
    from relafford_drake.bench.axes import main

    out = tmp_path / "axes.jsonl"
    args = ["--objects", "microwave", "--seeds", "0", "--tilt", "0", "--out", str(out)]
    assert main(args) == 0
    rows = out.read_text().splitlines()
    assert len(rows) == 1 and '"axis_error_deg": 0.0' in rows[0]
    assert main(args) == 0 and out.read_text().splitlines() == rows  # nothing run again
    assert "microwave" in capsys.readouterr().out


def test_a_body_under_its_lid_takes_its_turn_from_the_whole_object(monkeypatch):
    """Seed 12's box: its body is seen only as slivers of its walls under the lid, whose own
    footprint rectangle is 45° off; turned with the whole object's footprint the lid's hinge
    is right. (On the spot this was found at, by the arm's home position: the home clearance
    of placement now sets it further out, where its hinge shows no cue and the far-edge prior
    with its hypotheses takes over, a different case.)"""
    from relafford_drake.scenes import placement

    monkeypatch.setattr(placement, "HOME_CLEARANCE", -1.0)
    row = measure_axis("box", 12, 0.0)
    assert row["failure"] is None and row["axis_error_deg"] < 1.0
