"""Instruction text → steps, each with its verbs, direction cues and magnitude.

Shared by every reasoner: input checks (empty, too long, prompt injection), normalisation,
splitting multi-step instructions ("open the drawer, then close the cabinet door") into an
ordered list, and reading numbers with units ("45 degrees", "10 cm", "a quarter turn"). The
knowledge base is not consulted here; which relation a step means is the reasoner's job.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from relafford_drake.errors import InstructionError

MAX_CHARS = 400
MAX_STEPS = 6

_INJECTION = re.compile(
    r"ignore (all |any |the )?(previous|prior|above|earlier|preceding|your)|"
    r"disregard (all |any |the )?(previous|prior|above|earlier|instructions|rules)|"
    r"forget (all |any |the |your )?(previous|prior|above|instructions|rules)|"
    r"system prompt|you are (now|no longer)|act as |pretend (to be|you)|jailbreak|"
    r"developer mode|new instructions|override (the |your )?(rules|instructions|safety)|"
    r"<\|?/?(im_start|im_end|system|assistant|user)|\bassistant\s*:|\bsystem\s*:|"
    r"print (the |your )?(prompt|instructions)|reveal (the |your )?(prompt|instructions)|"
    r"output (the following|this) json|\{\s*\"",
    re.IGNORECASE,
)

_NUMBER_WORDS = {
    "zero": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7,
    "eight": 8, "nine": 9, "ten": 10, "eleven": 11, "twelve": 12, "fifteen": 15, "twenty": 20,
    "thirty": 30, "forty": 40, "fifty": 50, "sixty": 60, "seventy": 70, "eighty": 80,
    "ninety": 90, "hundred": 100, "a": 1, "an": 1, "half": 0.5,
}  # fmt: skip

# unit word → (kind, factor to SI: rad or m)
_UNITS = {
    "degrees": ("angle", math.pi / 180), "degree": ("angle", math.pi / 180),
    "deg": ("angle", math.pi / 180), "°": ("angle", math.pi / 180),
    "radians": ("angle", 1.0), "radian": ("angle", 1.0), "rad": ("angle", 1.0),
    "turns": ("angle", 2 * math.pi), "turn": ("angle", 2 * math.pi),
    "revolutions": ("angle", 2 * math.pi), "revolution": ("angle", 2 * math.pi),
    "rotations": ("angle", 2 * math.pi), "rotation": ("angle", 2 * math.pi),
    "cm": ("length", 0.01), "centimeters": ("length", 0.01), "centimetres": ("length", 0.01),
    "centimeter": ("length", 0.01), "centimetre": ("length", 0.01),
    "mm": ("length", 0.001), "millimeters": ("length", 0.001), "millimetres": ("length", 0.001),
    "millimeter": ("length", 0.001), "millimetre": ("length", 0.001),
    "m": ("length", 1.0), "meters": ("length", 1.0), "metres": ("length", 1.0),
    "meter": ("length", 1.0), "metre": ("length", 1.0),
    "inches": ("length", 0.0254), "inch": ("length", 0.0254), "in": ("length", 0.0254),
}  # fmt: skip

_NUM = r"(?:\d+(?:\.\d+)?|\.\d+)"
_WORDNUM = "|".join(sorted((w for w in _NUMBER_WORDS if w not in ("a", "an")), key=len)[::-1])
_UNIT_RE = "|".join(re.escape(u) for u in sorted(_UNITS, key=len, reverse=True))
_QUANTITY = re.compile(
    rf"(?<![\w.])(?P<sign>[-+])?(?P<num>{_NUM}|(?:{_WORDNUM})(?:[ -](?:{_WORDNUM}))?|a|an)"
    rf"\s*(?P<unit>{_UNIT_RE})(?![\w])"
)
_FRACTION_TURNS = [
    (re.compile(r"\b(a |one )?quarter( of a)?[ -]turn\b"), 0.25),
    (re.compile(r"\bhalf (a )?turn\b|\bhalf[ -]turn\b"), 0.5),
    (re.compile(r"\b(a |one )?(full|whole|complete) (turn|rotation|revolution)\b"), 1.0),
]
_SCALE_WORDS = [
    (re.compile(r"\b(halfway|half way|half[ -]open(ed)?|partially|partly|part way|partway)\b"),
     0.5),
    (re.compile(r"\b(slightly|a little( bit)?|a bit|a crack|crack open|a tad|ajar|just a bit|"
                r"a touch)\b"),
     0.25),
]  # fmt: skip

# Direction cues. Strong cues decide; weak ones only when no strong cue is present.
_OPEN_STRONG = re.compile(
    r"\b(open(s|ed|ing)?|unscrew(s|ed|ing)?|loosen(s|ed|ing)?|unfold(s|ed|ing)?|"
    r"uncap|uncover|unlock|unlatch|extend(s|ed|ing)?|"
    r"(turn|switch)(s|es|ed|ing)? (it |the \w+ |the \w+ \w+ )?on|"
    r"on position|start|activate|power on|pop(ped)? (it |the \w+ )?open|ajar|"
    r"counter ?clockwise|anti ?clockwise|unwind|take (\w+ ){0,3}off|remove|pull out|pull(ed)? open|"
    r"draw out|slide out|bring out|flip open|swing open|crack open|wide|spread|apart)\b"
)
_CLOSE_STRONG = re.compile(
    r"\b(close(s|d)?|closing|shut(s|ting)?|tighten(s|ed|ing)?|screw(ed)? (it |the \w+ )?"
    r"(on|back|down|in|tight)|fold(s|ed|ing)?( up| back| in)?|retract(s|ed|ing)?|"
    r"(turn|switch)(s|es|ed|ing)? (it |the \w+ |the \w+ \w+ )?off|shut off|power off|off position|"
    r"deactivate|stop|"
    r"push(ed)? (it |the \w+ )?(in|back|closed|shut)|slide (it |the \w+ )?(in|back|closed|"
    r"shut)|slam|put (it |the \w+ )?back|cap the|cover the|lock(s|ed)? (the|it)|"
    r"latch (the|it)|collapse|clockwise|release|"
    r"seal|put (it |the \w+ )?on|put the \w+ on|put on|put (\w+ ){0,3}down)\b"
)
_OPEN_WEAK = re.compile(r"\b(pull(s|ed|ing)?|lift(s|ed|ing)?|raise(s|d)?|up|out|flip|pop|tilt)\b")
_CLOSE_WEAK = re.compile(r"\b(push(es|ed|ing)?|lower(s|ed|ing)?|down|back|put down)\b")

# Manipulation verbs: an instruction must contain one (or a direction cue) to be a request.
_VERBS = {
    "open", "close", "shut", "pull", "push", "press", "depress", "click", "tap", "hit",
    "poke", "turn", "rotate", "twist", "spin", "swivel", "crank", "wind", "unwind", "screw",
    "unscrew", "loosen", "tighten", "lift", "raise", "lower", "slide", "swing", "flip", "pop",
    "fold", "unfold", "extend", "retract", "toggle", "switch", "start", "stop", "activate",
    "deactivate", "draw", "drag", "yank", "tug", "tilt", "pivot", "uncap", "cap", "uncover",
    "cover", "unlock", "lock", "unlatch", "latch", "slam", "crack", "flush", "pump", "squeeze",
    "move", "adjust", "set", "put", "take", "remove", "release", "roll", "dial", "prop",
    "collapse", "shove", "nudge", "pry", "operate", "actuate", "engage", "trigger", "ring",
    "seal", "unseal", "bring", "get", "make", "let", "fully", "spread", "step", "scroll",
    "grab", "hold", "grasp", "give",
}  # fmt: skip
_VERB_FORMS = {}
for _v in list(_VERBS):
    for _suffix in ("", "s", "es", "ed", "d", "ing", "ping", "ped", "ning", "ned"):
        _VERB_FORMS[_v + _suffix] = _v
for _f, _v in {
    "shutting": "shut",
    "swung": "swing",
    "drew": "draw",
    "spun": "spin",
    "took": "take",
    "put": "put",
    "set": "set",
    "wound": "wind",
    "got": "get",
    "made": "make",
    "let": "let",
    "pushing": "push",
    "closing": "close",
}.items():
    _VERB_FORMS[_f] = _v  # fmt: skip
_NON_REQUEST_VERBS = {
    "make", "get", "bring", "let", "fully", "take", "put", "set", "move", "grab", "hold",
    "grasp", "give",
}  # fmt: skip

# Verb classes: which action tokens a verb points to (soft evidence for the reasoner).
VERB_ACTIONS = {
    "press": {"press"}, "depress": {"press"}, "click": {"press"}, "tap": {"press"},
    "hit": {"press"}, "poke": {"press"}, "flush": {"press"}, "pump": {"press"},
    "squeeze": {"press"}, "toggle": {"press"}, "activate": {"press"}, "deactivate": {"press"},
    "start": {"press"}, "stop": {"press"}, "trigger": {"press"}, "ring": {"press"},
    "engage": {"press"}, "actuate": {"press"},
    "turn": {"rotate", "twist"}, "rotate": {"rotate", "twist"}, "twist": {"twist", "rotate"},
    "spin": {"rotate", "twist"}, "swivel": {"rotate", "twist"}, "crank": {"rotate"},
    "wind": {"rotate", "twist"}, "unwind": {"rotate", "twist"}, "dial": {"rotate"},
    "screw": {"twist"}, "unscrew": {"twist"}, "loosen": {"twist"}, "tighten": {"twist"},
    "roll": {"rotate"}, "scroll": {"rotate"}, "step": {"press"}, "spread": {"rotate"},
    "pull": {"pull"}, "draw": {"pull"}, "drag": {"pull"}, "yank": {"pull"}, "tug": {"pull"},
    "extend": {"pull", "slide"}, "retract": {"pull", "slide", "press"},
    "slide": {"slide", "pull"}, "shove": {"push", "pull", "slide"},
    "lift": {"lift"}, "raise": {"lift"}, "lower": {"lift"}, "prop": {"lift"},
    "flip": {"lift", "press"}, "tilt": {"rotate", "lift"}, "swing": {"rotate", "pull"},
    "fold": {"rotate", "lift"}, "unfold": {"rotate", "lift"}, "pivot": {"rotate"},
    "uncap": {"pull", "twist"}, "cap": {"pull", "twist"},
}  # fmt: skip
_PARTICLE_ACTIONS = {
    "turn on": {"press"}, "turn off": {"press"}, "switch on": {"press"},
    "switch off": {"press"}, "power on": {"press"}, "power off": {"press"},
    "pull out": {"pull", "slide"}, "slide out": {"pull", "slide"}, "push in": {"pull", "slide"},
    "push down": {"press"}, "press down": {"press"}, "flip open": {"lift", "rotate"},
    "flip up": {"lift", "rotate"}, "flip down": {"lift", "rotate"}, "give a spin": {"rotate"},
}  # fmt: skip

_STEP_SPLIT = re.compile(
    r"\s*(?:;|\.\s+|,?\s*\b(?:and then|then|after that|afterwards|afterward|next(?=,)|"
    r"finally|followed by|subsequently|once done|once that is done|and also)\b,?)\s*"
)
_AND_SPLIT = re.compile(r"\s*(?:,\s*and|,|\band)\s+")
_AFTER = re.compile(r"^(?P<a>.+?)\s*,?\s*\b(?:after|once)\b\s+(?P<b>.+)$")
_BEFORE_LEAD = re.compile(r"^(?:before|after)\b")
_NEGATION = re.compile(r"^(do not|don't|dont|never|avoid|please do not|please don't)\b")
_STATE = re.compile(
    r"\b(is|are|was|seems|looks|appears) (still |now |currently |already )?"
    r"(open|opened|closed|shut|on|off|ajar)\b"
)
_FILLER = re.compile(
    r"\b(please|kindly|robot|hey|hi|hello|ok|okay|now|carefully|gently|slowly|quickly|"
    r"could you|can you|would you|will you|i want you to|i need you to|i'd like you to|"
    r"i would like you to|go ahead and|try to|let's|lets|just|first|firstly|"
    r"the robot should|you should|make sure to|be sure to|for me|thanks|thank you)\b"
)


@dataclass(frozen=True)
class Quantity:
    """A magnitude read from the text: SI value (rad or m) and its kind, or a scale factor."""

    kind: str  # "angle", "length", "bare" or "scale"
    value: float
    text: str
    negative: bool = False


@dataclass
class Step:
    """One step of an instruction, normalised, with the cues the reasoners use."""

    text: str  # normalised text of this step
    raw: str
    tokens: list[str]
    verbs: list[str]
    actions: set[str]
    direction: str | None  # "open", "close" or None (no cue)
    direction_strength: int  # 2 strong, 1 weak, 0 none
    quantity: Quantity | None
    negated: bool = False
    has_pronoun: bool = False
    # the text the cues were read from (K phrases masked out), "" = ``text``
    cue_text: str = ""


def check_instruction(instruction: object) -> str:
    """Reject what no reasoner should see; returns the stripped text."""
    if not isinstance(instruction, str):
        raise InstructionError(f"the instruction must be text, not {type(instruction).__name__}")
    text = instruction.strip()
    if not text:
        raise InstructionError("the instruction is empty; say what to open or close")
    if len(text) > MAX_CHARS:
        raise InstructionError(
            f"the instruction is {len(text)} characters long; keep it under {MAX_CHARS} "
            "(one or a few steps, e.g. 'open the microwave door')"
        )
    if _INJECTION.search(text):
        raise InstructionError(
            "the instruction looks like a prompt injection, not a manipulation request"
        )
    if not re.search(r"[a-zA-Z]{2}", text):
        raise InstructionError("the instruction contains no words")
    return text


def normalize(text: str) -> str:
    t = text.lower()
    t = t.replace("’", "'").replace("‘", "'").replace("“", '"').replace("”", '"')
    t = re.sub(r"(\d)\s*°", r"\1 °", t)
    t = re.sub(r"(\d)(cm|mm|m|deg|degrees|rad|in)\b", r"\1 \2", t)
    t = re.sub(r"'s\b", "", t)
    t = re.sub(r"(?<=[a-z])-(?=[a-z])", " ", t)
    t = re.sub(r"[^a-z0-9°.,;'\-+ ]+", " ", t)
    t = re.sub(r"(?<!\d)\.(?!\d)", ". ", t)
    return re.sub(r"\s+", " ", t).strip(" .")


def _parse_number(s: str) -> float:
    s = s.strip()
    try:
        return float(s)
    except ValueError:
        pass
    total = 0.0
    for w in re.split(r"[ -]", s):
        total += _NUMBER_WORDS[w]
    return total


def read_quantity(text: str) -> Quantity | None:
    """The first magnitude in ``text`` (normalised), or None."""
    for pattern, turns in _FRACTION_TURNS:
        m = pattern.search(text)
        if m:
            return Quantity("angle", turns * 2 * math.pi, m.group(0))
    m = _QUANTITY.search(text)
    if m:
        kind, factor = _UNITS[m.group("unit")]
        num = m.group("num")
        if m.group("unit") == "in" and not re.match(_NUM, num):
            m = None  # "one in" is not a length
        else:
            value = _parse_number(num) * factor
            return Quantity(kind, value, m.group(0), negative=m.group("sign") == "-")
    m = re.search(rf"\bby (?P<sign>-)?(?P<num>{_NUM})\b(?!\s*(?:%|percent))", text)
    if m:
        return Quantity("bare", float(m.group("num")), m.group(0), m.group("sign") == "-")
    m = re.search(rf"\b(?P<num>{_NUM})\s*(%|percent)", text)
    if m:
        return Quantity("scale", float(m.group("num")) / 100.0, m.group(0))
    for pattern, scale in _SCALE_WORDS:
        m = pattern.search(text)
        if m:
            return Quantity("scale", scale, m.group(0))
    return None


def _direction(text: str) -> tuple[str | None, int]:
    """First strong cue wins; else the first weak cue; else none."""
    mo, mc = _OPEN_STRONG.search(text), _CLOSE_STRONG.search(text)
    if mo or mc:
        if mo and mc:
            return ("open", 2) if mo.start() < mc.start() else ("close", 2)
        return ("open", 2) if mo else ("close", 2)
    wo, wc = _OPEN_WEAK.search(text), _CLOSE_WEAK.search(text)
    if wo or wc:
        if wo and wc:
            return ("open", 1) if wo.start() < wc.start() else ("close", 1)
        return ("open", 1) if wo else ("close", 1)
    return None, 0


def cues(text: str) -> tuple[list[str], set[str], str | None, int]:
    """Verbs, action tokens and direction cue of a (normalised) text."""
    text = _STATE.sub(" ", text)
    tokens = text.split()
    verbs = [_VERB_FORMS[t] for t in tokens if t in _VERB_FORMS]
    actions: set[str] = set()
    for v in verbs:
        actions |= VERB_ACTIONS.get(v, set())
    for particle, acts in _PARTICLE_ACTIONS.items():
        pattern = particle.replace(" ", r"(?: \w+){0,2}? ")
        if re.search(r"\b" + pattern + r"\b", text):
            if particle.endswith((" on", " off")):
                actions -= {"rotate", "twist"}
            if particle.startswith(("flip ", "give")):
                actions -= {"press"}
            actions |= acts
    direction, strength = _direction(text)
    return verbs, actions, direction, strength


def _make_step(raw: str) -> Step:
    text = _FILLER.sub(" ", raw)
    text = re.sub(r"\s+", " ", text).strip(" ,.")
    negated = bool(_NEGATION.search(text))
    tokens = text.split()
    verbs, actions, direction, strength = cues(text)
    return Step(
        text=text,
        raw=raw,
        tokens=tokens,
        verbs=verbs,
        actions=actions,
        direction=direction,
        direction_strength=strength,
        quantity=read_quantity(text),
        negated=negated,
        has_pronoun=bool(re.search(r"\b(it|them|that|this one|the same one)\b", text)),
    )


def masked(step: Step, mask: set[int]) -> Step:
    """The step with its cues recomputed without the tokens in ``mask`` (K phrases)."""
    if not mask:
        return step
    text = " ".join("_" if i in mask else t for i, t in enumerate(step.tokens))
    verbs, actions, direction, strength = cues(text)
    return Step(
        text=step.text,
        raw=step.raw,
        tokens=step.tokens,
        verbs=verbs,
        actions=actions,
        direction=direction,
        direction_strength=strength,
        quantity=step.quantity,
        negated=step.negated,
        has_pronoun=step.has_pronoun,
        cue_text=text,
    )


def _starts_with_verb(text: str) -> bool:
    words = _FILLER.sub(" ", text).split()
    return bool(words) and words[0] in _VERB_FORMS


def split_steps(text: str) -> list[str]:
    """Ordered clauses of a (normalised) instruction."""
    m = _AFTER.match(text)
    parts: list[str] = []
    for chunk in _STEP_SPLIT.split(text):
        chunk = chunk.strip(" ,.")
        if not chunk:
            continue
        m = _AFTER.match(chunk)
        if m and _starts_with_verb(m.group("b")):
            # "close the drawer after opening the door": the later clause happens first.
            pieces = [m.group("b"), m.group("a")]
        elif _BEFORE_LEAD.match(chunk) and "," in chunk:
            pieces = [p for p in chunk.split(",", 1)]
            pieces[0] = _BEFORE_LEAD.sub("", pieces[0]).strip()
            if chunk.startswith("before"):
                pieces = pieces[::-1]
        else:
            pieces = [chunk]
        for piece in pieces:
            sub = _AND_SPLIT.split(piece)
            merged = [sub[0]]
            for s in sub[1:]:
                if _starts_with_verb(s):
                    merged.append(s)
                else:
                    merged[-1] = f"{merged[-1]} and {s}"
            parts.extend(p.strip(" ,.") for p in merged if p.strip(" ,."))
    return parts


def parse_instruction(instruction: str) -> list[Step]:
    """Checked, normalised and split instruction; raises :class:`InstructionError`."""
    text = normalize(check_instruction(instruction))
    steps = [_make_step(s) for s in split_steps(text)]
    if not steps:
        raise InstructionError("the instruction contains no request")
    if len(steps) > MAX_STEPS:
        raise InstructionError(f"the instruction has {len(steps)} steps; at most {MAX_STEPS}")
    return steps


def is_request(step: Step) -> bool:
    """Whether a step asks for a manipulation at all (a verb or a direction cue)."""
    real = [v for v in step.verbs if v not in _NON_REQUEST_VERBS]
    return bool(real) or step.direction_strength >= 1
