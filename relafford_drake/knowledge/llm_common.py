"""What the LLM reasoners share: candidate retrieval, the prompt, the answer schema.

The LLM sees one step of the instruction and the top-k relations retrieved from K, and answers
``{"candidate": i, "direction": "open"|"close"}``; the answer is parsed as JSON data, checked
against :data:`ANSWER_SCHEMA` and the candidate count, never evaluated. The joint target comes
from the numbers in the instruction (parse.py), not from the model.
"""

from __future__ import annotations

from dataclasses import dataclass

from relafford_drake.errors import InstructionError
from relafford_drake.knowledge.kb import RelationEntry
from relafford_drake.knowledge.parse import Step, is_request, parse_instruction

TOP_K = 5
MIN_RETRIEVAL_SCORE = 0.35

ANSWER_SCHEMA = {
    "type": "object",
    "properties": {
        "candidate": {"type": "integer", "minimum": 1, "maximum": TOP_K},
        "direction": {"enum": ["open", "close"]},
    },
    "required": ["candidate", "direction"],
    "additionalProperties": False,
}

SYSTEM_PROMPT = (
    "You control a robot arm. Given an instruction and numbered candidate object parts, "
    "choose the candidate the instruction refers to and whether it opens or closes it. "
    "Answer only with JSON."
)


@dataclass
class StepQuery:
    step: Step
    query: str
    candidates: list[RelationEntry]
    scores: list[float]


def candidate_line(i: int, e: RelationEntry) -> str:
    r = e.relation
    return f"{i}. {r.primary} of the {r.category} ({r.action.value}, {r.joint.value} joint)"


def user_prompt(q: StepQuery) -> str:
    lines = [f"Instruction: {q.step.raw}", "Candidates:"]
    lines += [candidate_line(i, e) for i, e in enumerate(q.candidates, 1)]
    lines.append("Which candidate, and open or close?")
    return "\n".join(lines)


def step_queries(instruction: str, retriever, k: int = TOP_K) -> list[StepQuery]:
    """Parsed steps with their retrieved candidates (the previous step's object carries over to
    a step that names none: "open the fridge and then close it")."""
    from relafford_drake.knowledge.rules import find_object, lexicon, nearest_candidates

    steps = parse_instruction(instruction)
    lex = lexicon(retriever.kb)
    out: list[StepQuery] = []
    prev_obj_text = ""
    for step in steps:
        if step.negated:
            continue
        obj = find_object(lex, step)
        if not is_request(step):
            if obj.empty:
                continue
        query = step.text
        if obj.empty and prev_obj_text:
            query = f"{step.text} {prev_obj_text}"
        hits = retriever.search(query, k=k)
        if hits[0].score < MIN_RETRIEVAL_SCORE:
            raise InstructionError(
                f"no relation of the knowledge base matches {step.raw!r} "
                f"(best similarity {hits[0].score:.2f} < {MIN_RETRIEVAL_SCORE})",
                tuple(h.entry.describe() for h in hits[:3]),
            )
        out.append(StepQuery(step, query, [h.entry for h in hits], [h.score for h in hits]))
        if not obj.empty:
            prev_obj_text = " ".join(step.tokens[m.start] for m in obj.categories) or step.text
    if not out or not any(is_request(q.step) for q in out):
        raise InstructionError(
            f"{instruction.strip()[:80]!r} is not a request to open, close, turn, pull or press "
            "a part",
            nearest_candidates(instruction),
        )
    return [q for q in out if is_request(q.step)]
