"""Object-level relations of three rigid tasks (ManiSkill3 PickCube, StackCube, PushCube).

The knowledge base K holds 1-DoF joints *inside* an articulated object. These three tasks
relate two separate rigid bodies instead, so their edge is not a joint of K but a target of
the primary relative to the anchor:

==============  ==========  ==========  ==========  ======  ==================================
task            primary     anchor      action      joint   target (primary in the anchor A)
==============  ==========  ==========  ==========  ======  ==================================
``pick_cube``   red cube    goal        ``pick``    fixed   cube centre at the goal point
``stack_cube``  red cube    green cube  ``place``   fixed   cube centre 0.04 m above the anchor
``push_cube``   red cube    goal        ``push``    planar  cube centre over the goal disc (xy)
==============  ==========  ==========  ==========  ======  ==================================

:func:`parse_rigid_instruction` reads an instruction that names a cube or block ("stack the
red cube on the green one", "nudge the block into the goal region") into a
:class:`~relafford_drake.graph.Topology` of category ``cube`` with axis rule ``none``; it
returns ``None`` for anything else (the articulated reasoners take it), and raises
:class:`~relafford_drake.errors.InstructionError` for a cube instruction that asks for none of
the three tasks. :func:`task_of` maps such a topology back to its task name.
``resolve_topology`` runs this parser before every reasoner.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from relafford_drake.errors import InstructionError
from relafford_drake.graph import Action, AxisRule, Direction, JointType, Topology
from relafford_drake.knowledge.parse import (
    _FILLER,
    _NEGATION,
    _make_step,
    check_instruction,
    normalize,
    split_steps,
)

CATEGORY = "cube"
# The cubes of the three tasks are 4 cm (ManiSkill3's half size 0.02 m): stacked, the
# primary's centre sits one cube height above the anchor's.
STACK_HEIGHT = 0.04
COLOURS = ("red", "green")


@dataclass(frozen=True)
class RigidRelation:
    """One object-level relation: the primary rigid body, its anchor and the target edge.

    ``p_AP`` is where the primary's centre should end, in the anchor's frame A (m). For a
    ``FIXED`` edge the whole position counts; for a ``PLANAR`` edge only x and y along the
    support (the table holds z). ``primary`` and ``anchor`` are the canonical part names the
    scenes segment; an instruction may swap the cubes' colours (see
    :func:`parse_rigid_instruction`).
    """

    task: str
    instruction: str  # the canonical instruction of the task
    primary: str
    anchor: str
    action: Action
    joint: JointType
    p_AP: tuple[float, float, float]
    category: str = CATEGORY

    @property
    def q_target(self) -> float:
        """``Topology.q_target`` of this relation: the target height above the anchor (m)."""
        return self.p_AP[2]

    def describe(self) -> str:
        """``"stack_cube ('stack the red cube on the green one')"``."""
        return f"{self.task} ({self.instruction!r})"


RIGID_RELATIONS: tuple[RigidRelation, ...] = (
    RigidRelation(
        "pick_cube",
        "pick up the red cube and lift it to the target",
        "red cube",
        "goal",
        Action.PICK,
        JointType.FIXED,
        (0.0, 0.0, 0.0),
    ),
    RigidRelation(
        "stack_cube",
        "stack the red cube on the green one",
        "red cube",
        "green cube",
        Action.PLACE,
        JointType.FIXED,
        (0.0, 0.0, STACK_HEIGHT),
    ),
    RigidRelation(
        "push_cube",
        "push the cube to the goal",
        "red cube",
        "goal",
        Action.PUSH,
        JointType.PLANAR,
        (0.0, 0.0, 0.0),
    ),
)
RIGID_TASKS: tuple[str, ...] = tuple(r.task for r in RIGID_RELATIONS)


def rigid_relation(task: str) -> RigidRelation:
    """The relation of ``task`` (``"pick_cube"``, ``"stack_cube"`` or ``"push_cube"``)."""
    for r in RIGID_RELATIONS:
        if r.task == task:
            return r
    raise KeyError(f"unknown rigid task {task!r}; choose one of {', '.join(RIGID_TASKS)}")


def task_of(topology: Topology) -> str | None:
    """The rigid task a topology means, or ``None`` for an articulated (or unknown) one.

    Matched on the category and the (action, joint) edge, so a topology with the cubes'
    colours swapped ("stack the green cube on the red one") is still ``stack_cube``.
    """
    if topology.category != CATEGORY or topology.axis_rule != AxisRule.NONE:
        return None
    for r in RIGID_RELATIONS:
        if topology.action == r.action and topology.joint == r.joint:
            return r.task
    return None


# --- instruction patterns (on normalised text, filler words removed) -----------------------


def _verbs(*stems: str, irregular: tuple[str, ...] = ()) -> re.Pattern[str]:
    """A word pattern of the verbs' common inflections ("nudge" → nudges, nudged, nudging)."""
    forms = set(irregular)
    for v in stems:
        forms |= {v, v + "s", v + "es", v + "ed", v + "d", v + "ing"}
        if v.endswith("e"):
            forms.add(v[:-1] + "ing")
        if len(v) >= 3 and v[-1] not in "aeiouwxy" and v[-2] in "aeiou" and v[-3] not in "aeiou":
            forms |= {v + v[-1] + "ed", v + v[-1] + "ing"}  # grab → grabbed, grabbing
    alternatives = "|".join(sorted(forms, key=len, reverse=True))
    return re.compile(rf"\b(?:{alternatives})\b")


