"""Reach-aware placement of loaded objects (scenes/placement.py) and the loader's closed pose."""

import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from pydrake.math import RigidTransform

from relafford_drake.scenes.objects import generate, load_object
from relafford_drake.scenes.partnet import load_partnet
from relafford_drake.scenes.placement import (
    DISTANCES,
    HEIGHTS,
    follow_fraction,
    grasp_path_O,
    place_for_reach,
    placement_rank,
)
from relafford_drake.scenes.robots import home_positions, make_robot_plant, robot_spec
from relafford_drake.scenes.scenario import Scenario

DOOR = Path(__file__).parent / "fixtures" / "partnet" / "cabinet_door"


def _follow(obj, spec):
    robot, handles = make_robot_plant(spec)
    q_home = home_positions(spec)[: robot.num_positions()]
    path = [obj.X_WO @ X for X in grasp_path_O(obj)]
    return follow_fraction(robot, handles.ee_frame(robot), path, q_home)


def test_an_object_out_of_reach_is_brought_within_it():
    spec = robot_spec("panda")
    obj = generate("microwave", 0)
    obj = dataclasses.replace(obj, params={**obj.params, "opening": np.radians(60.0)})
    far = dataclasses.replace(obj, X_WO=RigidTransform([1.3, 0.0, 0.0]) @ obj.X_WO)
    assert _follow(far, spec) == 0.0  # 1.3 m further away: the grasp has no IK solution
    placed, placement = place_for_reach(far, spec)
    assert placement.followed == 1.0 and placement.checked >= 1
    assert placement.front_distance in DISTANCES and placement.height in HEIGHTS
    assert _follow(placed, spec) == 1.0
    # Yaw kept: only where the object stands changed.
    assert np.allclose(placed.X_WO.rotation().matrix(), obj.X_WO.rotation().matrix())
    assert placement.as_dict()["reason"] == "the arm follows the whole opening motion"


def test_a_loaded_model_is_placed_and_the_placement_recorded():
    obj = load_object(Scenario(object=str(DOOR), random_seed=0))
    placement = obj.params["placement"]
    assert placement["followed"] == 1.0
    assert obj.X_WO.translation()[2] == pytest.approx(placement["height"])
    json.dumps(placement)  # goes into the result record


def test_a_procedural_object_is_set_up_for_its_task_unless_asked_not_to():
    """The default placement moves a generated cabinet (yaw and sideways offset kept) to where
    the arm follows its door through the knowledge base's 70° opening, which from its
    generator's seeded spot it does not; ``placement: generated`` keeps that spot."""
    generated = load_object(Scenario(object="cabinet", random_seed=30, placement="generated"))
    assert np.allclose(generated.X_WO.GetAsMatrix4(), generate("cabinet", 30).X_WO.GetAsMatrix4())
    assert "placement" not in generated.params
    spec = robot_spec("panda")
    assert generated.params.get("opening") is None
    opened = dataclasses.replace(
        generated, params={**generated.params, "opening": np.radians(70.0)}
    )
    assert _follow(opened, spec) < 1.0
    placed = load_object(Scenario(object="cabinet", random_seed=30))
    assert placed.params["opening"] == pytest.approx(np.radians(70.0), abs=1e-5)
    assert placed.params["placement"]["followed"] == 1.0
    assert _follow(placed, spec) == 1.0
    assert np.allclose(placed.X_WO.rotation().matrix(), generated.X_WO.rotation().matrix())


def test_a_tall_object_is_set_up_in_full_view_of_the_camera_where_that_can_be():
    """A refrigerator raised so that its top leaves the static camera's image loses the
    panel its hinge is read from (180° off, seeds 30, 31, 36, 38 before): placement prefers
    a spot where the camera sees the whole object."""
    from relafford_drake.scenes.cameras import camera_config
    from relafford_drake.scenes.placement import _in_view, object_corners_O

    scenario = Scenario(object="refrigerator", random_seed=30)
    camera = scenario.perception.camera
    _, calibration = camera_config(camera, scenario.cameras[camera], scenario.renderer)
    obj = load_object(scenario)
    R, p = obj.X_WO.rotation().matrix(), obj.X_WO.translation()
    assert _in_view((R @ object_corners_O(obj).T).T + p, calibration)
    assert "whole object" not in obj.params["placement"]["reason"]
    raised = dataclasses.replace(obj, X_WO=RigidTransform([0.0, 0.0, 0.3]) @ obj.X_WO)
    R, p = raised.X_WO.rotation().matrix(), raised.X_WO.translation()
    assert not _in_view((R @ object_corners_O(raised).T).T + p, calibration)


