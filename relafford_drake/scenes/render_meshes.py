"""Lighter camera meshes for the robot: its visual meshes, decimated, in the perception role only.

The Panda's visual meshes (``pybullet_data``) hold about 100k triangles. RenderEngineVtk, in
software OpenGL on a machine without a GPU, spent 9 of the 14 ms of each 640×480 depth or label
render of the static camera on them (``bench.profile`` figures; the robot's perception role
removed, a render took 5 ms). The robot is in the pipeline's images only as what hides the
object and as the hand the tracker leaves out, so the cameras see a quadric-decimated copy
(Open3D's ``simplify_quadric_decimation``), one mesh per material colour so the colour image
keeps the arm's white, grey and blue, while Meshcat (the illustration role) keeps the full
meshes. The copies stay within about a millimetre of the original surface
(``test_render_meshes.py`` measures it).

Each decimated copy is cached as OBJ files under ``cache_dir()/render_meshes/<key>/``, the key a
SHA-256 of the mesh's bytes and the kept fraction; the second load reads them back. Mesh I/O is
trimesh's.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import GeometryInstance, Mesh, PerceptionProperties, RenderLabel, Rgba, Role
from pydrake.math import RigidTransform

from relafford_drake.cache import cache_dir
from relafford_drake.errors import ModelLoadError
from relafford_drake.progress import note

# Meshes with fewer triangles than this are left as they are (a finger, a collision hull).
MIN_FACES = 2000
# A material group with fewer triangles than this is kept whole (decimating a small face or
# a label decal gains nothing and can lose it).
MIN_GROUP_FACES = 300
# A decimated mesh keeps at least this many triangles (the hand, 7k triangles, is kept at a
# fifth: at a tenth its surface moved up to 4 mm).
MIN_KEPT_FACES = 1500
# Bump when the decimation changes, so old cache entries are not read.
_VERSION = "3"


@dataclass(frozen=True)
class MeshPart:
    """One decimated piece of a mesh: its OBJ file and its material's diffuse colour."""

    path: Path
    rgba: tuple[float, float, float, float]
    faces: int


@functools.lru_cache(maxsize=256)
def face_count(path: Path) -> int:
    """Triangles in an OBJ file, counted from its ``f`` lines (a polygon of n sides is n-2);
    read once per process (every station build asks for each of the robot's meshes)."""
    n = 0
    with open(path, "rb") as f:
        for line in f:
            if line.startswith(b"f "):
                n += len(line.split()) - 3
    return n


def _groups_by_colour(path: Path):
    """The mesh's triangles merged per material colour: ``[(rgba, trimesh.Trimesh)]``."""
    import trimesh

    try:
        scene = trimesh.load(path, force="scene", process=False)
    except Exception as e:  # trimesh raises many kinds on a bad file
        raise ModelLoadError(f"cannot read mesh {str(path)!r}: {e}") from e
    by_colour: dict[tuple, list] = {}
    for geometry in scene.dump():
        material = getattr(geometry.visual, "material", None)
        diffuse = getattr(material, "diffuse", None)
        if diffuse is None:
            diffuse = getattr(material, "baseColorFactor", None)
        rgba = tuple(np.asarray(diffuse if diffuse is not None else (255,) * 4, float) / 255.0)
        by_colour.setdefault(rgba, []).append(geometry)
    groups = []
    for rgba, meshes in sorted(by_colour.items()):
        merged = trimesh.util.concatenate(meshes) if len(meshes) > 1 else meshes[0].copy()
        merged.merge_vertices()
        groups.append((rgba, merged))
    return groups