_CUBE = re.compile(r"\b(?:cubes?|blocks?)\b")
_COLOURED = re.compile(r"\b(red|green)\s+(?:cubes?|blocks?)\b")
_PRONOUN = re.compile(r"\b(?:it|them|that|this one|the same one)\b")
_ART = r"(?:(?:the|a|an|that|this|its|their)\s+)?"
# "on (top of) the (other) green one/cube/block": the anchor of a stack
_ON_CUBE = re.compile(
    rf"\b(?:on top of|on to|onto|atop|upon|on|over)\s+{_ART}(?:(?:other|second)\s+)?"
    r"(?:(red|green)\s+)?(?:cubes?|blocks?|one)\b"
)
_STACK_VERB = _verbs("stack", "pile")
_PLACE_VERB = _verbs(
    "put", "place", "set", "lay", "drop", "move", "lift", "pick", "raise", "bring", "carry",
    "lower", "position", "rest", "balance", "transfer", "get", "grab", "grasp", "slide",
    irregular=("laid", "brought", "got", "slid"),
)  # fmt: skip
_PUSH_VERB = _verbs("push", "shove", "slide", "nudge", irregular=("slid",))
_PICK_VERB = _verbs("pick", "lift", "raise", "grab", "grasp", "hoist", "elevate", "pluck")
# verbs that mean a pick only with a destination at the goal ("move the cube to the goal")
_CARRY_VERB = _verbs(
    "move", "bring", "carry", "take", "put", "place", "set", "transport", "deliver", "get",
    "position", "transfer", irregular=("brought", "took", "taken", "got"),
)  # fmt: skip
_PICK_GOAL = re.compile(r"\b(?:goal|target|marker|sphere)s?\b")
_PUSH_GOAL = re.compile(r"\b(?:goal|target|region|disc|disk|zone|area|circle|spot|marker)s?\b")
# a destination that is not the goal ("lift the cube onto the shelf", "push it off the table")
_TO = r"\bto\s+(?:the|a|an|that|this|its)\b"
_PICK_ELSEWHERE = re.compile(
    rf"\b(?:into|onto|on to|towards?|under|underneath|beneath|behind|inside)\b|{_TO}"
)
_PUSH_ELSEWHERE = re.compile(
    rf"\b(?:into|onto|on to|towards?|under|underneath|beneath|behind|inside|off|away|"
    rf"out of)\b|{_TO}"
)


def _clean(step: str) -> str:
    return re.sub(r"\s+", " ", _FILLER.sub(" ", step)).strip(" ,.")


def _names_cube(step: str) -> bool:
    """Whether a step names a cube or block (not "block" as its verb: "block the door")."""
    return any(not (m.start() == 0 and m.group().startswith("block")) for m in _CUBE.finditer(step))


def _other(colour: str) -> str:
    return COLOURS[1 - COLOURS.index(colour)]


def _no_task(raw: str) -> InstructionError:
    tasks = ", ".join(r.describe() for r in RIGID_RELATIONS)
    return InstructionError(
        f"{raw.strip()[:80]!r} names a cube but asks for none of the object-level tasks: {tasks}"
    )


def _check_single_object(steps: list[str], raw: str) -> None:
    """Refuse an instruction that mixes a cube task with a step on an articulated object.

    A step that names neither a cube, a pronoun, a colour nor a goal but does name an object
    or part of K ("open the drawer, then push the cube to the goal") would otherwise be
    dropped silently.
    """
    from relafford_drake.knowledge.kb import load_knowledge_base
    from relafford_drake.knowledge.rules import find_object, lexicon

    lex = None
    for s in steps:
        if _names_cube(s) or _PRONOUN.search(s) or _PUSH_GOAL.search(s) or _PICK_GOAL.search(s):
            continue
        if re.search(r"\b(?:red|green)\b", s):
            continue
        lex = lex or lexicon(load_knowledge_base())
        if not find_object(lex, _make_step(s)).empty:
            raise InstructionError(
                f"{raw.strip()[:80]!r} combines a cube task with {s!r}; give an articulated "
                "step and an object-level task as separate instructions"
            )


