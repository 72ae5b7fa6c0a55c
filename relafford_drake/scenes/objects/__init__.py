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


__all__ = ["GeneratedObject", "JointGroundTruth", "categories", "describe_categories", "generate"]
