"""The cameras see a decimated robot: far fewer triangles, the same labels, the same surface."""

import numpy as np
import pytest

from relafford_drake.scenes.render_meshes import decimated_parts, face_count
from relafford_drake.scenes.robots import _pybullet_franka_dir
from relafford_drake.scenes.scenario import ScenarioError, load_scenario
from relafford_drake.scenes.station import make_station


def _surface_distances(original, parts) -> np.ndarray:
    """Distances (m) of the original mesh's vertices to the decimated surface."""
    import open3d as o3d
    import trimesh

    scene = o3d.t.geometry.RaycastingScene()
    for part in parts:
        m = trimesh.load(part.path, force="mesh", process=False)
        scene.add_triangles(
            o3d.core.Tensor(np.asarray(m.vertices, np.float32)),
            o3d.core.Tensor(np.asarray(m.faces, np.uint32)),
        )
    mesh = trimesh.load(original, force="mesh", process=False)
    used = np.unique(np.asarray(mesh.faces).ravel())
    points = np.asarray(mesh.vertices, np.float32)[used]
    return scene.compute_distance(o3d.core.Tensor(points)).numpy()


@pytest.mark.parametrize("name", ["link6.obj", "hand.obj"])
def test_a_decimated_mesh_keeps_its_surface_with_a_fraction_of_its_triangles(name, tmp_path):
    path = _pybullet_franka_dir() / "meshes" / "visual" / name
    parts = decimated_parts(path, 0.1)
    kept = sum(p.faces for p in parts)
    assert kept < 0.25 * face_count(path)
    d = _surface_distances(path, parts)
    assert np.median(d) < 0.5e-3
    assert np.percentile(d, 99) < 2.5e-3
    # One part per material colour: the arm stays white with its grey joints.
    colours = {p.rgba for p in parts}
    assert len(colours) >= 2 and (1.0, 1.0, 1.0, 1.0) in colours
    # The second call reads the cache: the same files.
    assert [p.path for p in decimated_parts(path, 0.1)] == [p.path for p in parts]


def _robot_images(fraction: float):
    from pydrake.geometry import Role

    station = make_station(
        load_scenario(
            "microwave",
            seed=0,
            scenario_text=(
                f"{{robot_camera_mesh_fraction: {fraction}, depth_noise: {{enabled: false}}}}"
            ),
        )
    )
    d = station.diagram
    ctx = d.CreateDefaultContext()
    label = np.array(d.GetOutputPort("static_camera.label_image").Eval(ctx).data).squeeze()
    depth = np.array(d.GetOutputPort("static_camera.depth_image_32f").Eval(ctx).data).squeeze()
    plant = station.plant
    robot = [int(b) for i in station.robot.instances for b in plant.GetBodyIndices(i)]
    inspector = station.scene_graph.model_inspector()
    triangles = 0
    for gid in inspector.GetAllGeometryIds(Role.kPerception):
        if int(plant.GetBodyFromFrameId(inspector.GetFrameId(gid)).index()) in robot:
            shape = inspector.GetShape(gid)
            if hasattr(shape, "source"):
                triangles += face_count(shape.source().path())
    return label, depth, robot, triangles


def test_the_cameras_see_the_lighter_robot_with_the_same_labels_and_depth():
    label0, depth0, robot, triangles0 = _robot_images(1.0)
    label, depth, robot_, triangles = _robot_images(0.1)
    assert robot == robot_
    assert triangles < 0.25 * triangles0
    on0, on = np.isin(label0, robot), np.isin(label, robot)
    assert on0.sum() > 5000  # the arm is in the static camera's view at home
    # Every robot pixel still carries its own body's label, and the silhouette is the same
    # to its edge pixels.
    assert (label[on & on0] == label0[on & on0]).mean() > 0.99
    assert (on & on0).sum() / (on | on0).sum() > 0.99
    # Depth on the arm: the same surface, but at depth steps between its links.
    both = on & on0
    assert (np.abs(depth[both] - depth0[both]) < 2e-3).mean() > 0.95
    # Off the arm, the image is the same.
    off = ~(on | on0)
    assert (label[off] == label0[off]).all()


def test_a_camera_mesh_fraction_out_of_range_is_refused():
    with pytest.raises(ScenarioError, match="robot_camera_mesh_fraction"):
        load_scenario("microwave", scenario_text="{robot_camera_mesh_fraction: 0.0}")
