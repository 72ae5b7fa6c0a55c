"""Articulated objects the station can build, by category (procedural, seedable)."""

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
                "category": name,
                "primary": obj.primary,
                "anchor": obj.anchor,
                "joint": obj.joint.joint.value,
                "parts": sorted(obj.parts),
            }
        )
    return rows


__all__ = ["GeneratedObject", "JointGroundTruth", "categories", "describe_categories", "generate"]
