"""Deterministic reasoner: category, part and verb words of K, numbers and units.

Each step of the instruction is matched against the phrases of the knowledge base (category
names, PartNet names, synonyms; the part words of every relation) with longest-match and
light stemming (and a conservative typo correction), then the relations of the mentioned
category are scored by part match, verb/action compatibility and their rank in K (the first
relation of a category is what "open the X" means). A part named without its object ("open the
drawer") picks the category with the largest PartNet-Mobility prior among those that have the
part; its confidence is that prior's share, so an ambiguous "press the button" falls below the
threshold and becomes an :class:`InstructionError` listing the candidates.
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass
from functools import lru_cache

from relafford_drake.errors import InstructionError
from relafford_drake.graph import Action, JointType, Topology
from relafford_drake.knowledge.kb import KnowledgeBase, RelationEntry
from relafford_drake.knowledge.parse import (
    _VERB_FORMS,
    Step,
    is_request,
    masked,
    parse_instruction,
)
from relafford_drake.knowledge.targets import make_topology

CONFIDENCE_THRESHOLD = 0.4

_DISTRACTOR_PREP = re.compile(
    r"\b(next to|beside|besides|near|nearby|behind|under|underneath|below|beneath|above|over|"
    r"left of|right of|front of|close to|by|past|instead of|rather than|not|except|"
    r"on top of|across from|opposite|away from|than)\s+((the|a|an|that|this|my|your|our)\s+)?"
    r"(\w+\s+)?$"
)
_STOP = {
    "the", "a", "an", "of", "to", "on", "in", "at", "it", "and", "or", "that", "this", "with",
    "its", "is", "my", "your", "our", "for", "from", "up", "down", "out", "off", "all", "way",
    "by", "into", "onto", "there", "here", "so", "as", "be", "one", "until", "till",
}  # fmt: skip


def stem(token: str) -> str:
    if len(token) > 3 and token.endswith("es") and token[:-2].endswith(("sh", "ch", "x", "ss")):
        return token[:-2]
    if len(token) > 3 and token.endswith("s") and not token.endswith("ss"):
        return token[:-1]
    return token


def _phrase(text: str) -> tuple[str, ...]:
    return tuple(stem(t) for t in text.replace("-", " ").split())


@dataclass(frozen=True)
class Mention:
    start: int
    end: int
    key: str  # category name or relation id
    distractor: bool = False

    @property
    def length(self) -> int:
        return self.end - self.start


class Lexicon:
    """Phrase index of one knowledge base (built once per file version)."""

    def __init__(self, kb: KnowledgeBase):
        self.kb = kb
        self.cat_phrases: dict[tuple[str, ...], str] = {}
        for c in kb.categories.values():
            for w in (c.name, c.partnet.lower(), *c.synonyms):
                self.cat_phrases.setdefault(_phrase(w), c.name)
        self.part_phrases: dict[tuple[str, ...], list[str]] = {}
        for e in kb.entries:
            for w in e.words:
                self.part_phrases.setdefault(_phrase(w), []).append(e.id)
        self.max_len = max(len(p) for p in [*self.cat_phrases, *self.part_phrases])
        vocab = {t for p in [*self.cat_phrases, *self.part_phrases] for t in p}
        self.vocab = sorted(vocab)
        self.known = vocab | set(_VERB_FORMS) | _STOP

    def correct(self, tokens: list[str]) -> list[str]:
        """Stem tokens; replace an unknown word of ≥ 5 letters by a close K word (typos)."""
        out = []
        for t in tokens:
            s = stem(t)
            if s not in self.known and t not in self.known and len(t) >= 5 and t.isalpha():
                m = difflib.get_close_matches(s, self.vocab, n=1, cutoff=0.84)
                if m:
                    s = m[0]
            out.append(s)
        return out

    def find(self, tokens: list[str], table: dict) -> list[tuple[int, int, tuple[str, ...]]]:
        hits = []
        n = len(tokens)
        for i in range(n):
            for L in range(min(self.max_len, n - i), 0, -1):
                p = tuple(tokens[i : i + L])
                if p in table:
                    hits.append((i, i + L, p))
        return hits


@lru_cache(maxsize=4)
def _lexicon_for(kb_id: str, kb: KnowledgeBase) -> Lexicon:
    return Lexicon(kb)


def lexicon(kb: KnowledgeBase) -> Lexicon:
    return _lexicon_for(kb.sha256, kb)


def _longest_only(hits: list[Mention]) -> list[Mention]:
    """Drop mentions strictly inside a longer one."""
    keep = []
    for h in hits:
        if not any(o.start <= h.start and h.end <= o.end and o.length > h.length for o in hits):
            keep.append(h)
    return keep


@dataclass
class StepObject:
    """What a step names: categories (in order) and matched part phrases per relation id."""

    categories: list[Mention]
    distractors: list[Mention]
    parts: dict[str, float]  # relation id → longest matched phrase length
    mask: set[int]  # token indices covered by K phrases (excluded from verb cues)

    @property
    def empty(self) -> bool:
        return not self.categories and not self.parts


def find_object(lex: Lexicon, step: Step) -> StepObject:
    tokens = lex.correct(step.tokens)
    text = " ".join(step.tokens)
    # character offsets of tokens, to look back for distractor prepositions
    offsets, pos = [], 0
    for t in step.tokens:
        offsets.append(pos)
        pos += len(t) + 1
    cats = [Mention(s, e, lex.cat_phrases[p]) for s, e, p in lex.find(tokens, lex.cat_phrases)]
    parts = [
        Mention(s, e, rid)
        for s, e, p in lex.find(tokens, lex.part_phrases)
        for rid in lex.part_phrases[p]
        # a lone verb-like word in verb position ("switch off the fan") is the verb
        if not (s == 0 and e == 1 and step.tokens[0] in _VERB_FORMS)
    ]
    cats = _longest_only(cats)
    cats = [
        Mention(m.start, m.end, m.key, bool(_DISTRACTOR_PREP.search(text[: offsets[m.start]])))
        for m in cats
        if not (m.start == 0 and m.length == 1 and step.tokens[0] in _VERB_FORMS)
    ]
    real = [m for m in cats if not m.distractor]
    real_names = {m.key for m in real}
    # A category word that is a part word of another mentioned category is a part ("microwave
    # door" names the microwave's door, not the category door).
    demoted = []
    for m in real:
        for p in parts:
            if p.start <= m.start and m.end <= p.end:
                owner = p.key.split("/")[0]
                if owner != m.key and owner in real_names:
                    demoted.append(m)
                    break
    real = [m for m in real if m not in demoted]
    distractors = [m for m in cats if m.distractor]
    # part matches inside a distractor phrase ("next to the fridge door") do not count
    dist_spans = [(d.start, d.end + 2) for d in distractors]
    best: dict[str, float] = {}
    mask: set[int] = set()
    for m in cats:
        if m.start > 0:
            mask.update(range(m.start, m.end))
    for p in parts:
        if any(s <= p.start < e for s, e in dist_spans):
            continue
        best[p.key] = max(best.get(p.key, 0.0), float(p.length))
        if p.start > 0:
            mask.update(range(p.start, p.end))
    # multi-word part phrases whose words all occur ("the lid of the water tank")
    present = set(tokens)
    for phrase, rids in lex.part_phrases.items():
        if len(phrase) >= 2 and phrase[-1] in present and present.issuperset(phrase):
            for rid in rids:
                if rid.split("/")[0] in real_names or not real_names:
                    best[rid] = max(best.get(rid, 0.0), 0.9 * len(phrase))
    return StepObject(categories=real, distractors=distractors, parts=best, mask=mask)


def _action_score(entry: RelationEntry, step: Step) -> float:
    acts = step.actions
    if not acts:
        return 0.0
    r = entry.relation
    score = 0.0
    if r.action.value in acts:
        score += 4.0
    if "twist" in acts and r.joint is JointType.HELICAL:
        score += 1.0
    if acts <= {"rotate", "twist"} and r.action in (Action.ROTATE, Action.TWIST):
        score += 0.5
    return score


@dataclass
class Choice:
    entry: RelationEntry
    confidence: float
    via: str


def _score_in_category(kb: KnowledgeBase, cat: str, obj: StepObject, step: Step) -> list:
    scored = []
    for e in kb.categories[cat].entries:
        part = obj.parts.get(e.id, 0)
        s = 10.0 * part + _action_score(e, step) - 0.05 * e.rank
        scored.append((s, part, e))
    scored.sort(key=lambda x: -x[0])
    return scored


def choose(
    kb: KnowledgeBase,
    lex: Lexicon,
    step: Step,
    obj: StepObject,
    context: RelationEntry | None,
    hint: str | None,
) -> Choice:
    """The relation a step means, with a confidence in [0, 1]."""
    cats = list(dict.fromkeys(m.key for m in obj.categories))
    if hint and cats and hint not in cats and any(r.startswith(hint + "/") for r in obj.parts):
        # the scene's object owns the named part: "open the door" of the safe in front of us
        cats = [hint, *cats]
    if not cats and hint:
        cats = [hint]
        via_hint = True
    else:
        via_hint = False
    if cats:
        best = None
        for order, cat in enumerate(cats):
            s, part, e = _score_in_category(kb, cat, obj, step)[0]
            s -= 0.5 * order
            if best is None or s > best[0]:
                best = (s, part, e)
        _, part, e = best
        conf = 1.0 if part else 0.85
        if via_hint:
            conf = 0.9 if part else 0.8
        return Choice(e, conf, "category")
    if context is not None and step.has_pronoun:
        return Choice(context, 0.9, "context")
    if context is not None:
        ctx_cat = context.relation.category
        in_ctx = {rid: n for rid, n in obj.parts.items() if rid.startswith(ctx_cat + "/")}
        if in_ctx or not obj.parts:
            if not in_ctx and not obj.parts:
                return Choice(context, 0.9, "context")
            s, part, e = _score_in_category(kb, ctx_cat, obj, step)[0]
            return Choice(e, 0.9, "context")
    if obj.parts:
        longest = max(obj.parts.values())
        by_cat: dict[str, RelationEntry] = {}
        for rid, n in obj.parts.items():
            if n != longest:
                continue
            cat = rid.split("/")[0]
            e = kb.entry_by_id(rid)
            prev = by_cat.get(cat)
            key = (_action_score(e, step), -e.rank)
            if prev is None or key > (_action_score(prev, step), -prev.rank):
                by_cat[cat] = e
        ranked = sorted(
            by_cat.values(),
            key=lambda e: -(kb.categories[e.relation.category].prior
                            * (1.0 + _action_score(e, step))),
        )  # fmt: skip
        total = sum(
            kb.categories[e.relation.category].prior * (1.0 + _action_score(e, step))
            for e in ranked
        )
        top = ranked[0]
        share = kb.categories[top.relation.category].prior * (1.0 + _action_score(top, step))
        return Choice(top, share / total, "part")
    raise LookupError("nothing in K matches")


def nearest_candidates(text: str, k: int = 3) -> tuple[str, ...]:
    """Nearest relations for an error message (embedding retrieval; lexical if unavailable)."""
    from relafford_drake.knowledge.retrieval import get_retriever

    try:
        hits = get_retriever().search(text, k=k)
        return tuple(h.entry.describe() for h in hits)
    except Exception:  # noqa: BLE001 — error messages must not fail on a missing model
        from relafford_drake.knowledge.kb import load_knowledge_base

        kb = load_knowledge_base()
        names = difflib.get_close_matches(text.lower(), list(kb.categories), n=k, cutoff=0.0)
        return tuple(kb.categories[n].default.describe() for n in names)


class RulesReasoner:
    """The deterministic reasoner (``--reasoner rules``)."""

    name = "rules"

    def __init__(self, kb: KnowledgeBase | None = None, threshold: float = CONFIDENCE_THRESHOLD):
        from relafford_drake.knowledge.kb import load_knowledge_base

        self.kb = kb or load_knowledge_base()
        self.lex = lexicon(self.kb)
        self.threshold = threshold

    def resolve(self, instruction: str, category: str | None = None) -> list[Topology]:
        steps = parse_instruction(instruction)
        hint = self.kb.category(category).name if category else None
        objs = [find_object(self.lex, s) for s in steps]
        steps = [masked(s, o.mask) for s, o in zip(steps, objs, strict=True)]
        keep = [i for i, s in enumerate(steps) if not s.negated]
        # fragments with neither a request nor an object ("hey robot") are filler
        keep = [i for i in keep if is_request(steps[i]) or not objs[i].empty]
        if not keep:
            if all(s.negated for s in steps):
                msg = "the instruction only says what not to do"
            else:
                msg = (
                    f"{instruction.strip()[:80]!r} is not a request to open, close, turn, pull "
                    "or press a part"
                )
            raise InstructionError(msg, nearest_candidates(instruction))
        out: list[Topology] = []
        context: RelationEntry | None = None
        prev_step: Step | None = None
        for j, i in enumerate(keep):
            step, obj = steps[i], objs[i]
            if obj.empty and context is None:
                # "open and close the door": borrow the object of the next step
                later = [objs[k] for k in keep[j + 1 :] if not objs[k].empty]
                if later:
                    obj = later[0]
            if not step.verbs and step.direction_strength == 0 and prev_step is not None:
                step = _inherit_verb(step, prev_step)
            try:
                choice = choose(self.kb, self.lex, step, obj, context, hint)
            except LookupError:
                raise InstructionError(
                    f"no articulated object or movable part of the knowledge base is named in "
                    f"{step.raw!r}",
                    nearest_candidates(step.raw),
                ) from None
            if not is_request(step):
                if j + 1 < len(keep):
                    # "grab the fridge handle and pull it open": the object for the next step
                    context = choice.entry
                    continue
                raise InstructionError(
                    f"{step.raw!r} is not a request to open, close, turn, pull or press a part",
                    nearest_candidates(step.raw),
                )
            if choice.confidence < self.threshold:
                raise InstructionError(
                    f"{step.raw!r} is ambiguous (confidence {choice.confidence:.2f} < "
                    f"{self.threshold}); name the object",
                    nearest_candidates(step.raw),
                )
            topo = make_topology(choice.entry, step, self.name, choice.confidence)
            if out and _same_motion(out[-1], topo) and step.quantity is None:
                # "turn the doorknob and open the door" is one motion
                continue
            out.append(topo)
            context = choice.entry
            prev_step = step
        return out


def _same_motion(a: Topology, b: Topology) -> bool:
    return (a.category, a.primary, a.direction) == (b.category, b.primary, b.direction)


def _inherit_verb(step: Step, prev: Step) -> Step:
    """'open the drawer and then the door': the verb of the previous step carries over."""
    return Step(
        text=step.text,
        raw=step.raw,
        tokens=step.tokens,
        verbs=prev.verbs,
        actions=prev.actions,
        direction=prev.direction,
        direction_strength=prev.direction_strength,
        quantity=step.quantity,
        negated=step.negated,
        has_pronoun=step.has_pronoun,
        cue_text=step.cue_text,
    )
