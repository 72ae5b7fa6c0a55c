"""Distractors: never on the target, its front sweep, the robot or each other; they stand still."""

import numpy as np
import pytest
from held_station import held_simulator
from pydrake.multibody.tree import BodyIndex

from relafford_drake.scenes.distractors import (
    MARGIN,
    ROBOT_KEEPOUT,
    _inside_keepout,
    sample_distractors,
)
from relafford_drake.scenes.objects import generate
from relafford_drake.scenes.scenario import Scenario
from relafford_drake.scenes.station import make_station


@pytest.mark.parametrize("name", ["microwave", "cabinet_drawer", "refrigerator", "box"])
def test_distractors_keep_clear(name):
    for seed in range(30):
        target = generate(name, seed)
        ds = sample_distractors(np.random.default_rng(seed), 8, target)
        assert len(ds) >= 4
        for i, d in enumerate(ds):
            p = d.X_WD.translation()[:2]
            assert np.linalg.norm(p) >= ROBOT_KEEPOUT + d.radius
            assert not _inside_keepout(p, d.radius, target)
            # The footprint rectangle itself (in O) is never touched.
            p_O = target.X_WO.inverse() @ np.array([*p, target.X_WO.translation()[2]])
            half = np.array(target.footprint) / 2 + d.radius
            assert not (abs(p_O[0]) < half[0] and abs(p_O[1]) < half[1])
            for e in ds[:i]:
                gap = np.linalg.norm(p - e.X_WD.translation()[:2]) - d.radius - e.radius
                assert gap >= MARGIN - 1e-9


def test_keepout_rejects_points_on_the_target():
    target = generate("microwave", 0)
    centre = target.X_WO.translation()[:2]
    assert _inside_keepout(centre, 0.03, target)
    assert not _inside_keepout(np.array([0.3, -0.6]), 0.03, target)


def test_station_with_distractors_stands_still():
    scenario = Scenario(distractors=5, random_seed=3)
    station = make_station(scenario)
    plant = station.plant
    bodies = [
        b
        for b in (plant.get_body(BodyIndex(i)) for i in range(plant.num_bodies()))
        if b.name().startswith("distractor_")
    ]
    assert len(bodies) == 5
    sim, _ = held_simulator(station)
    root = sim.get_mutable_context()
    ctx = plant.GetMyContextFromRoot(root)
    p0 = [plant.EvalBodyPoseInWorld(ctx, b).translation() for b in bodies]
    sim.AdvanceTo(1.0)
    p1 = [plant.EvalBodyPoseInWorld(ctx, b).translation() for b in bodies]
    assert max(np.linalg.norm(a - b) for a, b in zip(p0, p1, strict=True)) < 5e-3
    # A different number of distractors leaves the target of the seed unchanged.
    assert generate("microwave", 3).sdf == station.object.sdf


def test_distractors_stand_where_the_perception_camera_sees_them():
    from relafford_drake.scenes.distractors import in_view
    from relafford_drake.scenes.scenario import load_scenario
    from relafford_drake.scenes.station import perception_view

    scenario = load_scenario("microwave", seed=0)
    view = perception_view(scenario)
    assert view is not None and not in_view(view, [0.3, -0.6, 0.05])  # the table's corner
    seen = total = 0
    for seed in range(10):
        target = generate("microwave", seed)
        ds = sample_distractors(np.random.default_rng(seed), 3, target, view=view)
        assert len(ds) == 3
        for d in ds:
            assert in_view(view, d.X_WD.translation() + [0, 0, 0.03])
            assert not _inside_keepout(d.X_WD.translation()[:2], d.radius, target)
        without = sample_distractors(np.random.default_rng(seed), 3, target)
        seen += sum(in_view(view, d.X_WD.translation() + [0, 0, 0.03]) for d in without)
        total += len(without)
    assert seen < 0.8 * total  # unconstrained, many fall outside the picture


def test_station_distractors_show_in_the_label_image():
    scenario = Scenario(distractors=3, random_seed=1001)
    station = make_station(scenario)
    d = station.diagram
    label = np.array(
        d.GetOutputPort("static_camera.label_image").Eval(d.CreateDefaultContext()).data
    )
    plant = station.plant
    ids = [
        int(b.index())
        for b in (plant.get_body(BodyIndex(i)) for i in range(plant.num_bodies()))
        if b.name().startswith("distractor_")
    ]
    assert len(ids) == 3
    assert sum((label == i).sum() > 300 for i in ids) >= 2
