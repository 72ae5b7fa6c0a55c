"""Load a PartNet-Mobility object folder into the station (``--object PATH``).

A folder holds ``mobility.urdf``, ``semantics.txt`` (``link_k <joint> <label>``),
``mobility_v2.json`` (one entry per link: parent, joint class hinge/slider/static/free/junk,
axis origin and direction, limits, and the named sub-parts), ``meta.json`` (``model_cat``) and
``textured_objs/*.obj``. What the loader fixes so that Drake simulates it:

- the root is welded to the world (``fixed_base``): nothing else holds it up;
- links without ``<inertial>`` get a mass from their meshes' bounding box (Drake would make
  them massless, which a free body cannot be);
- joints a redistributed copy turned into ``fixed`` get their class, axis and limits back from
  ``mobility_v2.json`` (a hinge with ``noLimit`` becomes continuous);
- ``semantics.txt``'s ``link_k`` is the k-th *non-junk* entry of ``mobility_v2.json``
  (docs/knowledge.md, PartNet-Mobility conventions); labels map to the knowledge base's part names;
- visuals of sub-parts named ``handle`` (their URDF visual names are ``handle-<id>``) move to a
  link of their own, welded to the moving link, so they get their own render label;
- collision is each link's meshes split into convex pieces (CoACD, cached on disk:
  ``scenes/convex.py``), so a cabinet body keeps its drawers' openings; pairs of bodies whose
  pieces still overlap in the meshes' own pose or in the start state (the task joint closed:
  some meshes were modelled open) are detected with Drake's own query and filtered (a closed
  door's handle pokes into the body; a piece bulges a little past a concave surface);
- the object is scaled to ``size`` (its largest extent, metres), yawed so that the primary
  part's face points at the robot, and set on the table;
- a joint other than the task joint whose range excludes 0 has it widened to include 0,
  where the station starts it;
- every 1-dof joint gets Coulomb-like friction and viscous damping, so that a part the robot
  does not touch stays where it is (a drop-down door does not fall open, a lid stays shut, a
  knob does not spin) while the robot can still open it.

Joint friction and damping. PartNet-Mobility joints have neither, and the dataset gives no
masses; the numbers come from what each joint carries, with the default inertias above (mass
``DENSITY`` × the bounding box of the link's meshes, its centre of mass at the box centre):

- friction = ``HOLD`` × the largest gravity load on the joint, m·g·|r⊥|·|a × z| for a hinge
  (r⊥: the centre of mass off the axis a) or m·g·|a·z| for a slider, plus a bearing term
  ``BEARING_MU``·m·g (times the radius of gyration about a hinge): the part holds any pose,
  so it stays put for a whole episode, not only a few seconds;
- damping = friction / ``VISCOUS_OMEGA`` (/ ``VISCOUS_SPEED`` for a slider): at the robot's
  slow opening speeds (≲ 0.45 rad/s) it adds a fraction of the friction.

Drake's discrete (SAP) plant simulates joint damping but not joint friction (for URDF
``<dynamics friction>`` its parser warns that MultibodyPlant "does not currently support
non-zero joint friction"), and damping alone cannot do both: holding dishwasher
11700's door (0.69 N·m of gravity when closed) to 0.01 rad over 5 s takes 345 N·m·s/rad, i.e.
155 N·m at 0.45 rad/s. So the friction is a PD-controlled actuator on the joint
(``<transmission>`` with ``drake:controller_gains`` p = 0, d = friction / ``STICK_SPEED``) whose
effort limit is the friction: SAP solves u = clamp(−d·v, ±friction) implicitly, a regularized
Coulomb friction that sticks below ``STICK_SPEED``. It is armed only while the plant's desired
state input for the object is connected (zeros; the station does this). Left unconnected in a
plant with an armed robot, Drake 1.51 aborts (``SapDriver::CalcActuation`` counts disarmed
controllers); in a plant without any (the object alone) only the damping acts.
"""

from __future__ import annotations

import dataclasses
import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from relafford_drake.errors import ModelLoadError, UnknownObjectError
from relafford_drake.graph import JointType
from relafford_drake.scenes.convex import MeshInstance, convex_pieces, mesh_vertices
from relafford_drake.scenes.objects.base import (
    GeneratedObject,
    JointGroundTruth,
    place_facing_robot,
)
from relafford_drake.scenes.sdf import STICK_SPEED

_KB = Path(__file__).resolve().parents[1] / "knowledge" / "data" / "relations.yaml"
# Density that turns a link's mesh bounding box into a mass (kg/m³): hollow appliance parts.
DENSITY = 150.0
MIN_MASS = 0.05
# Largest extent of a loaded object per PartNet category (m); others get DEFAULT_SIZE.
SIZES = {
    "Microwave": 0.5,
    "StorageFurniture": 0.6,
    "Refrigerator": 0.8,
    "Oven": 0.55,
    "Dishwasher": 0.55,
    "Safe": 0.45,
    "Laptop": 0.35,
    "Box": 0.3,
    "Toilet": 0.6,
    "Faucet": 0.25,
    "Table": 0.7,
    "Window": 0.7,
}
DEFAULT_SIZE = 0.5
# Joint friction and damping (see the module docstring): the friction holds HOLD times the
# joint's largest gravity load plus a bearing term, BEARING_MU of the weight (at the radius of
# gyration for a hinge); viscous drag equals the friction at VISCOUS_OMEGA (rad/s) or
# VISCOUS_SPEED (m/s); the friction sticks below STICK_SPEED (rad/s or m/s).
HOLD = 1.25
BEARING_MU = 0.1
VISCOUS_OMEGA = 2.0
VISCOUS_SPEED = 0.5


