"""Grounding the reasoner's topology in the parts the segmenter can find."""

import pytest

from relafford_drake.graph import JointType
from relafford_drake.knowledge import resolve_topology
from relafford_drake.knowledge.grounding import ground_topology
from relafford_drake.perception.segmentation import LabelImageSegmenter


def _ground(instruction, parts):
    segmenter = LabelImageSegmenter({p: (k,) for k, p in enumerate(parts)})
    return ground_topology(resolve_topology(instruction)[0], instruction, segmenter.resolve)


def test_a_drawer_in_a_table_is_the_tables_drawer():
    t = _ground("pull out the drawer", ["table top", "drawer", "drawer handle"])
    assert (t.category, t.primary, t.anchor) == ("table", "drawer handle", "table top")
    assert t.joint == JointType.PRISMATIC and t.q_target > 0


def test_a_window_that_slides_is_opened_by_sliding():
    t = _ground("open the window", ["window frame", "sliding window", "window"])
    assert (t.primary, t.joint) == ("sliding window", JointType.PRISMATIC)


@pytest.mark.parametrize(
    "instruction, parts",
    [
        ("open the microwave door", ["microwave body", "door", "door handle"]),
        # Named object not in the scene: left alone, so perception fails and says so.
        ("open the fridge", ["microwave body", "door", "door handle"]),
    ],
)
def test_a_topology_is_left_alone_when_it_fits_or_names_its_object(instruction, parts):
    before = resolve_topology(instruction)[0]
    assert _ground(instruction, parts) == before


def test_closing_keeps_its_sense():
    t = _ground("push the drawer closed", ["table top", "drawer", "drawer handle"])
    assert t.category == "table" and t.q_target < 0


def _hypotheses(instruction):
    from relafford_drake.knowledge.grounding import topology_hypotheses

    topology = resolve_topology(instruction)[0]
    return topology, topology_hypotheses(topology, instruction)


def test_k_keeps_the_relations_it_allows_as_hypotheses():
    t, hyps = _hypotheses("open the window")
    assert t.primary == "rotating window"  # the casement first
    assert ("sliding window", JointType.PRISMATIC) in [(h.primary, h.joint) for h in hyps]
    t, hyps = _hypotheses("pull out the drawer")
    assert ("table", "drawer handle", "table top") in [
        (h.category, h.primary, h.anchor) for h in hyps
    ]
    assert all(h.q_target > 0 for h in hyps if h.joint == t.joint)


def test_an_instruction_that_names_its_object_stays_with_it():
    _, hyps = _hypotheses("open the fridge")
    assert all(h.category == "refrigerator" for h in hyps)


def _pipeline_topology(station):
    from relafford_drake.pipeline import make_pipeline
    from relafford_drake.scenes.scenario import load_scenario

    scenario = load_scenario("microwave", seed=0, instruction="pull out the drawer")
    return make_pipeline(scenario, station).topology


@pytest.mark.parametrize("labels", [{}, {"thing 1": (3,), "thing 2": (4,)}, None])
def test_the_scenes_part_names_do_not_choose_the_topology(labels):
    """A robot has no list of the scene's part names: renaming or removing them (a hardware
    station has none) leaves the pipeline's topology as it is."""
    from types import SimpleNamespace

    from relafford_drake.scenes.scenario import load_scenario
    from relafford_drake.scenes.station import make_station

    station = make_station(load_scenario("microwave", seed=0, object="table"))
    before = _pipeline_topology(station)
    fake = SimpleNamespace(robot_spec=station.robot_spec, calibrations=station.calibrations)
    if labels is not None:
        fake.part_labels = labels
    assert _pipeline_topology(fake) == before
    assert before == resolve_topology("pull out the drawer")[0]