def _decimate(mesh, fraction: float):
    """``mesh`` (trimesh) with about ``fraction`` of its triangles, by quadric decimation."""
    import open3d as o3d
    import trimesh

    if len(mesh.faces) < MIN_GROUP_FACES:
        return mesh
    o3d_mesh = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(np.asarray(mesh.vertices, float)),
        o3d.utility.Vector3iVector(np.asarray(mesh.faces, np.int32)),
    )
    target = max(MIN_GROUP_FACES // 2, int(len(mesh.faces) * fraction))
    light = o3d_mesh.simplify_quadric_decimation(target_number_of_triangles=target)
    light = trimesh.Trimesh(np.asarray(light.vertices), np.asarray(light.triangles), process=False)
    # Decimation can leave a face wound against its neighbours; then flat normals (each face its
    # own vertices), so no averaged normal turns a patch dark in the colour image.
    trimesh.repair.fix_winding(light)
    light.unmerge_vertices()
    return light


@functools.lru_cache(maxsize=256)
def _mesh_digest(path: Path) -> bytes:
    """SHA-256 of a mesh file's bytes, read once per process."""
    return hashlib.sha256(Path(path).read_bytes()).digest()


def _cache_folder(path: Path, fraction: float) -> Path:
    key = hashlib.sha256(_mesh_digest(Path(path)))
    key.update(f"{fraction:.6f}/{_VERSION}".encode())
    return cache_dir() / "render_meshes" / key.hexdigest()[:32]


def decimated_parts(path: Path, fraction: float) -> list[MeshPart]:
    """The mesh at ``path`` decimated to about ``fraction`` of its triangles, one part per
    material colour; computed once, then read from the cache."""
    path = Path(path)
    folder = _cache_folder(path, fraction)
    if not (folder / "parts.json").exists():
        _write_parts(path, fraction, folder)
    rows = json.loads((folder / "parts.json").read_text())
    return [MeshPart(folder / r["file"], tuple(r["rgba"]), r["faces"]) for r in rows]


def _write_parts(path: Path, fraction: float, folder: Path) -> None:
    """Decimate into a fresh folder beside ``folder``, then rename it into place: a process
    that reads the cache never sees a half-written entry (benchmark workers build at once)."""
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=folder.parent, prefix=".building-"))
    rows = []
    kept = min(1.0, max(fraction, MIN_KEPT_FACES / max(face_count(path), 1)))
    for k, (rgba, mesh) in enumerate(_groups_by_colour(path)):
        light = _decimate(mesh, kept)
        name = f"part_{k}.obj"
        light.export(tmp / name, file_type="obj", include_normals=True, include_texture=False)
        rows.append({"file": name, "rgba": list(rgba), "faces": int(len(light.faces))})
    (tmp / "parts.json").write_text(json.dumps(rows))
    try:
        os.rename(tmp, folder)
    except OSError:  # another process put the same entry there first
        shutil.rmtree(tmp, ignore_errors=True)


def lighten_perception_meshes(plant, scene_graph, instances, fraction: float) -> int:
    """Give the cameras decimated copies of the large visual meshes of ``instances``' bodies.

    Before ``plant.Finalize()``: each visual ``Mesh`` of at least :data:`MIN_FACES` triangles
    loses its perception role, and its decimated parts are registered in the perception role
    only, at the same pose and scale and with the same render label (so the label image still
    names the body). ``fraction`` of 1.0 or more changes nothing. Returns how many meshes were
    replaced.
    """
    if fraction >= 1.0:
        return 0
    inspector = scene_graph.model_inspector()
    large = []
    for instance in instances:
        for index in plant.GetBodyIndices(instance):
            body = plant.get_body(index)
            for gid in plant.GetVisualGeometriesForBody(body):
                shape = inspector.GetShape(gid)
                if not isinstance(shape, Mesh) or inspector.GetPerceptionProperties(gid) is None:
                    continue
                mesh_path = Path(shape.source().path())
                if mesh_path.suffix.lower() == ".obj" and face_count(mesh_path) >= MIN_FACES:
                    large.append((body, gid, shape, mesh_path))
    building = [m for *_, m in large if not (_cache_folder(m, fraction) / "parts.json").exists()]
    if building:
        note("decimating %d of the robot's meshes for the cameras (once; cached)", len(building))
    source = plant.get_source_id()
    for replaced, (body, gid, shape, mesh_path) in enumerate(large):
        # Copies: the inspector returns references into the geometry's data, and the
        # properties are destroyed with the role.
        X_BG = RigidTransform(inspector.GetPoseInFrame(gid))
        original = inspector.GetPerceptionProperties(gid)
        label = RenderLabel(int(original.GetProperty("label", "id")))
        scale = np.array(shape.scale3())
        scene_graph.RemoveRole(source, gid, Role.kPerception)
        for k, part in enumerate(decimated_parts(mesh_path, fraction)):
            instance_k = GeometryInstance(
                X_BG, Mesh(str(part.path), scale), f"camera_mesh_{replaced}_{k}"
            )
            props = PerceptionProperties()
            props.AddProperty("label", "id", label)
            props.AddProperty("phong", "diffuse", Rgba(*part.rgba))
            instance_k.set_perception_properties(props)
            plant.RegisterVisualGeometry(body, instance_k)
    return len(large)
