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
