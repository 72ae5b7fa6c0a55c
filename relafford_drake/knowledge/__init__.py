"""Semantic topology generation (RelAfford6D §3.1): knowledge base K, retrieval, reasoners.

Public API::

    resolve_topology("open the microwave door")      # -> [Topology(...)]
    load_knowledge_base().by_category("microwave")  # -> [KinematicRelation, ...]
    resolve_topology("stack the red cube on the green one")  # object-level: [Topology(cube...)]
    task_of(topology)                               # -> "stack_cube" (None if articulated)
"""

from __future__ import annotations

from relafford_drake.graph import Topology
from relafford_drake.knowledge.kb import (
    Category,
    KnowledgeBase,
    RelationEntry,
    load_knowledge_base,
    parse_knowledge_base,
)
from relafford_drake.knowledge.reasoners import (
    DEFAULT_REASONER,
    REASONERS,
    get_reasoner,
    reasoner_key,
)
from relafford_drake.knowledge.rigid_tasks import (
    RIGID_RELATIONS,
    RIGID_TASKS,
    parse_rigid_instruction,
    task_of,
)

__all__ = [
    "DEFAULT_REASONER",
    "REASONERS",
    "RIGID_RELATIONS",
    "RIGID_TASKS",
    "Category",
    "KnowledgeBase",
    "RelationEntry",
    "get_reasoner",
    "load_knowledge_base",
    "parse_knowledge_base",
    "parse_rigid_instruction",
    "resolve_topology",
    "task_of",
]


def resolve_topology(
    instruction: str, reasoner: str | None = None, *, category: str | None = None
) -> list[Topology]:
    """The ordered topologies (one per step) that ``instruction`` asks for.

    ``reasoner`` names one of :data:`REASONERS` (``None``: the default, or the
    ``RELAFFORD_REASONER`` environment variable). ``category`` optionally names the object in
    the scene, used when the instruction names only a part ("open the door"). Raises
    :class:`~relafford_drake.errors.InstructionError` (with the nearest candidates) for empty,
    overlong, non-manipulation or unmatchable instructions and below the confidence threshold.

    An instruction that names a cube or block (or ``category="cube"``) is object-level: it
    resolves, for every reasoner, to the one rigid-task topology of
    :func:`~relafford_drake.knowledge.rigid_tasks.parse_rigid_instruction` (pick, stack or
    push the cube) before any articulated reasoner runs; anything else goes to the reasoner.
    """
    reasoner_key(reasoner)  # an unknown reasoner is an error for rigid instructions too
    rigid = parse_rigid_instruction(instruction, category=category)
    if rigid is not None:
        return [rigid]
    return get_reasoner(reasoner).resolve(instruction, category=category)
