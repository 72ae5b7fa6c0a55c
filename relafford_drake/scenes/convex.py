"""Collision geometry for real objects' meshes: approximate convex decomposition, cached on disk.

One convex hull per visual mesh swallows whatever a concave part holds (a cabinet body's hull
fills its drawers' openings), so the drawer–body pair then overlaps at the start and has to be
collision-filtered, after which a drawer can pass through its own body. Instead each link's
meshes, merged in the link frame, are split into convex pieces with CoACD (Wei et al., SIGGRAPH
2022; the ``coacd`` wheel), as ManiSkill does for PartNet-Mobility. Each piece becomes one
``<collision>`` mesh that Drake treats as convex (``drake:declare_convex``).

Decomposition takes seconds to a minute per object, so the pieces are cached as OBJ files under
``cache_dir()/coacd/<key>/``, the key a SHA-256 of the meshes' bytes, their scale and pose in
the link, and the :class:`DecompositionConfig`: the second load reads them back. Mesh I/O is
trimesh's.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import tempfile
from dataclasses import astuple, dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from relafford_drake.cache import cache_dir
from relafford_drake.errors import ModelLoadError
from relafford_drake.progress import note

log = logging.getLogger(__name__)

_KEY_VERSION = "v1"


@dataclass(frozen=True)
class DecompositionConfig:
    """CoACD's parameters (its names). The defaults trade a few cm of hull bulge on large
    concave bodies for a decomposition of a PartNet-Mobility object in ~5–30 s on one core:
    ``threshold`` is the concavity allowed per piece (fraction of the mesh's size; CoACD's
    default is 0.05), ``max_convex_hull`` caps the pieces per link."""

    threshold: float = 0.08
    max_convex_hull: int = 24
    preprocess_resolution: int = 30
    resolution: int = 1000
    mcts_iterations: int = 60
    mcts_nodes: int = 12
    seed: int = 0


# When the decomposition of a link takes longer than its budget (s; a toilet's 38k-face body
# took 16 min at the defaults on a loaded 2-core machine), it is stopped and redone coarser;
# past that budget too, each visual mesh gets one convex hull (the loader's old behaviour).
# The result is cached either way, with a warning: a faster machine may keep a finer one.
FINE_BUDGET = 60.0
COARSE = DecompositionConfig(
    threshold=0.15, max_convex_hull=16, preprocess_resolution=20, mcts_iterations=20, mcts_nodes=8
)
COARSE_BUDGET = 120.0


@dataclass(frozen=True)
class MeshInstance:
    """A mesh file placed in a link: vertices_L = X_LM · (scale ⊙ vertices_file)."""

    path: Path
    scale: tuple[float, float, float]
    X_LM: np.ndarray  # 4×4

    def key(self) -> bytes:
        return (
            _file_digest(self.path)
            + np.asarray(self.scale, float).round(9).tobytes()
            + np.asarray(self.X_LM, float).round(9).tobytes()
        )


@lru_cache(maxsize=4096)
def _file_digest(path: Path) -> bytes:
    return hashlib.sha256(Path(path).read_bytes()).digest()


@lru_cache(maxsize=4096)
def _load(path: Path):
    import trimesh

    try:
        mesh = trimesh.load(path, force="mesh", process=False, skip_materials=True)
    except Exception as e:  # trimesh raises many kinds on a bad file
        raise ModelLoadError(f"cannot read mesh {str(path)!r}: {e}") from e
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.vertices) == 0:
        raise ModelLoadError(f"mesh {str(path)!r} has no vertices")
    return mesh


def mesh_vertices(path: Path) -> np.ndarray:
    """The vertices of a mesh file (read once per process)."""
    return np.asarray(_load(Path(path)).vertices, float)


def _placed(instances: list[MeshInstance]):
    import trimesh

    meshes = []
    for m in instances:
        mesh = _load(Path(m.path)).copy()
        mesh.vertices = np.asarray(mesh.vertices) * np.asarray(m.scale, float)
        mesh.apply_transform(m.X_LM)
        meshes.append(mesh)
    return trimesh.util.concatenate(meshes)


def convex_pieces(
    instances: list[MeshInstance], config: DecompositionConfig | None = None
) -> list[Path]:
    """OBJ files of the convex pieces of the merged meshes, in the link frame (cached)."""
    config = config or DecompositionConfig()
    h = hashlib.sha256(_KEY_VERSION.encode() + repr(astuple(config)).encode())
    for m in sorted(instances, key=lambda m: str(m.path)):
        h.update(m.key())
    folder = cache_dir() / "coacd" / h.hexdigest()[:32]
    if folder.is_dir():
        pieces = sorted(folder.glob("piece_*.obj"))
        if pieces:
            return pieces
    mesh = _placed(instances)
    V, F = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    note(
        "decomposing %s into convex pieces with CoACD (up to a minute; once, then cached)",
        ", ".join(sorted({m.path.name for m in instances})),
    )
    parts = _decompose(V, F, config, FINE_BUDGET)
    if parts is None:
        log.warning("CoACD ran past %.0f s on %s; decomposing coarser", FINE_BUDGET, folder.name)
        parts = _decompose(V, F, COARSE, COARSE_BUDGET)
    if parts is None:
        log.warning("CoACD ran past its budget again; one convex hull per visual mesh")
        parts = [np.asarray(_placed([m]).vertices) for m in instances]
    parts = [np.asarray(v) for v in parts if len(v) >= 4]
    if not parts:
        parts = [np.asarray(mesh.vertices)]
    # CoACD remeshes a non-manifold input (every PartNet mesh) on a voxel grid, which grows
    # the surface by about half a voxel all round (~1 % of the link's size: 9 mm on a 0.8 m
    # door). Measure that growth at the bounding box and take it back off every piece.
    grown = np.vstack(parts)
    lo, hi = np.asarray(mesh.bounds)
    bulge = np.concatenate([grown.max(axis=0) - hi, lo - grown.min(axis=0)])
    d = max(float(np.median(bulge)), 0.0)
    return _write(folder, [shrink_convex(v, d) for v in parts])


def _run_coacd(V: np.ndarray, F: np.ndarray, config: DecompositionConfig) -> list[np.ndarray]:
    import coacd

    coacd.set_log_level("error")
    try:
        parts = coacd.run_coacd(
            coacd.Mesh(V, F),
            threshold=config.threshold,
            max_convex_hull=config.max_convex_hull,
            preprocess_resolution=config.preprocess_resolution,
            resolution=config.resolution,
            mcts_iterations=config.mcts_iterations,
            mcts_nodes=config.mcts_nodes,
            seed=config.seed,
        )
    except Exception as e:  # a degenerate mesh: keep the hull of the whole link
        log.warning("CoACD failed (%s); using one convex hull for the link", e)
        return [V]
    return [np.asarray(v) for v, _ in parts]


def _coacd_child(conn, V, F, config) -> None:
    conn.send(_run_coacd(V, F, config))
    conn.close()


def _decompose(V, F, config: DecompositionConfig, budget: float) -> list[np.ndarray] | None:
    """CoACD's pieces (vertex arrays), computed in a child process stopped after ``budget``
    seconds (None then). In a process that may not have children (a daemonic pool worker) it
    runs here, unbounded."""
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    receive, send = context.Pipe(duplex=False)
    process = context.Process(target=_coacd_child, args=(send, V, F, config), daemon=True)
    try:
        process.start()
    except AssertionError:  # "daemonic processes are not allowed to have children"
        return _run_coacd(V, F, config)
    send.close()
    try:
        return receive.recv() if receive.poll(budget) else None
    except EOFError:  # the child died (CoACD crashed on the mesh)
        log.warning("CoACD's process died; using one convex hull for the link")
        return [V]
    finally:
        if process.is_alive():
            process.terminate()
        process.join()
        receive.close()


def shrink_convex(vertices: np.ndarray, d: float) -> np.ndarray:
    """Vertices of the convex hull of ``vertices`` with every face moved inward by ``d`` (less
    where the piece is thinner than that: it keeps at least a tenth of its inner radius)."""
    from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

    if d <= 0.0:
        return vertices
    try:
        hull = ConvexHull(vertices)
        A = hull.equations  # n·x + c <= 0 inside, |n| = 1
        centre = vertices[hull.vertices].mean(axis=0)
        depth = float(-(A[:, :3] @ centre + A[:, 3]).max())  # the centre's distance to the hull
        d = min(d, 0.9 * depth)
        if d <= 0.0:
            return vertices
        inner = HalfspaceIntersection(A + np.r_[0.0, 0.0, 0.0, d], centre)
    except (QhullError, ValueError):  # flat or degenerate piece: keep it as it is
        return vertices
    return inner.intersections


def _write(folder: Path, parts) -> list[Path]:
    """Write the pieces to a temporary folder, then rename it into place (atomic: a killed run
    leaves no half-written entry; two processes racing both end with a complete one)."""
    import trimesh

    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    for k, v in enumerate(parts):
        trimesh.Trimesh(v).convex_hull.export(tmp / f"piece_{k:03d}.obj")
    try:
        os.replace(tmp, folder)
    except OSError:  # another process wrote it first
        shutil.rmtree(tmp, ignore_errors=True)
    return sorted(folder.glob("piece_*.obj"))
