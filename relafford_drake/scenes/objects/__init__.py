"""Articulated objects the station can build, by category (procedural, seedable), or loaded
from a PartNet-Mobility folder."""

import dataclasses
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform

from relafford_drake.scenes.objects import (  # noqa: F401  (each module registers itself)
    box,
    cabinet,
    dishwasher,
    faucet,
    laptop,
    microwave,
    oven,
    refrigerator,
    safe,
    table,
    toilet,
    window,
)
from relafford_drake.scenes.objects.base import (
    GeneratedObject,
    JointGroundTruth,
    categories,
    generate,
)


def describe_categories() -> list[dict]:
    """One row per category: its primary part, anchor part and joint (for ``relafford objects``)."""
    rows = []
    for name in categories():
        obj = generate(name, seed=0)
        rows.append(
            {
                # The --object name; several generators may share a knowledge-base category.
                "category": name,
                "kb_category": obj.category,
                "primary": obj.primary,
                "anchor": obj.anchor,
                "joint": obj.joint.joint.value,
                "range": [round(obj.joint.lower, 3), round(obj.joint.upper, 3)],
                "parts": sorted(obj.parts),
            }
        )
    return rows


def _with_task_opening(obj: GeneratedObject) -> GeneratedObject:
    """``obj`` with ``params["opening"]``, how far its task opens the part (rad or m): the
    knowledge base's default target for its category and primary part, as for a loaded model
    (what the set-up makes reachable); unchanged when the knowledge base has no such entry."""
    from relafford_drake.knowledge.kb import load_knowledge_base

    try:
        entry = load_knowledge_base().entry(obj.category, obj.primary)
    except KeyError:
        return obj
    opening = float(entry.relation.open_target)
    return dataclasses.replace(obj, params={**obj.params, "opening": opening})


def _placed_for_reach(obj: GeneratedObject, scenario) -> GeneratedObject:
    """A loaded model set up within the scenario robot's reach and its camera's view
    (scenes/placement.py); the placement is recorded in ``params["placement"]``."""
    from relafford_drake.scenes.cameras import camera_config
    from relafford_drake.scenes.placement import place_for_reach
    from relafford_drake.scenes.robots import robot_spec

    camera = scenario.perception.camera
    mount = scenario.cameras[camera]
    calibration = None
    if mount.parent == "world":
        _, calibration = camera_config(camera, mount, scenario.renderer)
    obj, placement = place_for_reach(obj, robot_spec(scenario.robot), calibration)
    return dataclasses.replace(obj, params={**obj.params, "placement": placement.as_dict()})


def tilted(obj: GeneratedObject, max_deg: float, seed: int) -> GeneratedObject:
    """``obj`` tilted by a seeded roll and pitch (each uniform in ±``max_deg``) about the
    centre of its footprint, and raised so that its footprint clears the table: it then
    stands on a counter block tilted with it (the station's counter follows X_WO), a wedge.
    The angles are in ``params["tilt_rpy_deg"]``."""
    from pydrake.math import RollPitchYaw, RotationMatrix

    rng = np.random.default_rng([seed, 0x711])  # its own stream: the object is unchanged
    roll, pitch = np.radians(rng.uniform(-max_deg, max_deg, size=2))
    R_tilt = RollPitchYaw(roll, pitch, 0.0).ToRotationMatrix()
    R = R_tilt @ obj.X_WO.rotation()
    length, width = obj.footprint
    corners = np.array([[sx * length / 2, sy * width / 2, 0.0] for sx in (-1, 1) for sy in (-1, 1)])
    lowest = float(np.min((R.matrix() @ corners.T)[2]))
    p = obj.X_WO.translation().copy()
    p[2] = max(p[2], 0.0) + max(0.0, -lowest) + TILT_CLEARANCE
    return dataclasses.replace(
        obj,
        X_WO=RigidTransform(RotationMatrix(R.matrix()), p),
        params={
            **obj.params,
            "tilt_rpy_deg": [round(float(np.degrees(roll)), 3), round(float(np.degrees(pitch)), 3)],
        },
    )


# How far a tilted object's lowest footprint corner stands above the table (m).
TILT_CLEARANCE = 0.02


def load_object(scenario) -> GeneratedObject:
    """The scenario's object: a procedural category by name, or a PartNet-Mobility folder
    (see scenes.partnet), in its closed or partly-open start state."""
    from relafford_drake.errors import UnknownObjectError

    folder = Path(scenario.object).expanduser()
    if folder.is_dir():
        from relafford_drake.scenes.partnet import load_partnet

        obj = load_partnet(folder, np.random.default_rng(scenario.random_seed))
        obj = _placed_for_reach(obj, scenario)
    else:
        obj = generate(scenario.object, scenario.random_seed)
        if scenario.placement == "reach":
            obj = _placed_for_reach(_with_task_opening(obj), scenario)
        elif scenario.placement != "generated":
            raise UnknownObjectError(
                f"unknown placement {scenario.placement!r}; use 'reach' or 'generated'"
            )
    offset = np.asarray(scenario.object_offset, float)
    if np.any(offset):
        obj = dataclasses.replace(obj, X_WO=RigidTransform(offset) @ obj.X_WO)
    if scenario.object_tilt_deg > 0:
        obj = tilted(obj, scenario.object_tilt_deg, scenario.random_seed)
    if scenario.object_state == "open":
        q_open = obj.params.get("q_open")
        if q_open is None:
            raise UnknownObjectError(f"object {obj.category!r} has no open start state")
        obj = dataclasses.replace(obj, q0=float(q_open) * obj.joint.sign)
    elif scenario.object_state != "closed":
        raise UnknownObjectError(
            f"unknown object_state {scenario.object_state!r}; use 'closed' or 'open'"
        )
    return obj


__all__ = [
    "GeneratedObject",
    "JointGroundTruth",
    "categories",
    "describe_categories",
    "generate",
    "load_object",
]
