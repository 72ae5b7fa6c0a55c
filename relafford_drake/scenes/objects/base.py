"""What every articulated object generator returns, and the category registry.

A generator takes a ``numpy.random.Generator`` and returns a :class:`GeneratedObject`: the SDF
text, how it sits on the table, which link is which named part (the vocabulary of the simulated
segmenter), and the ground-truth joint. Ground truth is for evaluation and scene building only;
the pipeline never reads it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RigidTransform

from relafford_drake.errors import UnknownObjectError
from relafford_drake.graph import JointType


@dataclass(frozen=True)
class JointGroundTruth:
    """The object's task joint, in the object's root-link frame O (evaluation only)."""

    name: str
    joint: JointType
    axis_O: np.ndarray  # unit; positive coordinate opens
    point_O: np.ndarray  # a point on the axis (revolute/helical)
    lower: float
    upper: float
    damping: float
    # Sign that maps the simulator's joint coordinate to "positive opens".
    sign: float = 1.0
    # The joint starts mid-range with room for the task's opening both ways (a mixer tap's
    # lever, a swing door): it opens either way, so evaluation counts the joint's change by
    # its magnitude and the axis by its line, not its sense.
    either_way: bool = False


@dataclass(frozen=True)
class GeneratedObject:
    """One generated (or loaded) articulated object, ready to add to the station."""

    category: str
    model_name: str
    sdf: str
    root_link: str
    # Part name (the knowledge base's canonical names) -> link names that render as that part.
    parts: dict[str, tuple[str, ...]]
    primary: str
    anchor: str
    joint: JointGroundTruth
    # Pose of the root link on the table, in world.
    X_WO: RigidTransform
    # The link the suction cup welds to and the nominal grasp frame G on it (z into the part,
    # x along the part's long axis): the simulated suction cup engages near it.
    grasp_link: str
    X_LG: RigidTransform
    # Initial joint coordinate (simulator convention).
    q0: float = 0.0
    # Weld the root link to the world instead of letting it rest on the table.
    fixed_base: bool = False
    # Footprint (length along O's x, width along O's y) in metres; with X_WO above the table
    # (z > 0) the station builds a counter block of this footprint under the object.
    footprint: tuple[float, float] = (0.0, 0.0)
    params: dict = field(default_factory=dict)
    # Format of the ``sdf`` text: "sdf", or "urdf" for loaded PartNet-Mobility objects.
    model_format: str = "sdf"
    # Other joints the instruction names as well as ``joint`` (evaluation only): parts of the
    # same kind, label and joint type, such as a double oven's second door, a refrigerator's
    # freezer door or a table's other drawer. "Open the oven" is done by opening either door.
    equivalent_joints: tuple[JointGroundTruth, ...] = ()


# How far the counter block under a raised object reaches past its footprint (m): a little
# front and back, wide to the sides so an object knocked sideways stays supported.
COUNTER_MARGIN_X = 0.05
COUNTER_MARGIN_Y = 0.30


def counter_margins(X_WO: RigidTransform) -> tuple[float, float]:
    """The counter's margins along O's x and y: the wide one sideways to the robot (along
    the world's y), whichever of O's axes that is (an object set up turned a quarter)."""
    x_O = X_WO.rotation().matrix()[:, 0]
    if abs(x_O[1]) > abs(x_O[0]):
        return COUNTER_MARGIN_Y, COUNTER_MARGIN_X
    return COUNTER_MARGIN_X, COUNTER_MARGIN_Y


def turned_aside(
    X_WO: RigidTransform, footprint: tuple[float, float], rng: np.random.Generator
) -> RigidTransform:
    """``X_WO`` (its front, +x of O, facing the robot) turned a quarter about the vertical,
    to the left or right as seeded, with the face now nearest the robot where the front was:
    how a person sets up an object whose lid hinges at its back, so that the lid rises
    sideways to the arm instead of towards it (the arm's IK follows a lid rising towards it
    only part of the way, and sideways all of it: ``scenes/placement.py``)."""
    from pydrake.math import RotationMatrix

    depth, width = footprint
    yaw = np.pi / 2 if rng.uniform() < 0.5 else -np.pi / 2
    towards_robot = X_WO.rotation().matrix()[:, 0]
    p = X_WO.translation() - towards_robot * (width - depth) / 2
    return RigidTransform(RotationMatrix.MakeZRotation(yaw) @ X_WO.rotation(), p)


Generator = Callable[[np.random.Generator], GeneratedObject]
_REGISTRY: dict[str, Generator] = {}


def register(category: str):
    """Decorator: register a generator under a category name."""

    def wrap(fn: Generator) -> Generator:
        _REGISTRY[category] = fn
        return fn

    return wrap


def categories() -> list[str]:
    return sorted(_REGISTRY)


def generate(category: str, seed: int) -> GeneratedObject:
    """The object of ``category`` for ``seed`` (same seed, same object)."""
    key = category.strip().lower()
    if key not in _REGISTRY:
        raise UnknownObjectError(
            f"unknown object {category!r}; known categories: {', '.join(categories())}"
        )
    return _REGISTRY[key](np.random.default_rng(seed))


def place_facing_robot(
    rng: np.random.Generator,
    depth: float,
    distance: tuple[float, float] = (0.55, 0.65),
    lateral: tuple[float, float] = (-0.12, 0.12),
    yaw_jitter: float = 0.2,
    z: float = 0.0,
) -> RigidTransform:
    """A pose X_WO with the object's front (+x of O) facing the robot at the world origin.

    The front face lands ``distance`` metres in front of the robot base; the object is rotated
    by up to ``yaw_jitter`` rad about the vertical.
    """
    from pydrake.math import RollPitchYaw

    front = rng.uniform(*distance)
    y = rng.uniform(*lateral)
    yaw = np.pi + rng.uniform(-yaw_jitter, yaw_jitter)
    R = RollPitchYaw(0.0, 0.0, yaw)
    # O's origin is the footprint centre; its front face is depth/2 along O's +x.
    x_O = R.ToRotationMatrix().matrix()[:, 0].copy()
    p = np.array([front, y, z]) - x_O * depth / 2.0
    return RigidTransform(R, p)
