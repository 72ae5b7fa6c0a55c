"""Semantic topology generation (RelAfford6D §3.1): knowledge base K, retrieval, reasoners.

Public API::

    resolve_topology("open the microwave door")      # -> [Topology(...)]
    load_knowledge_base().by_category("microwave")  # -> [KinematicRelation, ...]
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
from relafford_drake.knowledge.reasoners import DEFAULT_REASONER, REASONERS, get_reasoner

__all__ = [
    "DEFAULT_REASONER",
    "REASONERS",
    "Category",
    "KnowledgeBase",
    "RelationEntry",
    "get_reasoner",
    "load_knowledge_base",
    "parse_knowledge_base",
    "resolve_topology",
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
    """
    return get_reasoner(reasoner).resolve(instruction, category=category)