@dataclass
class _Entry:
    """One non-junk entry of mobility_v2.json, i.e. ``link_k``."""

    link: str
    joint: str  # hinge, slider, static, free
    label: str
    parent: int  # raw id of the parent entry (−1: root)
    origin: np.ndarray | None
    direction: np.ndarray | None
    limit: dict
    handles: list[str]


def _read_entries(folder: Path) -> list[_Entry]:
    path = folder / "mobility_v2.json"
    if not path.exists():
        return []
    raw = json.loads(path.read_text())
    entries = []
    for item in [e for e in raw if e.get("joint") != "junk"]:
        data = item.get("jointData") or {}
        axis = data.get("axis") or {}
        entries.append(
            _Entry(
                link=f"link_{len(entries)}",
                joint=item.get("joint", "static"),
                label=item.get("name", ""),
                parent=int(item.get("parent", -1)),
                origin=None if "origin" not in axis else np.asarray(axis["origin"], float),
                direction=None if "direction" not in axis else np.asarray(axis["direction"], float),
                limit=data.get("limit") or {},
                handles=[p["name"] for p in item.get("parts", []) if "handle" in p.get("name", "")],
            )
        )
    return entries


def _read_semantics(folder: Path) -> dict[str, tuple[str, str]]:
    """link name → (joint class, label) from semantics.txt."""
    out = {}
    path = folder / "semantics.txt"
    if path.exists():
        for line in path.read_text().splitlines():
            fields = line.split()
            if len(fields) >= 3:
                out[fields[0]] = (fields[1], fields[2])
    return out


def _category(folder: Path, category: str | None) -> str:
    if category:
        return category
    meta = folder / "meta.json"
    if meta.exists():
        return json.loads(meta.read_text()).get("model_cat", "")
    return ""


def _kb_category(partnet_category: str) -> dict | None:
    data = yaml.safe_load(_KB.read_text())
    key = partnet_category.lower().replace(" ", "")
    for c in data["categories"]:
        if key in (c["partnet"].lower(), c["name"].replace(" ", "")):
            return c
    return None


def _origin(el) -> tuple[np.ndarray, np.ndarray]:
    o = el.find("origin")
    if o is None:
        return np.zeros(3), np.zeros(3)
    xyz = np.array([float(v) for v in o.get("xyz", "0 0 0").split()])
    rpy = np.array([float(v) for v in o.get("rpy", "0 0 0").split()])
    return xyz, rpy


def _set_origin(el, xyz, rpy=None) -> None:
    o = el.find("origin")
    if o is None:
        o = ET.SubElement(el, "origin")
    o.set("xyz", " ".join(f"{v:.9g}" for v in xyz))
    if rpy is not None:
        o.set("rpy", " ".join(f"{v:.9g}" for v in rpy))


def _X(xyz, rpy) -> RigidTransform:
    return RigidTransform(RollPitchYaw(rpy), xyz)


class _Model:
    """The parsed URDF tree, edited in place."""

    def __init__(self, folder: Path):
        path = folder / "mobility.urdf"
        if not path.exists():
            raise UnknownObjectError(f"{str(folder)!r} has no mobility.urdf")
        self.folder = folder
        self.root = ET.parse(path).getroot()
        self.links = {link.get("name"): link for link in self.root.findall("link")}
        self.joints = self.root.findall("joint")

    def joint_to(self, child: str):
        return next((j for j in self.joints if j.find("child").get("link") == child), None)

    def parent_of(self, link: str) -> str | None:
        j = self.joint_to(link)
        return None if j is None else j.find("parent").get("link")

    def root_link(self) -> str:
        children = {j.find("child").get("link") for j in self.joints}
        roots = [n for n in self.links if n not in children]
        if len(roots) != 1:
            raise ModelLoadError(f"mobility.urdf must have one root link, found {roots}")
        return roots[0]

    def X_BaseL(self, link: str) -> RigidTransform:
        """Pose of a link in the root frame at zero joint positions."""
        X = RigidTransform()
        while (j := self.joint_to(link)) is not None:
            X = _X(*_origin(j)) @ X
            link = j.find("parent").get("link")
        return X

    def mesh_points(self, link: str, element: str = "visual"):
        """(visual element, its vertices in the link frame) for each mesh of a link."""
        out = []
        for v in self.links[link].findall(element):
            mesh = v.find("geometry/mesh")
            if mesh is None:
                continue
            scale = np.array([float(s) for s in mesh.get("scale", "1 1 1").split()])
            pts = mesh_vertices(_mesh_path(mesh)) * scale
            out.append((v, _X(*_origin(v)).multiply(pts.T).T))
        return out


