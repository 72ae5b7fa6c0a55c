"""Procedural categories: named parts, ground-truth joints, no start overlap, stable for 2 s.

Physics runs on a small plant (table, counter, object) without the robot and cameras, so 20
seeds per category stay fast; each category renders once in the full station.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from relafford_drake.graph import JointType
from relafford_drake.scenes.objects import categories, describe_categories, generate
from relafford_drake.scenes.scenario import Scenario
from relafford_drake.scenes.station import (
    TABLE_CENTRE,
    _add_counter,
    make_station,
    table_sdf,
)

CATEGORIES = [
    "box",
    "cabinet",
    "cabinet_drawer",
    "dishwasher",
    "faucet",
    "laptop",
    "microwave",
    "oven",
    "refrigerator",
    "safe",
    "table",
    "toilet",
    "window",
]
SEEDS = range(20)
KB = Path(__file__).parents[1] / "relafford_drake" / "knowledge" / "data" / "relations.yaml"


def object_plant(obj):
    """Table, counter and the object alone, finalized, in a diagram; returns its handles."""
    builder = DiagramBuilder()
    config = MultibodyPlantConfig(time_step=0.002, discrete_contact_approximation="sap")
    plant, scene_graph = AddMultibodyPlant(config, builder)
    parser = Parser(plant)
    parser.AddModelsFromString(table_sdf(), "sdf")
    plant.WeldFrames(
        plant.world_frame(), plant.GetFrameByName("table"), RigidTransform(np.array(TABLE_CENTRE))
    )
    _add_counter(plant, parser, obj)
    (instance,) = parser.AddModelsFromString(obj.sdf, obj.model_format)
    root = plant.GetBodyByName(obj.root_link, instance)
    if obj.fixed_base:
        plant.WeldFrames(plant.world_frame(), root.body_frame(), obj.X_WO)
    else:
        plant.SetDefaultFloatingBaseBodyPose(root, obj.X_WO)
    joint = plant.GetJointByName(obj.joint.name, instance)
    joint.set_default_positions([obj.q0])
    plant.Finalize()
    return builder.Build(), plant, scene_graph, instance, root, joint


def test_all_categories_registered_and_listed():
    assert set(CATEGORIES) <= set(categories())
    rows = {r["category"]: r for r in describe_categories()}
    assert set(CATEGORIES) <= set(rows)
    assert rows["cabinet_drawer"]["joint"] == "prismatic" and rows["cabinet"]["joint"] == "revolute"


@pytest.mark.parametrize("name", CATEGORIES)
def test_parts_are_knowledge_base_names(name):
    kb = {c["name"]: c for c in yaml.safe_load(KB.read_text())["categories"]}
    obj = generate(name, 0)
    relations = {(r["primary"], r["anchor"], r["joint"]) for r in kb[obj.category]["relations"]}
    assert (obj.primary, obj.anchor, obj.joint.joint.value) in relations
    assert obj.primary in obj.parts and obj.anchor in obj.parts
    assert obj.grasp_link in obj.parts[obj.primary]
    assert generate(name, 3).sdf == generate(name, 3).sdf
    assert generate(name, 4).sdf != generate(name, 3).sdf


@pytest.mark.parametrize("name", CATEGORIES)
def test_ground_truth_joint_opens_along_its_axis(name):
    """Moving the joint by +δ moves the grasp frame as the ground-truth screw says."""
    obj = generate(name, 1)
    diagram, plant, _, instance, root, joint = object_plant(obj)
    context = plant.CreateDefaultContext()
    link = plant.GetBodyByName(obj.grasp_link, instance)

    def X_OG(q):
        positions = plant.GetPositions(context)
        positions[joint.position_start()] = q
        plant.SetPositions(context, positions)
        X_WO = plant.EvalBodyPoseInWorld(context, root)
        return X_WO.inverse() @ plant.EvalBodyPoseInWorld(context, link) @ obj.X_LG

    gt = obj.joint
    assert np.isclose(np.linalg.norm(gt.axis_O), 1.0)
    q0, dq = gt.lower, 0.3 if gt.joint == JointType.REVOLUTE else 0.05
    a, b = X_OG(q0), X_OG(q0 + dq * gt.sign)
    if gt.joint == JointType.PRISMATIC:
        expected = a.translation() + dq * gt.axis_O
    else:
        from pydrake.common.eigen_geometry import AngleAxis
        from pydrake.math import RotationMatrix

        R = RotationMatrix(AngleAxis(dq, gt.axis_O)).matrix()
        expected = gt.point_O + R @ (a.translation() - gt.point_O)
    assert np.allclose(b.translation(), expected, atol=1e-6)
    # Opening moves the grasp point out of the part (along −z of G), not into it.
    z_in = a.rotation().matrix()[:, 2]
    assert (b.translation() - a.translation()) @ z_in < 1e-6


def _object_pairs_in_contact(plant, scene_graph, diagram, instance):
    context = diagram.CreateDefaultContext()
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    inspector = query.inspector()
    bodies = {int(b) for b in plant.GetBodyIndices(instance)}
    pairs = []
    for p in query.ComputePointPairPenetration():
        a = plant.GetBodyFromFrameId(inspector.GetFrameId(p.id_A)).index()
        b = plant.GetBodyFromFrameId(inspector.GetFrameId(p.id_B)).index()
        if int(a) in bodies and int(b) in bodies:
            pairs.append((plant.get_body(a).name(), plant.get_body(b).name(), p.depth))
    return pairs


@pytest.mark.parametrize("name", CATEGORIES)
def test_stable_for_twenty_seeds(name):
    """Closed on even seeds, in the open state on odd ones: no self-overlap at the start, and
    2 s later the object has neither drifted (< 1 cm, < 2°) nor moved its joint (< 0.03)."""
    for seed in SEEDS:
        obj = generate(name, seed)
        if seed % 2:
            obj = dataclasses.replace(obj, q0=obj.params.get("q_open", 0.5))
        diagram, plant, scene_graph, instance, root, joint = object_plant(obj)
        assert _object_pairs_in_contact(plant, scene_graph, diagram, instance) == []
        sim = Simulator(diagram)
        context = plant.GetMyContextFromRoot(sim.get_mutable_context())
        X0 = plant.EvalBodyPoseInWorld(context, root)
        sim.AdvanceTo(2.0)
        X1 = plant.EvalBodyPoseInWorld(context, root)
        drift = np.linalg.norm(X1.translation() - X0.translation())
        tilt = (X0.rotation().inverse() @ X1.rotation()).ToAngleAxis().angle()
        q = joint.GetOnePosition(context)
        assert np.isfinite(q) and drift < 0.01, (name, seed, drift)
        assert tilt < np.radians(2.0), (name, seed, np.degrees(tilt))
        assert abs(q - obj.q0) < 0.03, (name, seed, q, obj.q0)


@pytest.mark.parametrize("name", CATEGORIES)
def test_renders_primary_in_static_camera(name):
    station = make_station(Scenario(object=name))
    obj = station.object
    context = station.diagram.CreateDefaultContext()
    label = station.diagram.GetOutputPort("static_camera.label_image").Eval(context).data
    # The arm at home hides part of some primaries (a tall refrigerator's handle), so the
    # primary needs only a few pixels; the anchor must be plainly in view.
    primary = np.isin(label, station.part_labels[obj.primary]).sum()
    anchor = np.isin(label, station.part_labels[obj.anchor]).sum()
    assert primary >= 10 and anchor >= 500, (name, primary, anchor)
