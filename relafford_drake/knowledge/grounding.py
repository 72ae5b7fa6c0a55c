"""Topology hypotheses: the relations K allows for an instruction, for perception to decide.

The reasoner reads only the instruction, so "pull out the drawer" guesses the knowledge base's
default drawer category (a cabinet), and "open the window" the default window relation (a
casement). A robot has no list of the scene's part names to choose between them, so the
topology comes from the instruction and K alone, and the relations K also allows are kept as
hypotheses (:func:`topology_hypotheses`): first the same category's other relations of the
same action, then, when the instruction does not name its category outright, other
categories' relations with the same primary part and action. Perception tries them in order
when the first one's parts are not seen (systems/perception_system.py), and the motion of
the held part decides between those it cannot tell apart (the replanner's axis hypotheses).
An instruction that names an object ("open the fridge") is never moved to another object
(the microwave in front of the robot): it fails perception with a named reason instead.

:func:`ground_topology` answers the same question from a resolver of part names: it is for
evaluation tools that hold the oracle's vocabulary (bench/), never for the pipeline.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import replace

from relafford_drake.graph import Action, Direction, Topology

# A part resolver: the segmenter's name for ``part`` in this scene, or None.
Resolver = Callable[[str], "str | None"]


def _words(text: str) -> set[str]:
    return set(re.findall(r"[a-z]+", text.lower()))


def _names_category(instruction: str, category) -> bool:
    words = _words(instruction)
    names = (category.name, category.partnet, *category.synonyms)
    return any(_words(name) and _words(name) <= words for name in names)


def _found(resolve: Resolver, topology_or_relation) -> bool:
    return bool(resolve(topology_or_relation.primary) and resolve(topology_or_relation.anchor))


def _as_topology(topology: Topology, r) -> Topology:
    """``topology`` acting on relation ``r`` instead (same sense, ``r``'s default magnitude)."""
    magnitude = abs(r.open_target - r.close_target)
    return replace(
        topology,
        category=r.category,
        primary=r.primary,
        anchor=r.anchor,
        action=r.action,
        joint=r.joint,
        axis_rule=r.axis_rule,
        hinge=r.hinge,
        q_target=round(magnitude if topology.direction is Direction.OPEN else -magnitude, 6),
        source=f"{topology.source}+hypothesis",
    )


def topology_hypotheses(
    topology: Topology, instruction: str, kb=None, limit: int = 8
) -> tuple[Topology, ...]:
    """The other relations K allows for ``instruction`` besides ``topology``, most likely
    first (see the module docstring): the same category's relations (those of the same
    action, then of the same joint type, first), then, unless the instruction names its
    category, other
    categories' relations with the same primary part and action. Pressing a button is never a
    stand-in for opening something. At most ``limit``."""
    if kb is None:
        from relafford_drake.knowledge.kb import load_knowledge_base

        kb = load_knowledge_base()
    try:
        own = kb.category(topology.category)
    except KeyError:
        return ()

    def admissible(r) -> bool:
        return r.action is not Action.PRESS or topology.action is Action.PRESS

    seen = {(topology.category, topology.primary, topology.anchor)}
    out: list[Topology] = []

    def add(relations) -> None:
        for r in relations:
            key = (r.category, r.primary, r.anchor)
            if key not in seen and admissible(r):
                seen.add(key)
                out.append(_as_topology(topology, r))

    same = [e.relation for e in own.entries]
    add(
        sorted(same, key=lambda r: (r.action is not topology.action, r.joint is not topology.joint))
    )
    if not _names_category(instruction, own):
        primary_words = _words(topology.primary)
        add(
            e.relation
            for c in kb.categories.values()
            if c is not own
            for e in c.entries
            if e.relation.action is topology.action and _words(e.relation.primary) == primary_words
        )
    return tuple(out[:limit])


def ground_topology(topology: Topology, instruction: str, resolve: Resolver, kb=None) -> Topology:
    """``topology`` if the segmenter finds both its parts, else the nearest relation whose
    parts it finds (same direction, the relation's default magnitude); unchanged when none
    fits, so that perception fails with the missing part named."""
    if _found(resolve, topology):
        return topology
    if kb is None:
        from relafford_drake.knowledge.kb import load_knowledge_base

        kb = load_knowledge_base()
    try:
        own = kb.category(topology.category)
    except KeyError:
        return topology
    categories = [own]
    if not _names_category(instruction, own):
        # Other categories, most of whose parts the scene has first.
        def score(c):
            parts = {p for e in c.entries for p in (e.relation.primary, e.relation.anchor)}
            return sum(bool(resolve(p)) for p in parts) / max(len(parts), 1)

        others = sorted((c for c in kb.categories.values() if c is not own), key=score)
        categories += [c for c in reversed(others) if score(c) > 0]
    for category in categories:
        fits = [e.relation for e in category.entries if _found(resolve, e.relation)]
        if not fits:
            continue
        # Prefer the asked action, then a relation of the same joint type, then the default;
        # pressing a button is never a stand-in for opening something.
        fits = [r for r in fits if r.action is not Action.PRESS or topology.action is Action.PRESS]
        if not fits:
            continue
        r = min(
            fits, key=lambda r: (r.action is not topology.action, r.joint is not topology.joint)
        )
        return replace(_as_topology(topology, r), source=f"{topology.source}+grounded")
    return topology