def load_partnet(
    folder: str | Path,
    rng: np.random.Generator,
    category: str | None = None,
    size: float | None = None,
    z: float = 0.0,
) -> GeneratedObject:
    """A PartNet-Mobility folder as a :class:`GeneratedObject` on the station's table."""
    folder = Path(folder).expanduser().resolve()
    if not folder.is_dir():
        raise UnknownObjectError(f"PartNet-Mobility folder {str(folder)!r} does not exist")
    model = _Model(folder)
    entries = {e.link: e for e in _read_entries(folder)}
    semantics = _read_semantics(folder)
    partnet_cat = _category(folder, category)
    kb = _kb_category(partnet_cat) if partnet_cat else None

    # Mesh paths absolute, so the rewritten text parses from anywhere.
    for mesh in model.root.iter("mesh"):
        path = Path(mesh.get("filename").removeprefix("file://"))
        mesh.set("filename", (path if path.is_absolute() else folder / path).as_uri())

    # Joints the file itself leaves movable: redistributed copies (GenSim2's) keep the task
    # joint movable and fix the others, which the dataset's annotations then restore.
    movable_in_file = {
        j.find("child").get("link")
        for j in model.joints
        if j.get("type") in ("revolute", "continuous", "prismatic")
    }
    _restore_joints(model, entries)
    base = model.root_link()
    moving = [
        j.find("child").get("link")
        for j in model.joints
        if j.get("type") in ("revolute", "continuous", "prismatic")
    ]
    if not moving:
        raise ModelLoadError(f"{str(folder)!r} has no movable joint")

    # Part names from the knowledge base: label → (primary name, anchor name).
    def label_of(link: str) -> str:
        if link in semantics:
            return semantics[link][1]
        return entries[link].label if link in entries else link

    def relation_for(label: str, link: str | None = None) -> dict | None:
        """The KB relation of a semantics label ('door' also matches 'rotation_door' on a
        hinge and 'translation_door' on a slider, the KB's names when a category has both)."""
        if kb is None:
            return None
        joint = semantics.get(link, ("", ""))[0] if link else ""
        names = {label}
        if joint.startswith("hinge"):
            names.add(f"rotation_{label}")
        if joint.startswith("slider"):
            names.add(f"translation_{label}")
        for r in kb["relations"]:
            if names & set(r.get("partnet_label", "").split("|")):
                return r
        return None

    default = kb["relations"][0] if kb else None

    def task_rank(link: str) -> tuple:
        """Of several parts the instruction's relation fits (a double door's leaves): one the
        file leaves movable, then the largest."""
        pts = [p for _, p in model.mesh_points(link)]
        size = float(np.ptp(np.vstack(pts), axis=0).prod()) if pts else 0.0
        return (link not in movable_in_file, -size)

    fits = [m for m in moving if relation_for(label_of(m), m) is default]
    fits = fits or [m for m in moving if relation_for(label_of(m), m)]
    task_link = min(fits, key=task_rank) if fits else moving[0]
    relation = relation_for(label_of(task_link), task_link)
    _admit_zero_start(model, model.joint_to(task_link))

    # Handle sub-parts become their own links.
    handle_links = _split_handles(model, moving)

    # Scale: largest extent of all meshes at zero joint positions.
    pts = _all_points(model)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    target = size or SIZES.get(partnet_cat, DEFAULT_SIZE)
    s = float(target / max(hi - lo))
    _scale(model, s, lo, hi)

    _add_inertias(model)
    _add_convex_collisions(model)
    moving_set = set(moving) | set(handle_links.values())
    primary_link = handle_links.get(task_link, task_link)

    parts: dict[str, list[str]] = {}
    primary_name = relation["primary"] if relation else label_of(task_link).replace("_", " ")
    anchor_name = relation["anchor"] if relation else "body"
    for link, el in model.links.items():
        if el.find("visual") is None:
            continue
        if link == primary_link:
            parts.setdefault(primary_name, []).append(link)
        elif link in handle_links.values():
            parts.setdefault("handle", []).append(link)
        elif link in moving_set:
            name = label_of(link).removeprefix("rotation_").removeprefix("translation_")
            name = name.replace("_", " ")
            if link == task_link:
                name = name if name != primary_name else f"{name} panel"
            parts.setdefault(name, []).append(link)
        else:
            parts.setdefault(anchor_name, []).append(link)

    name = f"partnet_{folder.name}".replace("-", "_")
    model.root.set("name", name)
    model.root.set("xmlns:drake", "http://drake.mit.edu")
    text = ET.tostring(model.root, encoding="unicode")
    text = _filter_start_overlaps(text, base)

    built = _plant_from_text(text, base)
    gt, q0, X_LG, front_B, bbox = _ground_truth(
        built,
        base,
        task_link,
        primary_link,
        anchor_name,
        parts,
        slides_out=bool(relation) and relation.get("axis_rule") == "front_normal",
    )
    drag = _joint_drag(built)
    _add_joint_drag(model, drag)
    gt = dataclasses.replace(gt, damping=drag[gt.name].damping)
    if relation is not None:
        room = min(gt.upper - q0, q0 - gt.lower)
        gt = dataclasses.replace(gt, either_way=bool(room >= _opening(relation, gt.joint)))
    # The task part's twins (same label, same joint type: a double oven's other door), which
    # the instruction names as well: evaluation judges whichever of them the robot opened.
    task_type = model.joint_to(task_link).get("type")
    twins = [
        m
        for m in moving
        if m != task_link
        and label_of(m) == label_of(task_link)
        and model.joint_to(m).get("type") == task_type
    ]
    equivalents = [_twin_truth(built, base, m, gt.either_way, drag) for m in twins]
    # Yaw so that the primary's face (front_B, horizontal) points at the robot (−x of world,
    # i.e. +x of the placed frame O), and set the bounding box's bottom on the support.
    yaw_front = np.arctan2(front_B[1], front_B[0]) if np.linalg.norm(front_B[:2]) > 0.5 else 0.0
    R_OB = RotationMatrix.MakeZRotation(-yaw_front)
    lo_B, hi_B = bbox
    corners = np.array(
        [
            [x, y, zz]
            for x in (lo_B[0], hi_B[0])
            for y in (lo_B[1], hi_B[1])
            for zz in (lo_B[2], hi_B[2])
        ]
    )
    c_O = (R_OB.matrix() @ corners.T).T
    lo_O, hi_O = c_O.min(axis=0), c_O.max(axis=0)
    depth = float(hi_O[0] - lo_O[0])
    X_WO = place_facing_robot(rng, depth=depth, z=z)
    p_OB = -np.array([(lo_O[0] + hi_O[0]) / 2, (lo_O[1] + hi_O[1]) / 2, lo_O[2]])
    # Re-root: the root link's frame becomes O (footprint centre on the support, +x front), as
    # for the procedural objects, so X_WO is where the object stands.
    X_OB = RigidTransform(R_OB, p_OB)
    for j in model.joints:
        if j.find("parent").get("link") == base:
            X = X_OB @ _X(*_origin(j))
            _set_origin(j, X.translation(), RollPitchYaw(X.rotation()).vector())
    text = ET.tostring(model.root, encoding="unicode")
    text = _filter_start_overlaps(text, base, start={gt.name: q0})
    gt, *equivalents = [
        dataclasses.replace(j, axis_O=X_OB.rotation() @ j.axis_O, point_O=X_OB @ j.point_O)
        for j in (gt, *equivalents)
    ]
    return GeneratedObject(
        category=kb["name"] if kb else (partnet_cat.lower() or "partnet"),
        model_name=name,
        sdf=text,
        root_link=base,
        parts={k: tuple(v) for k, v in parts.items()},
        primary=primary_name,
        anchor=anchor_name,
        joint=gt,
        X_WO=X_WO,
        grasp_link=primary_link,
        X_LG=X_LG,
        fixed_base=True,
        footprint=(depth, float(hi_O[1] - lo_O[1])),
        q0=q0,
        equivalent_joints=tuple(equivalents),
        params={
            "folder": str(folder),
            "scale": s,
            "partnet_category": partnet_cat,
            "height": float(hi_O[2] - lo_O[2]),  # O's box is the footprint up to this
            "joint_drag": {name: dataclasses.asdict(d) for name, d in drag.items()},
            # How far the task opens the part (rad or m), from the knowledge base: what
            # placement (scenes/placement.py) makes reachable.
            **({"opening": _opening(relation, gt.joint)} if relation else {}),
        },
        model_format="urdf",
    )


