"""The reasoner interface and registry (``--reasoner rules|smollm|openai``).

A reasoner maps an instruction to an ordered list of :class:`Topology` (one per step) or raises
:class:`InstructionError`. Reasoners are built once per process and cached, so repeated calls
(the TopologySource system, the evaluation) pay the model load only once.
"""

from __future__ import annotations

import os
import threading
from typing import Protocol

from relafford_drake.errors import ReasonerError
from relafford_drake.graph import Topology

DEFAULT_REASONER = "rules"
REASONERS = ("rules", "smollm", "openai", "rules-nok", "smollm-nok")


class Reasoner(Protocol):
    name: str

    def resolve(self, instruction: str, category: str | None = None) -> list[Topology]: ...


_CACHE: dict[str, Reasoner] = {}
_LOCK = threading.Lock()


def default_reasoner_name() -> str:
    return os.environ.get("RELAFFORD_REASONER", DEFAULT_REASONER).strip().lower()


def reasoner_key(name: str | None = None) -> str:
    """The registry key of ``name`` (``None``: the default), checked without building it."""
    key = (name or default_reasoner_name()).strip().lower()
    if key not in REASONERS:
        raise ReasonerError(f"unknown reasoner {name!r}; choose one of {', '.join(REASONERS)}")
    return key


def get_reasoner(name: str | None = None) -> Reasoner:
    """The (cached) reasoner called ``name``; ``None`` gives the default."""
    key = reasoner_key(name)
    with _LOCK:
        r = _CACHE.get(key)
        if r is not None:
            return r
        if key == "rules":
            from relafford_drake.knowledge.rules import RulesReasoner

            r = RulesReasoner()
        elif key == "smollm":
            from relafford_drake.knowledge.smollm import SmolLMReasoner

            r = SmolLMReasoner()
        elif key == "smollm-nok":
            from relafford_drake.knowledge.smollm import SmolLMReasoner

            r = SmolLMReasoner(use_knowledge=False)
        elif key == "openai":
            from relafford_drake.knowledge.openai_reasoner import OpenAIReasoner

            r = OpenAIReasoner()
        elif key == "rules-nok":
            from relafford_drake.knowledge.noknowledge import NoKnowledgeReasoner

            r = NoKnowledgeReasoner()
        else:
            raise ReasonerError(f"unknown reasoner {name!r}; choose one of {', '.join(REASONERS)}")
        _CACHE[key] = r
        return r
