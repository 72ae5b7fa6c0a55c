"""The Meshcat overlay (systems/meshcat_overlay.py): the layers it draws, from the pipeline's
monitor values, on a real Meshcat server (localhost)."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource

from relafford_drake.graph import (
    JointType,
    ManifoldPlan,
    PartObservation,
    PerceptionState,
    ScrewAxis,
)
from relafford_drake.systems.meshcat_overlay import ROOT, MeshcatOverlay, plan_path_W


@pytest.fixture(scope="module")
def meshcat():
    return Meshcat()


def _plan(version: int, q_goal: float = 1.0) -> ManifoldPlan:
    axis = ScrewAxis(JointType.REVOLUTE, np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.3, 0.0]))
    return ManifoldPlan(
        X_WA=RigidTransform([0.6, 0.0, 0.2]),
        axis=axis,
        X_WE0=RigidTransform([0.6, 0.0, 0.2]),
        q_goal=q_goal,
        q_offset=0.0,
        t_start=0.0,
        version=version,
    )


def test_a_planned_path_follows_the_arc_about_the_hinge():
    path = plan_path_W(_plan(0, q_goal=np.pi / 2))
    hinge = np.array([0.6, 0.3, 0.2])
    radii = np.linalg.norm(path - hinge[:, None], axis=0)
    assert np.allclose(radii, 0.3) and np.allclose(path[:, 0], [0.6, 0.0, 0.2])
    assert np.allclose(path[:, -1], [0.9, 0.3, 0.2])  # a quarter turn about +z


def _graph():
    from relafford_drake.graph import OrientedBox, RelationalGraph
    from relafford_drake.knowledge.reasoners import get_reasoner

    topology = get_reasoner("rules").resolve("open the microwave door")[0]
    box = OrientedBox(RigidTransform(), np.array([0.1, 0.1, 0.1]))
    pts = np.random.default_rng(0).uniform(-0.05, 0.05, (200, 3)) + [0.6, 0.0, 0.2]
    part = PartObservation("door handle", RigidTransform([0.6, 0.0, 0.2]), box, pts)
    anchor = PartObservation("microwave body", RigidTransform([0.8, 0.0, 0.2]), box, pts + 0.2)
    return RelationalGraph(topology, part, anchor, _plan(0).axis, RigidTransform(), time=0.1)


def _overlay(meshcat, plan_version: int | None):
    builder = DiagramBuilder()
    overlay = builder.AddSystem(MeshcatOverlay(meshcat, truth=([0.6, 0.3, 0.2], [0, 0, 1])))
    values = {
        "perception": PerceptionState(graph=_graph()),
        "tracked_poses": None,
        "manifold_plan": None if plan_version is None else _plan(plan_version),
        "replanner_status": None,
    }
    for name, value in values.items():
        source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(value)))
        builder.Connect(source.get_output_port(), overlay.GetInputPort(name))
    return Simulator(builder.Build())


def test_the_overlay_draws_each_layer_once_the_graph_and_a_plan_exist(meshcat):
    sim = _overlay(meshcat, plan_version=0)
    sim.AdvanceTo(0.3)
    for layer in ("primary/triad/x", "anchor/triad/z", "anchor/axis/shaft", "anchor/axis/head",
                  "points/primary", "points/anchor", "plan/v0", "truth/axis/shaft"):  # fmt: skip
        assert meshcat.HasPath(f"{ROOT}/{layer}"), layer
    assert not meshcat.HasPath(f"{ROOT}/anchor/refined_axis")
    # A new overlay starts from a clean tree, and draws no plan before there is one.
    sim = _overlay(meshcat, plan_version=None)
    sim.AdvanceTo(0.3)
    assert meshcat.HasPath(f"{ROOT}/anchor/axis/shaft")
    assert not meshcat.HasPath(f"{ROOT}/plan/v0")
