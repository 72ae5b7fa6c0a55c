"""No-knowledge ablation of the rules reasoner (``rules-nok``; RelAfford6D Table: "w/o K").

The same instruction parsing (steps, verbs, direction, numbers), but no knowledge base: the
object is the noun before the first generic part word, the primary is that part word, the
anchor is "<object> body", and the joint type comes from the verb alone (pull/slide/press ⇒
prismatic, else revolute). It measures what K contributes: canonical part names, anchors,
joint types and default targets.
"""

from __future__ import annotations

import math

from relafford_drake.errors import InstructionError
from relafford_drake.graph import Action, AxisRule, Direction, JointType, Topology
from relafford_drake.knowledge.parse import is_request, parse_instruction

_PARTS = (
    "door", "drawer", "lid", "cap", "knob", "button", "handle", "screen", "seat", "wheel",
    "lever", "tray", "dial", "switch", "cover", "blade", "leg", "legs", "arm", "key", "rack",
    "shelf", "spout", "pedal", "hand", "sphere", "pump", "window",
)  # fmt: skip
_SKIP = {"the", "a", "an", "of", "to", "on", "in", "its", "it", "my", "this", "that", "and"}


class NoKnowledgeReasoner:
    name = "rules-nok"

    def resolve(self, instruction: str, category: str | None = None) -> list[Topology]:
        out = []
        for step in parse_instruction(instruction):
            if step.negated or not is_request(step):
                continue
            toks = [t for t in step.tokens if t not in _SKIP]
            part = next((t for t in toks if t in _PARTS), None)
            nouns = [t for t in toks if t.isalpha() and t not in step.verbs and t != part]
            obj = category or (nouns[-1] if nouns else None)
            if part is None and obj is None:
                raise InstructionError(f"no object named in {step.raw!r}")
            part = part or "handle"
            obj = obj or "object"
            prismatic = bool(step.actions & {"pull", "slide", "press"}) and part != "door"
            joint = JointType.PRISMATIC if prismatic else JointType.REVOLUTE
            direction = Direction(step.direction or "open")
            mag = 0.2 if prismatic else math.radians(60)
            q = step.quantity
            if q is not None and q.kind in ("angle", "length"):
                mag = q.value
            out.append(
                Topology(
                    category=obj,
                    primary=part,
                    anchor=f"{obj} body",
                    action=Action.PULL if prismatic else Action.ROTATE,
                    joint=joint,
                    axis_rule=AxisRule.FRONT_NORMAL if prismatic else AxisRule.FAR_EDGE_OF_FRONT,
                    direction=direction,
                    q_target=mag if direction is Direction.OPEN else -mag,
                    source=self.name,
                    confidence=0.5,
                )
            )
        if not out:
            raise InstructionError("not a request to open, close, turn, pull or press a part")
        return out