def _restore_joints(model: _Model, entries: dict[str, _Entry]) -> None:
    for link, e in entries.items():
        j = model.joint_to(link)
        if j is None or e.joint not in ("hinge", "slider") or j.get("type") != "fixed":
            continue
        if e.direction is None:
            continue
        limit = e.limit
        if e.joint == "hinge":
            kind = "continuous" if limit.get("noLimit") else "revolute"
            lower, upper = np.radians(limit.get("a", 0.0)), np.radians(limit.get("b", 90.0))
        else:
            kind = "prismatic"
            lower, upper = float(limit.get("a", 0.0)), float(limit.get("b", 0.3))
        j.set("type", kind)
        for tag in ("axis", "limit"):
            for el in j.findall(tag):
                j.remove(el)
        ET.SubElement(j, "axis").set("xyz", " ".join(f"{v:.9g}" for v in e.direction))
        if kind != "continuous":
            lim = ET.SubElement(j, "limit")
            lim.set("lower", f"{min(lower, upper):.9g}")
            lim.set("upper", f"{max(lower, upper):.9g}")
        # The axis must pass through mobility_v2's origin: move the joint frame there (in the
        # parent frame) and shift the child's geometry back by the same offset.
        if e.origin is not None:
            xyz, rpy = _origin(j)
            if np.linalg.norm(rpy) < 1e-9 and np.linalg.norm(xyz - e.origin) > 1e-9:
                shift = xyz - e.origin
                _set_origin(j, e.origin, rpy)
                for el in model.links[link].findall("visual") + model.links[link].findall(
                    "collision"
                ):
                    o_xyz, o_rpy = _origin(el)
                    _set_origin(el, o_xyz + shift, o_rpy)
                for child in model.joints:
                    if child.find("parent").get("link") == link:
                        c_xyz, c_rpy = _origin(child)
                        _set_origin(child, c_xyz + shift, c_rpy)


