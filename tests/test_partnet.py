"""The PartNet-Mobility loader on small PartNet-format fixtures (tests/fixtures/partnet)."""

from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from test_objects import _object_pairs_in_contact, object_plant

from relafford_drake.errors import UnknownObjectError
from relafford_drake.graph import JointType
from relafford_drake.scenes.partnet import load_partnet
from relafford_drake.scenes.scenario import Scenario
from relafford_drake.scenes.station import make_station

FIXTURES = Path(__file__).parent / "fixtures" / "partnet"
DOOR, DRAWER = FIXTURES / "cabinet_door", FIXTURES / "cabinet_drawer"


def test_door_fixture_restores_the_hinge_and_names_parts():
    obj = load_partnet(DOOR, np.random.default_rng(0))
    # link_0 is the second raw mobility_v2 entry (the first is junk): its hinge, turned into a
    # fixed joint in the URDF, comes back as a revolute joint with the 100° limit.
    assert obj.joint.joint == JointType.REVOLUTE
    assert obj.joint.upper == pytest.approx(np.radians(100.0))
    assert obj.category == "cabinet" and obj.fixed_base and obj.model_format == "urdf"
    assert (obj.primary, obj.anchor) == ("door handle", "cabinet body")
    assert obj.parts["door handle"] == ("link_0_handle",)  # the handle sub-part, on its own
    assert obj.parts["door"] == ("link_0",)
    assert obj.grasp_link == "link_0_handle"
    # Vertical hinge; the root frame O stands on the table with +x the front.
    assert abs(obj.joint.axis_O[2]) == pytest.approx(1.0)
    assert obj.X_WO.translation()[2] == pytest.approx(0.0)
    # Scaled so the largest extent (its height, 1.0 in mesh units) is 0.6 m for StorageFurniture.
    assert obj.params["scale"] == pytest.approx(0.6)
    assert np.allclose(sorted(obj.footprint), [0.48, 0.483], atol=1e-3)


def test_drawer_fixture_keeps_its_body_hollow():
    """The body is one concave mesh: split into convex pieces it keeps the drawer's opening
    (one hull per mesh was a solid box: a hand could not reach into it, and the handle's
    posts overlapped it at the start, so that pair had to be filtered)."""
    obj = load_partnet(DRAWER, np.random.default_rng(0))
    assert obj.joint.joint == JointType.PRISMATIC and obj.primary == "drawer handle"
    assert obj.joint.axis_O[0] == pytest.approx(1.0)  # pulls out towards the robot
    assert obj.sdf.count('name="link_1_piece') >= 3
    assert "start_overlap" not in obj.sdf
    diagram, plant, scene_graph, instance, root, joint = object_plant(obj)
    assert _object_pairs_in_contact(plant, scene_graph, diagram, instance) == []
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, instance, [obj.joint.upper])
    body = plant.GetBodyByName("link_1", instance)
    centre = plant.EvalBodyPoseInWorld(plant_context, body).translation()  # mesh origin
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    ids = set(plant.GetCollisionGeometriesForBody(body))
    inside = [d for d in query.ComputeSignedDistanceToPoint(centre) if d.id_G in ids]
    assert inside and min(d.distance for d in inside) > 0.1  # the cavity is free


@pytest.mark.parametrize("folder", [DOOR, DRAWER])
def test_fixture_is_stable_for_twenty_seeds(folder):
    for seed in range(20):
        obj = load_partnet(folder, np.random.default_rng(seed))
        diagram, plant, _, instance, root, joint = object_plant(obj)
        for b in plant.GetBodyIndices(instance):
            body = plant.get_body(b)
            assert body.default_mass() > 0 or body.name() == obj.root_link
        sim = Simulator(diagram)
        context = plant.GetMyContextFromRoot(sim.get_mutable_context())
        sim.AdvanceTo(2.0)
        assert abs(joint.GetOnePosition(context) - obj.q0) < 0.01, seed


