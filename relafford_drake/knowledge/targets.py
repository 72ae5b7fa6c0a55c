"""Direction and joint target of one step, given the relation it means.

``Topology.q_target`` is the signed *change* of the joint coordinate (rad for revolute and
helical joints, m for prismatic), positive in the opening sense. Without a number in the
instruction the magnitude is the relation's default ``open_target``; "45 degrees", "10 cm",
"a quarter turn", "halfway" (½ of the default) or "slightly" (¼) override it.
"""

from __future__ import annotations

import math
import re

from relafford_drake.errors import InstructionError
from relafford_drake.graph import Action, AxisRule, Direction, JointType, Topology
from relafford_drake.knowledge.kb import RelationEntry
from relafford_drake.knowledge.parse import Quantity, Step

_MAX_ANGLE = 4 * math.pi  # two turns; helical caps may take more
_MAX_HELICAL = 20 * math.pi
_MAX_LENGTH = 2.0
_RELEASE = re.compile(r"\b(release|let go|let it go|unpress|pop up|pops up|come up)\b")


def direction_for(entry: RelationEntry, step: Step) -> Direction:
    """Open or close: strong cues decide, weak cues depend on the relation's action."""
    action = entry.relation.action
    if action is Action.PRESS:
        # pressing is the positive sense; "release" / "turn off" return it
        if _RELEASE.search(step.cue_text or step.text):
            return Direction.CLOSE
        if step.direction_strength == 2:
            return Direction(step.direction)
        return Direction.OPEN
    if step.direction is None:
        return Direction.OPEN
    if step.direction_strength == 1 and action is Action.PUSH:
        return Direction.OPEN
    r = entry.relation
    drop_down = (
        r.joint is JointType.REVOLUTE
        and r.axis_rule in (AxisRule.SHARED_EDGE, AxisRule.FAR_EDGE_OF_FRONT)
        and action is Action.PULL
    )
    if (
        step.direction_strength == 1
        and drop_down
        and re.search(r"\b(lower|down)\b", step.cue_text or step.text)
    ):
        # a door hinged at the bottom (oven, dishwasher) opens downwards
        return Direction.OPEN
    return Direction(step.direction)


def magnitude_for(entry: RelationEntry, q: Quantity | None) -> float:
    r = entry.relation
    default = r.open_target - r.close_target
    if q is None:
        return default
    rotational = r.joint in (JointType.REVOLUTE, JointType.HELICAL)
    if q.kind == "scale":
        value = q.value * default
    elif q.kind == "bare":
        value = (
            math.radians(q.value) if rotational else (q.value / 100 if q.value >= 1 else q.value)
        )
    elif q.kind == "angle":
        if not rotational:
            raise InstructionError(
                f"'{q.text}' is an angle, but the {r.category} {r.primary} slides "
                "(give a length such as '10 cm')"
            )
        value = q.value
    else:
        if rotational:
            raise InstructionError(
                f"'{q.text}' is a length, but the {r.category} {r.primary} rotates "
                "(give an angle such as '45 degrees')"
            )
        value = q.value
    limit = (
        (_MAX_HELICAL if r.joint is JointType.HELICAL else _MAX_ANGLE)
        if rotational
        else (_MAX_LENGTH)
    )
    if not (0.0 < value <= limit):
        unit = "rad" if rotational else "m"
        raise InstructionError(
            f"'{q.text}' asks for {value:.3g} {unit}; the {r.category} {r.primary} accepts "
            f"(0, {limit:.3g}] {unit}"
        )
    return value


def make_topology(entry: RelationEntry, step: Step, source: str, confidence: float,
                  direction: Direction | None = None) -> Topology:  # fmt: skip
    """The topology of one step: the relation, its direction and signed ``q_target``."""
    r = entry.relation
    if direction is None:
        direction = direction_for(entry, step)
        if step.quantity is not None and step.quantity.negative and step.direction_strength == 0:
            direction = Direction.CLOSE
    mag = magnitude_for(entry, step.quantity)
    q = mag if direction is Direction.OPEN else -mag
    return Topology(
        category=r.category,
        primary=r.primary,
        anchor=r.anchor,
        action=r.action,
        joint=r.joint,
        axis_rule=r.axis_rule,
        hinge=r.hinge,
        direction=direction,
        q_target=round(q, 6),
        source=source,
        confidence=round(float(confidence), 4),
    )