_LIMITED = ("revolute", "prismatic")


def _admit_zero_start(model: _Model, task_joint) -> None:
    """Widen a range that excludes 0 to include it, for every joint but the task joint: the
    station starts those at 0 (the pose the meshes were modelled in), and a start outside the
    limits would be kicked back into them in one step (window 102801's second sash, 4 mm out,
    shot off at 1 m/s)."""
    for joint in model.joints:
        limit = joint.find("limit")
        if joint is task_joint or limit is None or joint.get("type") not in _LIMITED:
            continue
        lower, upper = float(limit.get("lower", 0.0)), float(limit.get("upper", 0.0))
        limit.set("lower", f"{min(lower, 0.0):.9g}")
        limit.set("upper", f"{max(upper, 0.0):.9g}")


def _split_handles(model: _Model, moving: list[str]) -> dict[str, str]:
    """Move visuals named ``handle*`` of each moving link to ``<link>_handle``."""
    out = {}
    for link in moving:
        el = model.links[link]
        handles = [v for v in el.findall("visual") if v.get("name", "").startswith("handle")]
        if not handles or len(handles) == len(el.findall("visual")):
            continue
        name = f"{link}_handle"
        new = ET.SubElement(model.root, "link", name=name)
        for v in handles:
            el.remove(v)
            new.append(v)
        joint = ET.SubElement(model.root, "joint", name=f"{name}_weld", type="fixed")
        ET.SubElement(joint, "parent", link=link)
        ET.SubElement(joint, "child", link=name)
        model.links[name] = new
        model.joints.append(joint)
        out[link] = name
    return out


def _all_points(model: _Model) -> np.ndarray:
    pts = []
    for link in model.links:
        X = model.X_BaseL(link)
        for _, p in model.mesh_points(link):
            pts.append(X.multiply(p.T).T)
    if not pts:
        raise ModelLoadError("the object has no visual meshes")
    return np.vstack(pts)


def _scale(model: _Model, s: float, lo, hi) -> None:
    for mesh in model.root.iter("mesh"):
        old = np.array([float(v) for v in mesh.get("scale", "1 1 1").split()])
        mesh.set("scale", " ".join(f"{v:.9g}" for v in old * s))
    for el in list(model.root.iter("visual")) + list(model.root.iter("collision")) + model.joints:
        if el.find("origin") is not None:
            xyz, rpy = _origin(el)
            _set_origin(el, xyz * s, rpy)
    for j in model.joints:
        lim = j.find("limit")
        if j.get("type") == "prismatic" and lim is not None:
            for k in ("lower", "upper"):
                lim.set(k, f"{float(lim.get(k, 0)) * s:.9g}")


def _add_inertias(model: _Model) -> None:
    for name, link in model.links.items():
        if link.find("inertial") is not None:
            continue
        meshes = model.mesh_points(name)
        if not meshes:
            continue  # the root: welded, so it may stay massless
        pts = np.vstack([p for _, p in meshes])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        ext = np.maximum(hi - lo, 0.01)
        m = max(MIN_MASS, DENSITY * float(np.prod(ext)))
        I = (
            m
            / 12.0
            * np.array(
                [ext[1] ** 2 + ext[2] ** 2, ext[0] ** 2 + ext[2] ** 2, ext[0] ** 2 + ext[1] ** 2]
            )
        )
        inertial = ET.Element("inertial")
        _set_origin(inertial, (lo + hi) / 2, (0, 0, 0))
        ET.SubElement(inertial, "mass", value=f"{m:.6g}")
        ET.SubElement(
            inertial,
            "inertia",
            ixx=f"{I[0]:.6g}",
            iyy=f"{I[1]:.6g}",
            izz=f"{I[2]:.6g}",
            ixy="0",
            ixz="0",
            iyz="0",
        )
        link.insert(0, inertial)


@dataclass(frozen=True)
class JointDrag:
    """The passive resistance of one object joint: N·m and N·m·s/rad (revolute) or N and
    N·s/m (prismatic)."""

    gravity: float  # the largest gravity load on the joint, over any pose of what it carries
    friction: float  # Coulomb: the most the joint resists with while it sticks
    damping: float  # viscous, on top