def _stack_parts(text: str, on: re.Match[str] | None, raw: str) -> tuple[str, str]:
    """The primary's and the anchor's colours of a stack instruction."""
    before = text[: on.start()] if on else text
    coloured = [m.group(1) for m in _COLOURED.finditer(before)]
    primary = coloured[0] if coloured else None
    if on is not None:
        anchor = on.group(1)
    else:  # "stack the green cube and the red cube"
        anchor = next((c for c in coloured[1:] if c != primary), None)
    if primary is None and anchor is None:
        primary, anchor = COLOURS
    elif primary is None:
        primary = _other(anchor)
    elif anchor is None:
        anchor = _other(primary)
    if primary == anchor:
        raise InstructionError(f"{raw.strip()[:80]!r} stacks the {primary} cube on itself")
    return f"{primary} cube", f"{anchor} cube"


def _primary(text: str) -> str:
    m = _COLOURED.search(text)
    return f"{m.group(1) if m else COLOURS[0]} cube"


def _match(text: str, raw: str) -> tuple[RigidRelation, str, str]:
    """The relation ``text`` asks for and its primary and anchor names; raises if none."""
    on = _ON_CUBE.search(text)
    if _STACK_VERB.search(text) or (on is not None and _PLACE_VERB.search(text[: on.start()])):
        stack = rigid_relation("stack_cube")
        return (stack, *_stack_parts(text, on, raw))
    if on is None and _PUSH_VERB.search(text):
        if _PUSH_GOAL.search(text) or not _PUSH_ELSEWHERE.search(text):
            push = rigid_relation("push_cube")
            return push, _primary(text), push.anchor
    if on is None and (
        (_PICK_VERB.search(text) and (_PICK_GOAL.search(text) or not _PICK_ELSEWHERE.search(text)))
        or (_CARRY_VERB.search(text) and _PICK_GOAL.search(text))
    ):
        pick = rigid_relation("pick_cube")
        return pick, _primary(text), pick.anchor
    raise _no_task(raw)


def parse_rigid_instruction(text: str, *, category: str | None = None) -> Topology | None:
    """The object-level topology of a cube instruction, or ``None`` if it names no cube.

    An instruction is object-level when a step names a cube or block ("cube", "cubes",
    "block", "blocks"), or when ``category`` (the scene's object) is ``"cube"``. Then:

    - *stack* ("stack", or a placing verb with "on (top of) the (green) one/cube/block") →
      ``stack_cube``, with the colours read from the text: "stack the green cube on the red
      one" gives primary ``green cube`` and anchor ``red cube``; by default red on green;
    - *push*, *shove*, *slide*, *nudge* (to the goal, target, region, disc, or no
      destination at all) → ``push_cube``;
    - *pick (up)*, *lift*, *raise*, *grab*, *grasp*, or *move/bring/put/place ... to the goal,
      target or marker* → ``pick_cube``.

    The primary of a pick or push is the named cube (default ``red cube``). Negated steps
    ("don't knock the green cube over") are ignored. Raises
    :class:`~relafford_drake.errors.InstructionError` listing the three tasks when a cube
    instruction matches none of them, when a stack names one cube twice, when every step is
    negated, and when the instruction also asks for a step on an articulated object; the
    checks of every instruction (empty, overlong, prompt injection) apply first.
    """
    raw = check_instruction(text)
    steps = [c for c in (_clean(s) for s in split_steps(normalize(raw))) if c]
    hinted = category is not None and category.strip().lower() == CATEGORY
    if not hinted and not any(_names_cube(s) for s in steps):
        return None
    kept = [s for s in steps if not _NEGATION.search(s)]
    if not kept:
        raise InstructionError("the instruction only says what not to do")
    if len(kept) > 1:
        _check_single_object(kept, raw)
    relation, primary, anchor = _match(" and ".join(kept), raw)
    return Topology(
        category=relation.category,
        primary=primary,
        anchor=anchor,
        action=relation.action,
        joint=relation.joint,
        axis_rule=AxisRule.NONE,
        direction=Direction.OPEN,
        q_target=relation.q_target,
        source="rules",
        confidence=1.0,
    )