def test_an_unknown_placement_is_refused():
    from relafford_drake.errors import UnknownObjectError

    with pytest.raises(UnknownObjectError, match="placement"):
        load_object(Scenario(object="cabinet", placement="anywhere"))


def test_a_door_closed_at_its_upper_limit_starts_there_and_opens_downwards(tmp_path):
    # The fixture's hinge mirrored: axis +y, range [-100°, 0]. The door is closed at 0, the
    # upper limit, and opens towards -100°; starting at the lower limit would start it open.
    obj = _door_with_limits(tmp_path, -100.0, 0.0, direction=(0.0, 1.0, 0.0))
    assert obj.q0 == pytest.approx(0.0)
    assert obj.joint.sign == -1.0
    # Opening (the first few degrees) moves the grasp point towards the robot (+x of O).
    path = grasp_path_O(obj, samples=20)
    assert (path[1].translation() - path[0].translation())[0] > 0


def _door_with_limits(tmp_path, a, b, direction=(0.0, -1.0, 0.0)):
    folder = tmp_path / f"door_{a}_{b}"
    shutil.copytree(DOOR, folder)
    entries = json.loads((folder / "mobility_v2.json").read_text())
    hinge = next(e for e in entries if e["joint"] == "hinge")
    hinge["jointData"]["axis"]["direction"] = list(direction)
    hinge["jointData"]["limit"].update(a=a, b=b)
    (folder / "mobility_v2.json").write_text(json.dumps(entries))
    return load_partnet(folder, np.random.default_rng(0))


def test_a_joint_closed_mid_range_with_room_both_ways_opens_either_way(tmp_path):
    obj = _door_with_limits(tmp_path, -100.0, 100.0)
    assert obj.q0 == pytest.approx(0.0) and obj.joint.either_way
    # Closed at a limit: one way only.
    obj = _door_with_limits(tmp_path, 0.0, 100.0)
    assert obj.q0 == pytest.approx(0.0) and not obj.joint.either_way and obj.joint.sign == 1.0


def test_a_graspable_spot_outranks_an_ungraspable_one_in_full_view():
    # Full view first among spots the arm can grasp; never an unreachable one over them.
    assert placement_rank(0.2, hidden=True) > placement_rank(0.0, hidden=False)
    assert placement_rank(0.5, hidden=False) > placement_rank(1.0, hidden=True)
    assert placement_rank(1.0, hidden=False) > placement_rank(0.5, hidden=False)


def test_an_object_is_not_set_up_under_the_waiting_arm(monkeypatch):
    """A yawed box (category suite, seed 0) whose nearest spot puts its lid's corner by the
    hand's home position (the arm's first move then struck it) is set up further out, clear of
    the arm at home."""
    from relafford_drake.scenes import placement as placement_module
    from relafford_drake.scenes.placement import (
        HOME_CLEARANCE,
        box_distance_O,
        home_points_W,
        object_corners_O,
    )

    spec = robot_spec("panda")
    robot, handles = make_robot_plant(spec)
    arm_W = home_points_W(robot, handles.ee_frame(robot), home_positions(spec)[:9])
    scenario = Scenario(object="box", random_seed=0, instruction="open the box")

    def clearance(placed):
        R, p = placed.X_WO.rotation().matrix(), placed.X_WO.translation()
        return box_distance_O((arm_W - p) @ R, object_corners_O(placed))

    placed = load_object(scenario)
    assert placed.params["placement"]["followed"] == 1.0
    assert clearance(placed) >= HOME_CLEARANCE
    monkeypatch.setattr(placement_module, "HOME_CLEARANCE", -1.0)
    assert clearance(load_object(scenario)) < 0.03  # without the rule: the spot by the hand


def test_where_every_spot_is_by_the_arm_the_object_is_still_placed_and_says_so(monkeypatch):
    from relafford_drake.scenes import placement as placement_module

    monkeypatch.setattr(placement_module, "HOME_CLEARANCE", 10.0)  # nothing is that far
    placed = load_object(Scenario(object="box", random_seed=0, instruction="open the box"))
    placement = placed.params["placement"]
    assert placement["followed"] == 1.0
    assert "within 10 m of the arm at home" in placement["reason"]
