"""Part models (TSDF fusion, mesh samples) and their registration (FPFH/RANSAC, ICP)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from pydrake.math import RigidTransform, RollPitchYaw

from relafford_drake.perception.pointcloud import depth_to_points
from relafford_drake.perception.registration import (
    MaskedView,
    fuse_views,
    mesh_model,
    model_symmetries,
    pose_error,
    register_model,
)
from relafford_drake.sensors import look_at

W, H = 320, 240
K = np.array([[280.0, 0, W / 2], [0, 280.0, H / 2], [0, 0, 1.0]])
FRONT = look_at([-0.45, -0.35, 0.55], [0.0, 0.0, 0.08])  # sees the box's front, left and top
RIGHT = look_at([0.25, 0.55, 0.45], [0.0, 0.0, 0.08])  # sees its back and right


def render(mesh: trimesh.Trimesh, X_WC: RigidTransform) -> np.ndarray:
    """Metric depth of ``mesh`` (ray cast by Open3D), 0 where nothing is hit."""
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)),
        o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)),
    )
    rays = o3d.t.geometry.RaycastingScene.create_rays_pinhole(
        o3d.core.Tensor(K), o3d.core.Tensor(X_WC.inverse().GetAsMatrix4()), W, H
    )
    t = scene.cast_rays(rays)["t_hit"].numpy()
    z = (rays.numpy()[..., 3:] @ X_WC.rotation().matrix())[..., 2]
    return np.where(np.isfinite(t), t * z, 0.0).astype(np.float32)


def noisy(depth, seed, sigma=0.0015):
    rng = np.random.default_rng(seed)
    return np.where(depth > 0, depth + rng.normal(0.0, sigma, depth.shape), 0.0).astype(np.float32)


def box(extents=(0.30, 0.18, 0.10)) -> trimesh.Trimesh:
    b = trimesh.creation.box(extents)
    b.apply_translation([0.0, 0.0, extents[2] / 2])
    return b


def moved(mesh, X: RigidTransform) -> trimesh.Trimesh:
    m = mesh.copy()
    m.apply_transform(X.GetAsMatrix4())
    return m


def view(mesh, X_WC, seed) -> MaskedView:
    d = render(mesh, X_WC)
    return MaskedView(noisy(d, seed), d > 0, K, X_WC)


def points(mesh, X_WC, seed) -> np.ndarray:
    v = view(mesh, X_WC, seed)
    return depth_to_points(v.depth, K, X_WC, v.mask)


def surface_distance(mesh, pts) -> np.ndarray:
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)),
        o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)),
    )
    return scene.compute_distance(o3d.core.Tensor(np.asarray(pts, np.float32))).numpy()


def test_fused_views_lie_on_the_part_and_cover_what_each_view_alone_misses():
    b = box()
    one = fuse_views([view(b, FRONT, 0)], RigidTransform())
    two = fuse_views([view(b, FRONT, 0), view(b, RIGHT, 1)], RigidTransform())
    assert two.source == "tsdf" and two.views == 2
    # On the surface: the fused zero level set averages the noise (σ 1.5 mm).
    assert np.median(surface_distance(b, two.points)) < 0.0015
    # The +x end face (below the top's rim) is seen only from the right camera.
    back = lambda m: int(((m.points[:, 0] > 0.145) & (m.points[:, 2] < 0.085)).sum())  # noqa: E731
    assert back(one) < 20 and back(two) > 100
    # Normals point out of the box (the top's up).
    top = two.points[:, 2] > 0.098
    assert np.median(two.normals[top, 2]) > 0.9


def test_fusion_expresses_the_model_in_the_given_frame():
    b = box()
    X_WM = RigidTransform(RollPitchYaw(0, 0, 0.3), [0.1, 0.0, 0.0])
    model = fuse_views([view(b, FRONT, 0)], X_WM)
    world = model.in_world(X_WM)
    assert np.median(surface_distance(b, world)) < 0.002


def test_a_model_is_tracked_by_icp_from_the_previous_pose():
    b = box()
    model = fuse_views([view(b, FRONT, 0), view(b, RIGHT, 1)], RigidTransform())
    truth = RigidTransform(RollPitchYaw(0, 0, np.radians(8)), [0.02, 0.015, 0.0])
    est = register_model(model, points(moved(b, truth), FRONT, 2), X_init=RigidTransform())
    assert est.ok and est.method == "icp" and est.failure is None
    dt, dr = pose_error(est.X_WM, truth, model)
    assert dt < 0.005 and dr < 1.0


def test_a_known_mesh_is_registered_globally_without_a_guess():
    b = box()
    model = mesh_model(b.vertices, b.faces)
    assert model.source == "mesh"
    truth = RigidTransform(RollPitchYaw(0, 0, np.radians(55)), [0.05, -0.03, 0.0])
    pts = points(moved(b, truth), FRONT, 3)
    est = register_model(model, pts)
    assert est.ok and est.method == "global"
    dt, dr = pose_error(est.X_WM, truth, model, model_symmetries(model))
    assert dt < 0.01 and dr < 2.0
    # Seeded: the same input gives the same pose.
    again = register_model(model, pts)
    assert np.allclose(again.X_WM.GetAsMatrix4(), est.X_WM.GetAsMatrix4())


def test_a_bad_guess_falls_back_to_the_global_estimate():
    b = box()
    model = mesh_model(b.vertices, b.faces)
    truth = RigidTransform(RollPitchYaw(0, 0, np.radians(70)), [0.04, 0.02, 0.0])
    pts = points(moved(b, truth), FRONT, 4)
    est = register_model(model, pts, X_init=RigidTransform([0.3, 0.3, 0.0]))
    assert est.ok and est.method == "global"
    dt, dr = pose_error(est.X_WM, truth, model, model_symmetries(model))
    assert dt < 0.01 and dr < 2.0


def test_the_wrong_object_is_a_failed_registration_not_a_pose():
    model = mesh_model(box().vertices, box().faces)
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.12)
    sphere.apply_translation([0, 0, 0.12])
    est = register_model(model, points(sphere, FRONT, 5))
    assert not est.ok and "fitness" in est.failure
    few = register_model(model, np.zeros((5, 3)))
    assert not few.ok and "points" in few.failure


def test_symmetries_are_those_of_the_shape():
    b = mesh_model(box().vertices, box().faces)
    assert len(model_symmetries(b)) == 4  # a box of three different sides: identity + 3 turns
    # An L: no turn maps it onto itself.
    ell = trimesh.util.concatenate(
        [box((0.30, 0.06, 0.06)), moved(box((0.06, 0.20, 0.06)), RigidTransform([0.12, 0.13, 0]))]
    )
    assert len(model_symmetries(mesh_model(ell.vertices, ell.faces))) == 1


def test_pose_error_forgives_only_the_symmetries():
    b = mesh_model(box().vertices, box().faces)
    G = model_symmetries(b)
    c = b.points.mean(axis=0)
    turn = RigidTransform(RollPitchYaw(0, 0, np.pi), [0, 0, 0])
    about_centre = RigidTransform(c) @ turn @ RigidTransform(-c)
    # Sampled surfaces: a symmetry is found to a fraction of a degree.
    assert pose_error(about_centre, RigidTransform(), b, G)[1] < 0.5
    quarter = (
        RigidTransform(c)
        @ RigidTransform(RollPitchYaw(0, 0, np.pi / 2), [0, 0, 0])
        @ RigidTransform(-c)
    )
    assert pose_error(quarter, RigidTransform(), b, G)[1] == pytest.approx(90.0, abs=0.5)
    assert pose_error(about_centre, RigidTransform(), b)[1] == pytest.approx(180.0, abs=0.5)


def test_free_space_tells_a_part_from_one_the_camera_would_have_seen():
    from relafford_drake.perception.registration import free_space_violation, visible_points

    b = box()
    model = mesh_model(b.vertices, b.faces)
    v = view(b, FRONT, 6)
    at_truth = free_space_violation(model.points, model.normals, RigidTransform(), v)
    # Moved 10 cm to the side, part of it stands where the camera saw past the box: surface
    # the camera would have measured.
    aside = free_space_violation(model.points, model.normals, RigidTransform([0, -0.1, 0]), v)
    assert at_truth < 0.02 and aside > 0.15  # register_model refuses more than 0.05
    seen = visible_points(model.points, model.normals, RigidTransform(), v)
    # What the camera should see of the box is what it saw: its points lie on the rendered
    # surface, and no face turned away from it (the +x end) is among them.
    assert len(seen) > 500
    end_face = (seen[:, 0] > 0.149) & (seen[:, 2] < 0.095)
    assert not end_face.any()
