"""Convex decomposition of real objects' meshes (scenes/convex.py): pieces, shrink, cache."""

import numpy as np
import trimesh

from relafford_drake.scenes.convex import MeshInstance, convex_pieces, shrink_convex


def _l_shape(path):
    """An L of two boxes (concave: one hull would fill the corner)."""
    a = trimesh.creation.box(extents=(0.4, 0.1, 0.1))
    a.apply_translation((0.2, 0.05, 0.05))
    b = trimesh.creation.box(extents=(0.1, 0.4, 0.1))
    b.apply_translation((0.05, 0.2, 0.05))
    trimesh.util.concatenate([a, b]).export(path)
    return path


def test_shrink_convex_moves_every_face_in():
    cube = trimesh.creation.box(extents=(1.0, 1.0, 1.0)).vertices
    inner = shrink_convex(cube, 0.1)
    assert np.allclose(inner.min(axis=0), -0.4) and np.allclose(inner.max(axis=0), 0.4)
    thin = trimesh.creation.box(extents=(1.0, 1.0, 0.02)).vertices
    assert np.ptp(shrink_convex(thin, 0.1)[:, 2]) > 0.0  # a thin plate keeps some thickness


def test_concave_mesh_is_split_fitted_and_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("RELAFFORD_CACHE_DIR", str(tmp_path / "cache"))
    mesh = _l_shape(tmp_path / "l.obj")
    X = np.eye(4)
    X[:3, 3] = (1.0, 0.0, 0.0)
    inst = [MeshInstance(mesh, (2.0, 2.0, 2.0), X)]
    pieces = convex_pieces(inst)
    assert len(pieces) >= 2
    verts = np.vstack([trimesh.load(p).vertices for p in pieces])
    # Placed (×2, +1 m in x) and fitted to the mesh's own box within 3 mm after the shrink.
    assert np.allclose(verts.min(axis=0), (1.0, 0.0, 0.0), atol=3e-3)
    assert np.allclose(verts.max(axis=0), (1.8, 0.8, 0.2), atol=3e-3)
    # The corner's empty quadrant is not filled.
    assert not any(trimesh.load(p).convex_hull.contains([[1.5, 0.5, 0.1]])[0] for p in pieces)

    from relafford_drake.scenes import convex

    calls = []
    real = convex._decompose
    monkeypatch.setattr(convex, "_decompose", lambda *a, **k: calls.append(1) or real(*a, **k))
    assert convex_pieces(inst) == pieces  # read back from the cache
    assert calls == []
    convex_pieces([MeshInstance(mesh, (1.0, 1.0, 1.0), X)])  # another scale is another key
    assert calls == [1]


def test_a_decomposition_past_its_budget_falls_back_to_one_hull_per_mesh(
    tmp_path, monkeypatch, caplog
):
    from relafford_drake.scenes import convex

    monkeypatch.setenv("RELAFFORD_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(convex, "FINE_BUDGET", 0.0)
    monkeypatch.setattr(convex, "COARSE_BUDGET", 0.0)
    mesh = _l_shape(tmp_path / "l.obj")
    pieces = convex_pieces([MeshInstance(mesh, (1.0, 1.0, 1.0), np.eye(4))])
    assert len(pieces) == 1  # the L's hull: what the loader did before decomposition
    assert "coarser" in caplog.text and "one convex hull per visual mesh" in caplog.text