@pytest.mark.parametrize("folder", [DOOR, DRAWER])
def test_fixture_moves_along_its_ground_truth_and_renders(folder):
    obj = load_partnet(folder, np.random.default_rng(1))
    diagram, plant, _, instance, root, joint = object_plant(obj)
    context = plant.CreateDefaultContext()
    link = plant.GetBodyByName(obj.grasp_link, instance)

    def p_OG(q):
        positions = plant.GetPositions(context)
        positions[joint.position_start()] = q
        plant.SetPositions(context, positions)
        X_WO = plant.EvalBodyPoseInWorld(context, root)
        return (X_WO.inverse() @ plant.EvalBodyPoseInWorld(context, link) @ obj.X_LG).translation()

    gt, dq = obj.joint, 0.05
    a, b = p_OG(obj.q0), p_OG(obj.q0 + dq * gt.sign)
    if gt.joint == JointType.PRISMATIC:
        assert np.allclose(b - a, dq * gt.axis_O, atol=1e-6)
    else:
        r = a - gt.point_O
        assert np.allclose(b - a, dq * np.cross(gt.axis_O, r), atol=2e-3 * np.linalg.norm(r))
    assert (b - a)[0] > 0  # opening moves the grasp point towards the robot

    scenario = Scenario(object=str(folder), random_seed=1)
    station = make_station(scenario)
    obj = station.object
    ctx = station.diagram.CreateDefaultContext()
    label = station.diagram.GetOutputPort("static_camera.label_image").Eval(ctx).data
    assert np.isin(label, station.part_labels[obj.primary]).sum() >= 50


def test_a_twin_of_the_task_part_is_judged_as_well(tmp_path):
    """A second drawer with the same label and slide (a table's other drawer, a double oven's
    other door): "open the drawer" is done by opening either, so its joint is an equivalent
    one, opening the same way; a single drawer has none."""
    import json
    import shutil

    folder = tmp_path / "two_drawers"
    shutil.copytree(DRAWER, folder)
    urdf = (folder / "mobility.urdf").read_text()
    twin = (
        '<link name="link_2"><visual name="drawer_front-4"><origin xyz="0 -0.35 0"/><geometry>'
        '<mesh filename="textured_objs/original-2.obj"/></geometry></visual></link>\n'
        '<joint name="joint_2" type="prismatic"><origin xyz="0 0 0" rpy="0 0 0"/>'
        '<axis xyz="0 0 1"/><limit lower="0" upper="0.5"/>'
        '<child link="link_2"/><parent link="link_1"/></joint>\n'
    )
    (folder / "mobility.urdf").write_text(urdf.replace("</robot>", twin + "</robot>"))
    (folder / "semantics.txt").write_text(
        (folder / "semantics.txt").read_text() + "link_2 slider drawer\n"
    )
    entries = json.loads((folder / "mobility_v2.json").read_text())
    entries.append({**entries[0], "id": 2, "parts": [{"id": 4, "name": "drawer_front"}]})
    (folder / "mobility_v2.json").write_text(json.dumps(entries))

    assert load_partnet(DRAWER, np.random.default_rng(0)).equivalent_joints == ()
    obj = load_partnet(folder, np.random.default_rng(0))
    (twin_truth,) = obj.equivalent_joints
    assert {obj.joint.name, twin_truth.name} == {"joint_0", "joint_2"}
    assert twin_truth.joint == JointType.PRISMATIC
    assert np.allclose(twin_truth.axis_O, obj.joint.axis_O, atol=1e-9)


def test_missing_folder_is_a_named_error(tmp_path):
    with pytest.raises(UnknownObjectError):
        load_partnet(tmp_path / "nope", np.random.default_rng(0))
    with pytest.raises(UnknownObjectError, match="mobility.urdf"):
        load_partnet(tmp_path, np.random.default_rng(0))
