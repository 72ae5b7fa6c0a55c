"""The project's on-disk cache: ``$RELAFFORD_CACHE_DIR``, else ``~/.cache/relafford_drake``.

What lives there is derived data that is safe to delete: sentence-embedding tables of the
knowledge base (``knowledge/retrieval.py``), convex decompositions of real objects' meshes
(``scenes/convex.py``) and the decimated robot meshes the cameras render
(``scenes/render_meshes.py``).
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_dir() -> Path:
    d = os.environ.get("RELAFFORD_CACHE_DIR")
    return Path(d) if d else Path.home() / ".cache" / "relafford_drake"