def _joint_drag(built) -> dict[str, JointDrag]:
    """Friction and damping of every 1-dof joint, from the mass, centre of mass and inertia
    of everything the joint carries (the bodies it moves, in the meshes' pose: the largest
    gravity load does not depend on the joint's own position)."""
    _, plant, _, instance = built
    context = plant.CreateDefaultContext()
    g = float(np.linalg.norm(plant.gravity_field().gravity_vector()))
    out = {}
    for index in plant.GetJointIndices(instance):
        joint = plant.get_joint(index)
        if joint.num_velocities() != 1 or joint.type_name() not in ("revolute", "prismatic"):
            continue
        frame = joint.frame_on_child()  # its origin lies on the axis
        M = plant.CalcSpatialInertia(
            context, frame, plant.GetBodiesKinematicallyAffectedBy([index])
        )
        m = float(M.get_mass())
        up = frame.CalcRotationMatrixInWorld(context).inverse() @ np.array([0.0, 0.0, 1.0])
        if joint.type_name() == "revolute":
            a = np.asarray(joint.revolute_axis())
            r = np.asarray(M.get_com())
            lever = float(np.linalg.norm(r - (r @ a) * a))
            gravity = m * g * lever * float(np.linalg.norm(np.cross(a, up)))
            I_a = float(a @ M.CalcRotationalInertia().CopyToFullMatrix3() @ a)
            bearing = BEARING_MU * m * g * np.sqrt(I_a / m)
            speed = VISCOUS_OMEGA
        else:
            a = np.asarray(joint.translation_axis())
            gravity = m * g * abs(float(a @ up))
            bearing = BEARING_MU * m * g
            speed = VISCOUS_SPEED
        friction = HOLD * gravity + bearing
        out[joint.name()] = JointDrag(gravity, friction, friction / speed)
    return out


def _add_joint_drag(model: _Model, drag: dict[str, JointDrag]) -> None:
    """Write ``drag`` into the URDF: ``<dynamics damping>``, and the friction as an actuator
    on the joint with PD gains (0, friction / STICK_SPEED) and effort limit = friction."""
    for joint in model.joints:
        d = drag.get(joint.get("name"))
        if d is None:
            continue
        for el in joint.findall("dynamics"):
            joint.remove(el)
        ET.SubElement(joint, "dynamics", damping=f"{d.damping:.6g}")
        limit = joint.find("limit")
        if limit is None:
            limit = ET.SubElement(joint, "limit")
        limit.set("effort", f"{d.friction:.6g}")
        transmission = ET.SubElement(model.root, "transmission", name=f"{joint.get('name')}_drag")
        ET.SubElement(transmission, "type").text = "transmission_interface/SimpleTransmission"
        ET.SubElement(transmission, "joint", name=joint.get("name"))
        actuator = ET.SubElement(transmission, "actuator", name=f"{joint.get('name')}_friction")
        ET.SubElement(
            actuator, "drake:controller_gains", p="0", d=f"{d.friction / STICK_SPEED:.6g}"
        )


def _mesh_path(mesh) -> Path:
    return Path(mesh.get("filename").removeprefix("file://"))


def _add_convex_collisions(model: _Model) -> None:
    """Replace each link's collision elements by the convex pieces of its visual meshes
    (``scenes/convex.py``: CoACD, cached), in the link frame."""
    for link in model.links.values():
        for c in link.findall("collision"):
            link.remove(c)
        instances = []
        for v in link.findall("visual"):
            mesh = v.find("geometry/mesh")
            if mesh is None:
                continue
            scale = tuple(float(x) for x in mesh.get("scale", "1 1 1").split())
            X = _X(*_origin(v)).GetAsMatrix4()
            instances.append(MeshInstance(_mesh_path(mesh), scale, X))
        if not instances:
            continue
        for k, piece in enumerate(convex_pieces(instances)):
            c = ET.SubElement(link, "collision", name=f"{link.get('name')}_piece{k}")
            geometry = ET.SubElement(c, "geometry")
            m = ET.SubElement(geometry, "mesh", filename=piece.as_uri())
            ET.SubElement(m, "drake:declare_convex")


def _plant_from_text(text: str, base: str):
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.002), builder)
    try:
        (instance,) = Parser(plant).AddModelsFromString(text, "urdf")
    except Exception as e:
        raise ModelLoadError(f"Drake cannot parse the rewritten mobility.urdf: {e}") from e
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(base, instance))
    plant.Finalize()
    diagram = builder.Build()
    return diagram, plant, scene_graph, instance


def _filter_start_overlaps(text: str, base: str, start: dict[str, float] | None = None) -> str:
    """Collision-filter every body pair whose hulls overlap at the meshes' own configuration
    (all joints at 0) or at the ``start`` one (joint name → position, e.g. the task joint at
    its closed limit when the meshes were modelled open)."""
    diagram, plant, scene_graph, instance = _plant_from_text(text, base)
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    pairs = set()
    for positions in ({}, start or {}):
        q = plant.GetPositions(plant_context) * 0.0
        for name, value in positions.items():
            q[plant.GetJointByName(name, instance).position_start()] = value
        plant.SetPositions(plant_context, q)
        query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
        inspector = query.inspector()
        for p in query.ComputePointPairPenetration():
            a = plant.GetBodyFromFrameId(inspector.GetFrameId(p.id_A)).name()
            b = plant.GetBodyFromFrameId(inspector.GetFrameId(p.id_B)).name()
            pairs.add(tuple(sorted((a, b))))
    if not pairs:
        return text
    groups = []
    for k, (a, b) in enumerate(sorted(pairs)):
        groups.append(
            f'<drake:collision_filter_group name="start_overlap_{k}">'
            f'<drake:member link="{a}"/><drake:member link="{b}"/>'
            f'<drake:ignored_collision_filter_group name="start_overlap_{k}"/>'
            "</drake:collision_filter_group>"
        )
    return text.replace("</robot>", "".join(groups) + "</robot>")


