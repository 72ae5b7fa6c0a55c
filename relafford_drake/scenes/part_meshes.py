"""A part's known mesh from the station's scene graph: the CAD model of model-based mode.

Model-based pose estimation (FoundationPose's, the paper's alternative to its model-free mode)
registers a part's known mesh; here the mesh is what the station renders for the part's links
(their perception-role geometries: the procedural objects' boxes, cylinders and spheres, a
PartNet-Mobility object's OBJ meshes), in the first link's frame. The evaluation uses it for
absolute pose errors (``bench/registration.py``); nothing in the pipeline imports this module.
A multi-link part's other links are placed by the plant's default context (the object's
initial configuration): scene knowledge, for evaluation only.
"""

from __future__ import annotations

import numpy as np
import trimesh
from pydrake.geometry import Box, Capsule, Convex, Cylinder, Ellipsoid, Mesh, Role, Sphere

from relafford_drake.errors import ScenarioError


def shape_mesh(shape) -> trimesh.Trimesh | None:
    """A triangle mesh of one Drake shape in its geometry frame (None: a shape without a
    surface to register, e.g. a half space)."""
    if isinstance(shape, Box):
        return trimesh.creation.box((shape.width(), shape.depth(), shape.height()))
    if isinstance(shape, Cylinder):
        return trimesh.creation.cylinder(shape.radius(), shape.length(), sections=32)
    if isinstance(shape, Sphere):
        return trimesh.creation.icosphere(subdivisions=3, radius=shape.radius())
    if isinstance(shape, Capsule):
        return trimesh.creation.capsule(shape.length(), shape.radius())
    if isinstance(shape, Ellipsoid):
        m = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
        m.apply_scale([shape.a(), shape.b(), shape.c()])
        return m
    if isinstance(shape, (Mesh, Convex)):
        source = shape.source()
        if not source.is_path():
            return None
        loaded = trimesh.load(str(source.path()), force="mesh", process=False)
        if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
            return None
        loaded.apply_scale(np.asarray(shape.scale3()))
        return loaded.convex_hull if isinstance(shape, Convex) else loaded
    return None


def body_mesh(plant, scene_graph, body, role: Role = Role.kPerception) -> trimesh.Trimesh | None:
    """``body``'s geometries of ``role`` as one mesh in the body frame (None: none)."""
    inspector = scene_graph.model_inspector()
    frame = plant.GetBodyFrameIdOrThrow(body.index())
    parts = []
    for gid in inspector.GetGeometries(frame, role):
        mesh = shape_mesh(inspector.GetShape(gid))
        if mesh is None:
            continue
        mesh.apply_transform(inspector.GetPoseInFrame(gid).GetAsMatrix4())
        parts.append(mesh)
    return trimesh.util.concatenate(parts) if parts else None


def part_mesh(station, part: str) -> tuple[trimesh.Trimesh, object]:
    """The mesh of ``part`` (a name of ``station.part_labels``) in its first link's frame, and
    that link's body. Raises ScenarioError when the part has no geometry to register."""
    gt = station.ground_truth
    plant = station.plant
    links = gt.object.parts.get(part)
    if not links:
        raise ScenarioError(f"the object has no part {part!r}")
    bodies = [plant.GetBodyByName(link, gt.object_instance) for link in links]
    context = plant.CreateDefaultContext()
    X_WB0 = plant.EvalBodyPoseInWorld(context, bodies[0])
    meshes = []
    for body in bodies:
        mesh = body_mesh(plant, station.scene_graph, body)
        if mesh is None:
            continue
        X_B0B = X_WB0.inverse() @ plant.EvalBodyPoseInWorld(context, body)
        mesh.apply_transform(X_B0B.GetAsMatrix4())
        meshes.append(mesh)
    if not meshes:
        raise ScenarioError(f"the part {part!r} has no perception geometry")
    return trimesh.util.concatenate(meshes), bodies[0]
