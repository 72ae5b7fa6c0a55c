"""The kinematic knowledge base K (RelAfford6D §3.1): loading, schema validation, lookup.

K is one YAML file in the package (``data/relations.yaml``) with every movable part relation of
the 46 PartNet-Mobility categories, built from the aggregated PartNet-Mobility tables. It is
validated against ``data/relations.schema.json`` and then checked for consistency (unique
names, targets in sensible ranges, a pitch exactly for helical joints). Any problem raises a
:class:`KnowledgeBaseError` that names the offending entry ("categories[3] 'camera' relation
'lid': ...").
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import yaml

from relafford_drake.errors import KnowledgeBaseError
from relafford_drake.graph import Action, AxisRule, JointType, KinematicRelation

DATA_DIR = Path(__file__).resolve().parent / "data"
DEFAULT_KB_PATH = DATA_DIR / "relations.yaml"
SCHEMA_PATH = DATA_DIR / "relations.schema.json"

# Plausible default-target ranges: rad for revolute/helical (≤ 2 turns), m for prismatic.
_MAX_ROTATION_DEG = 720.0
_MAX_TRANSLATION_M = 1.0


@dataclass(frozen=True)
class RelationEntry:
    """One relation of K with the metadata that does not belong in the value type.

    ``relation`` is what the rest of the package consumes; ``words`` are the phrases that name
    the part in instructions, ``rank`` its position in the category (0 = the category default).
    """

    relation: KinematicRelation
    id: str
    rank: int
    partnet_label: str
    words: tuple[str, ...]
    sources: tuple[str, ...]
    common_sense: bool
    pitch: float = 0.0
    note: str = ""

    def describe(self) -> str:
        r = self.relation
        return f"{r.category}: {r.primary} / {r.anchor}"


@dataclass(frozen=True)
class Category:
    """A category of K: canonical name, PartNet name, evidence status, prior and synonyms."""

    name: str
    partnet: str
    evidence: str
    prior: int
    synonyms: tuple[str, ...]
    entries: tuple[RelationEntry, ...]

    @property
    def default(self) -> RelationEntry:
        return self.entries[0]

    @property
    def instruction(self) -> str:
        """The category's instruction, "open the microwave": what K's default relation
        means (the first relation of a category is what "open the X" asks for). It names
        the object only, so which part (a door or a drawer, a casement or a sliding window)
        is left to what the robot perceives. The rules reasoner maps it to the default
        relation for every category (tests/test_knowledge.py)."""
        return f"open the {self.name}"


class KnowledgeBase:
    """The loaded knowledge base: ``relations`` (flat, file order) and lookup by category."""

    def __init__(self, categories: list[Category], path: Path, sha256: str):
        self.categories: dict[str, Category] = {c.name: c for c in categories}
        self.entries: list[RelationEntry] = [e for c in categories for e in c.entries]
        self.relations: list[KinematicRelation] = [e.relation for e in self.entries]
        self.path = path
        self.sha256 = sha256
        self._by_id = {e.id: e for e in self.entries}
        self._alias = {}
        for c in categories:
            for word in (c.name, c.partnet.lower(), *c.synonyms):
                self._alias.setdefault(word, c.name)

    def __len__(self) -> int:
        return len(self.relations)

    def category(self, name: str) -> Category:
        """The category named ``name`` (canonical, PartNet name or synonym, any case)."""
        key = self._alias.get(name.strip().lower())
        if key is None:
            raise KeyError(f"no category {name!r} in the knowledge base")
        return self.categories[key]

    def by_category(self, name: str) -> list[KinematicRelation]:
        """All relations of one category, the default first."""
        return [e.relation for e in self.category(name).entries]

    def entry(self, category: str, primary: str) -> RelationEntry:
        key = f"{self.category(category).name}/{primary}"
        if key not in self._by_id:
            raise KeyError(f"no relation {key!r} in the knowledge base")
        return self._by_id[key]

    def entry_by_id(self, rid: str) -> RelationEntry:
        return self._by_id[rid]

    def entry_of(self, relation: KinematicRelation) -> RelationEntry:
        return self._by_id[f"{relation.category}/{relation.primary}"]


def _where(doc: dict, path: list) -> str:
    """Human name of the entry at a JSON path ("categories[3] 'camera' relation 'lid'")."""
    out = []
    node = doc
    for i, key in enumerate(path):
        try:
            node = node[key]
        except (KeyError, IndexError, TypeError):
            break
        if isinstance(key, int) and isinstance(node, dict):
            parent = path[i - 1] if i else ""
            label = node.get("name") or node.get("primary")
            kind = "relation" if parent == "relations" else str(parent)
            out.append(f"{kind}[{key}]" + (f" {label!r}" if label else ""))
        elif not isinstance(key, int) and not isinstance(node, list):
            out.append(f"field {key!r}")
    return " ".join(out) or "top level"


@lru_cache(maxsize=1)
def _validator():
    import jsonschema

    schema = json.loads(SCHEMA_PATH.read_text())
    return jsonschema.Draft202012Validator(schema)


def validate_document(doc: object) -> None:
    """Schema and consistency checks; raises :class:`KnowledgeBaseError` naming the entry."""
    if not isinstance(doc, dict):
        raise KnowledgeBaseError("knowledge base: top level must be a mapping")
    errors = sorted(_validator().iter_errors(doc), key=lambda e: list(e.absolute_path))
    if errors:
        e = errors[0]
        path = list(e.absolute_path)
        more = f" (and {len(errors) - 1} more problems)" if len(errors) > 1 else ""
        raise KnowledgeBaseError(f"knowledge base: {_where(doc, path)}: {e.message}{more}")
    seen_cat: dict[str, str] = {}
    for ci, cat in enumerate(doc["categories"]):
        cname = cat["name"]
        for word in (cname, cat["partnet"].lower(), *cat["synonyms"]):
            other = seen_cat.get(word)
            if other is not None and other != cname:
                raise KnowledgeBaseError(
                    f"knowledge base: categories[{ci}] {cname!r}: synonym {word!r} "
                    f"already names category {other!r}"
                )
            seen_cat[word] = cname
        primaries = set()
        for ri, rel in enumerate(cat["relations"]):
            where = f"knowledge base: categories[{ci}] {cname!r} relation[{ri}] {rel['primary']!r}"
            if rel["primary"] in primaries:
                raise KnowledgeBaseError(f"{where}: duplicate primary part in this category")
            primaries.add(rel["primary"])
            if rel["primary"] == rel["anchor"]:
                raise KnowledgeBaseError(f"{where}: primary and anchor are the same part")
            helical = rel["joint"] == "helical"
            if helical != ("pitch" in rel):
                raise KnowledgeBaseError(
                    f"{where}: 'pitch' is required for helical joints and only for them"
                )
            limit = _MAX_TRANSLATION_M if rel["joint"] == "prismatic" else _MAX_ROTATION_DEG
            unit = "m" if rel["joint"] == "prismatic" else "deg"
            if rel["open"] > limit:
                raise KnowledgeBaseError(
                    f"{where}: open target {rel['open']} {unit} exceeds {limit} {unit}"
                )
            if abs(rel.get("close", 0.0)) >= rel["open"]:
                raise KnowledgeBaseError(f"{where}: close position must lie below the open one")


def _build(doc: dict) -> list[Category]:
    cats = []
    for cat in doc["categories"]:
        entries = []
        for rank, rel in enumerate(cat["relations"]):
            joint = JointType(rel["joint"])
            scale = 1.0 if joint is JointType.PRISMATIC else math.pi / 180.0
            words = tuple(dict.fromkeys([rel["primary"], *rel["words"]]))
            synonyms = tuple(dict.fromkeys([*cat["synonyms"], cat["partnet"].lower(), *words]))
            relation = KinematicRelation(
                category=cat["name"],
                primary=rel["primary"],
                anchor=rel["anchor"],
                action=Action(rel["action"]),
                joint=joint,
                axis_rule=AxisRule(rel["axis_rule"]),
                open_target=round(rel["open"] * scale, 6),
                close_target=round(rel.get("close", 0.0) * scale, 6),
                synonyms=synonyms,
                hinge=rel.get("hinge", ""),
            )
            entries.append(
                RelationEntry(
                    relation=relation,
                    id=f"{cat['name']}/{rel['primary']}",
                    rank=rank,
                    partnet_label=rel["partnet_label"],
                    words=words,
                    sources=tuple(rel["sources"]),
                    common_sense=bool(rel.get("common_sense", False)),
                    pitch=float(rel.get("pitch", 0.0)),
                    note=rel.get("note", ""),
                )
            )
        cats.append(
            Category(
                name=cat["name"],
                partnet=cat["partnet"],
                evidence=cat["evidence"],
                prior=int(cat["prior"]),
                synonyms=tuple(cat["synonyms"]),
                entries=tuple(entries),
            )
        )
    return cats


def file_sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def parse_knowledge_base(path: str | Path) -> KnowledgeBase:
    """Read, validate and build a knowledge base from ``path`` (no caching)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise KnowledgeBaseError(f"knowledge base {path}: cannot read ({e.strerror})") from e
    try:
        doc = yaml.load(raw, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError as e:
        raise KnowledgeBaseError(f"knowledge base {path}: not valid YAML: {e}") from e
    try:
        validate_document(doc)
    except KnowledgeBaseError as e:
        raise KnowledgeBaseError(f"{path.name}: {e}") from None
    return KnowledgeBase(_build(doc), path, hashlib.sha256(raw).hexdigest())


_CACHE: dict[tuple[str, float, int], KnowledgeBase] = {}


def load_knowledge_base(path: str | Path | None = None) -> KnowledgeBase:
    """The knowledge base at ``path`` (default: the packaged one), cached per file version."""
    p = Path(path) if path is not None else DEFAULT_KB_PATH
    try:
        st = p.stat()
    except OSError as e:
        raise KnowledgeBaseError(f"knowledge base {p}: cannot read ({e.strerror})") from e
    key = (str(p.resolve()), st.st_mtime, st.st_size)
    kb = _CACHE.get(key)
    if kb is None:
        kb = parse_knowledge_base(p)
        if len(_CACHE) >= 8:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = kb
    return kb