def _joint_moving(built, base, link):
    """The 1-dof joint whose child is ``link`` in :func:`_plant_from_text`'s plant ``built``:
    (the joint, its frame on the parent in the root frame X_BF, its axis in that frame, its
    lower and upper limits)."""
    _, plant, _, instance = built
    context = plant.CreateDefaultContext()
    root = plant.GetBodyByName(base, instance)
    child = plant.GetBodyByName(link, instance)
    joint = next(
        plant.get_joint(j)
        for j in plant.GetJointIndices(instance)
        if plant.get_joint(j).child_body().index() == child.index()
    )
    X_BF = joint.frame_on_parent().CalcPose(context, root.body_frame())
    revolute = joint.type_name() == "revolute"
    axis_F = np.asarray(joint.revolute_axis() if revolute else joint.translation_axis())
    lower = float(joint.position_lower_limits()[0])
    upper = float(joint.position_upper_limits()[0])
    return joint, X_BF, axis_F, lower, upper


def _ground_truth(built, base, task_link, primary_link, anchor_name, parts, slides_out=False):
    """Joint axis and point in the root frame, the nominal grasp frame on the primary link,
    the primary's outward face normal (root frame) and the object's bounding box; ``built``
    is :func:`_plant_from_text`'s plant of the object. ``slides_out``: a slider that opens
    out through its face (a drawer), not across it (a sliding window or door)."""
    diagram, plant, scene_graph, instance = built
    context = plant.CreateDefaultContext()
    root = plant.GetBodyByName(base, instance)
    joint, X_BF, axis_F, lower, upper = _joint_moving(built, base, task_link)
    kind = joint.type_name()
    inspector = scene_graph.model_inspector()

    def points_of(links):
        out = []
        for name in links:
            body = plant.GetBodyByName(name, instance)
            X_BBody = body.body_frame().CalcPose(context, root.body_frame())
            for gid in plant.GetCollisionGeometriesForBody(body):
                verts = _hull_vertices(inspector, gid)
                out.append(X_BBody.multiply(verts.T).T)
        return np.vstack(out) if out else np.zeros((0, 3))

    anchor_pts = points_of(parts[anchor_name])
    a_lo, a_hi = anchor_pts.min(axis=0), anchor_pts.max(axis=0)

    def set_task_joint(q):
        positions = plant.GetPositions(context)
        positions[joint.position_start()] = q
        plant.SetPositions(context, positions)

    # The closed pose is the most compact one: where the object's bounding box is smallest (a
    # door in its frame, a lid on its base, a drawer pushed in). The dataset's zero pose is
    # not always closed (laptop screens are modelled open; some doors are closed at a limit).
    # Candidates: the modelled pose where it lies inside the range, then the limits; within
    # 1 % the first wins. The object starts there; "opening" is the way into the range.
    limits = [q for q in (lower, upper) if np.isfinite(q)]
    if not limits or lower < 0.0 < upper:
        limits.insert(0, 0.0)
    bodies = [plant.get_body(b).name() for b in plant.GetBodyIndices(instance)]

    def box_volume(q):
        set_task_joint(q)
        pts = points_of(bodies)
        return float(np.prod(pts.max(axis=0) - pts.min(axis=0)))

    volumes = [box_volume(q) for q in limits]
    q0 = next(q for q, v in zip(limits, volumes, strict=True) if v <= 1.01 * min(volumes))
    # From a closed pose strictly inside the range, the way with more room opens.
    opens_up = q0 == lower or (q0 != upper and upper - q0 >= q0 - lower)
    set_task_joint(q0)
    primary_pts = points_of([primary_link])
    every = points_of(bodies)
    c = primary_pts.mean(axis=0)
    half = (a_hi - a_lo) / 2
    rel = (c - (a_lo + a_hi) / 2) / np.maximum(half, 1e-6)
    k = int(np.argmax(np.abs(rel)))
    n = np.zeros(3)
    n[k] = np.sign(rel[k]) or 1.0
    # A drawer's face follows from its axis, not from where its centroid sits in the anchor's
    # box: a drawer as deep as its table sits near the box's middle, nearest the top face, and
    # the object was left turned at random (20279 and 22241 stood with their drawers facing
    # away from the robot and the camera). A drawer opens out through its front, so that face
    # is normal to its (horizontal) slide, on the side it opens to.
    axis_B = X_BF.rotation() @ axis_F
    p_axis = X_BF.translation()
    sign = 1.0 if opens_up else -1.0
    v = sign * axis_B / np.linalg.norm(axis_B)
    if kind == "prismatic" and slides_out and np.linalg.norm(v[:2]) > 0.5:
        n = np.array([v[0], v[1], 0.0]) / np.linalg.norm(v[:2])
    elif kind == "prismatic":
        # A sash or a sliding door moves across its face: the face is the plate's thin side,
        # horizontal and normal to the slide (102801 stood edge-on to the robot, its slide
        # pointing at it), on the side nearer the anchor's box face.
        if abs(v[2]) > 0.9:
            candidates = [np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])]
        else:
            w = np.cross([0.0, 0.0, 1.0], v)
            candidates = [w / np.linalg.norm(w)]
        thin = min(candidates, key=lambda d: float(np.ptp(primary_pts @ d)))
        side = float(thin @ rel)
        n = thin * (np.sign(side) or 1.0)
    face_pts = primary_pts
    if kind == "revolute":
        # Where a hand pulls a hinged part: its far fifth from the hinge line, then the face
        # there; not the whole face's middle (a toilet lid's top crowds its raised hinge
        # barrels, 8 mm off the axis, and opening it there took 180 N).
        u = axis_B / np.linalg.norm(axis_B)
        r = primary_pts - p_axis
        d = np.linalg.norm(r - np.outer(r @ u, u), axis=1)
        face_pts = primary_pts[d >= d.max() - 0.2 * np.ptp(d)]
    front = np.percentile(face_pts @ n, 99.0)
    face = face_pts[face_pts @ n >= front - 0.005]
    origin = face.mean(axis=0)
    origin = origin + (front - origin @ n) * n
    zc = -n
    centred = primary_pts - primary_pts.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    x = vt[0] - (vt[0] @ zc) * zc
    if np.linalg.norm(x) < 1e-6:
        x = vt[1] - (vt[1] @ zc) * zc
    x /= np.linalg.norm(x)
    X_BG = RigidTransform(RotationMatrix(np.column_stack([x, np.cross(zc, x), zc])), origin)
    X_BP = (
        plant.GetBodyByName(primary_link, instance)
        .body_frame()
        .CalcPose(context, root.body_frame())
    )
    # Positive opens: into the range from the closed end.
    p_B = X_BF.translation()
    jt = JointType.PRISMATIC if kind == "prismatic" else JointType.REVOLUTE
    gt = JointGroundTruth(
        name=joint.name(),
        joint=jt,
        axis_O=sign * axis_B,
        point_O=p_B,
        lower=lower if np.isfinite(lower) else q0 - np.pi,
        upper=upper if np.isfinite(upper) else q0 + np.pi,
        damping=float(joint.default_damping_vector()[0]) if joint.num_velocities() else 0.0,
        sign=sign,
    )
    # The direction that must face the robot: the primary's outward face, or for a primary on
    # top (a closed lid or screen, n vertical) the horizontal direction from the hinge line to
    # the primary, so that the hinge is at the back, where lids and screens have it.
    facing = n.copy()
    if np.linalg.norm(n[:2]) <= 0.5 and jt == JointType.REVOLUTE:
        u = axis_B / np.linalg.norm(axis_B)
        r = c - p_B
        r = r - (r @ u) * u
        r[2] = 0.0
        if np.linalg.norm(r) > 1e-6:
            facing = r / np.linalg.norm(r)
    return gt, q0, X_BP.inverse() @ X_BG, facing, (every.min(axis=0), every.max(axis=0))


def _twin_truth(built, base, link, either_way, drag) -> JointGroundTruth:
    """The ground truth of the joint that moves ``link``, a twin of the task part, in the
    root frame: it starts at 0 (``_admit_zero_start`` leaves every other joint's range
    holding 0) and opens the way with more room (PartNet-Mobility models a part closed at a
    limit), either way where the task's joint does (``either_way``)."""
    joint, X_BF, axis_F, lower, upper = _joint_moving(built, base, link)
    revolute = joint.type_name() == "revolute"
    sign = 1.0 if upper >= -lower else -1.0
    jt = JointType.REVOLUTE if revolute else JointType.PRISMATIC
    return JointGroundTruth(
        name=joint.name(),
        joint=jt,
        axis_O=sign * (X_BF.rotation() @ axis_F),
        point_O=X_BF.translation(),
        lower=lower if np.isfinite(lower) else -np.pi,
        upper=upper if np.isfinite(upper) else np.pi,
        damping=drag[joint.name()].damping if joint.name() in drag else 0.0,
        sign=sign,
        either_way=either_way,
    )


def _opening(relation: dict, joint: JointType) -> float:
    """The knowledge base's default opening (deg for a hinge, m for a slider) in rad or m."""
    value = float(relation.get("open", 60.0 if joint == JointType.REVOLUTE else 0.2))
    return float(np.radians(value)) if joint == JointType.REVOLUTE else value


def _hull_vertices(inspector, geometry_id) -> np.ndarray:
    shape = inspector.GetShape(geometry_id)
    X_BG = inspector.GetPoseInFrame(geometry_id)
    hull = shape.GetConvexHull()
    verts = np.array([hull.vertex(i) for i in range(hull.num_vertices())])
    return X_BG.multiply(verts.T).T
