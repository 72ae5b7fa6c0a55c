"""Text-prompted part segmentation (f_sem of RelAfford6D), with a simulator stand-in.

RelAfford6D prompts an open-vocabulary segmenter (SAM3) with part names. No such model ships
with weights here, so :class:`LabelImageSegmenter` answers the same query from the simulator's
label image: the station tells it which render labels belong to which named part, exactly the
knowledge a trained segmenter would bring. Anything implementing :class:`PartSegmenter` (e.g. a
wrapper around SAM3 on the RGB image) can replace it.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from relafford_drake.config import SEGMENTERS


class PartSegmenter(Protocol):
    def mask(
        self, part: str, color: np.ndarray | None, label: np.ndarray | None, **frame
    ) -> np.ndarray:
        """Boolean (H, W) mask of ``part`` in the image.

        ``frame`` carries the rest of the RGB-D frame for a segmenter that uses geometry:
        ``depth`` (H, W, metres), ``K`` (3×3 intrinsics) and ``X_WC`` (the camera's pose);
        a segmenter that needs none of them ignores them."""


def instance_masks(
    segmenter: PartSegmenter,
    part: str,
    color: np.ndarray | None,
    label: np.ndarray | None,
    **frame,
) -> list[np.ndarray]:
    """Masks of each instance of ``part``: the segmenter's own ``instances`` where it has
    one, else its one mask (all instances together)."""
    instances = getattr(segmenter, "instances", None)
    if instances is not None:
        return list(instances(part, color, label, **frame))
    mask = np.asarray(segmenter.mask(part, color, label, **frame), bool)
    return [mask] if mask.any() else []


def _words(name: str) -> set[str]:
    return set(name.lower().replace("_", " ").split())


class LabelImageSegmenter:
    """Masks from a label image, for the part names of the scene (stand-in for SAM3).

    A query matches a known part exactly, or else the part with the fewest words that contains
    all of the query's words ("handle" → "door handle"). A query with a word no part has
    matches nothing: "refrigerator body" does not match "microwave body", so an instruction
    about an object that is not in the scene fails perception instead of grasping the wrong one.
    """

    def __init__(self, part_labels: dict[str, tuple[int, ...]]):
        self._labels = {k.lower(): tuple(v) for k, v in part_labels.items()}

    @property
    def parts(self) -> list[str]:
        return sorted(self._labels)

    def resolve(self, part: str) -> str | None:
        key = part.lower().strip()
        if key in self._labels:
            return key
        query = _words(key)
        covering = sorted(
            (len(_words(name)), name) for name in self._labels if query <= _words(name)
        )
        return covering[0][1] if query and covering else None

    def mask(
        self, part: str, color: np.ndarray | None, label: np.ndarray | None, **frame
    ) -> np.ndarray:
        name = self.resolve(part)
        if label is None:
            raise ValueError("LabelImageSegmenter needs the label image")
        label = np.asarray(label).reshape(label.shape[0], label.shape[1])
        if name is None:
            return np.zeros(label.shape, bool)
        return np.isin(label, self._labels[name])

    def instances(
        self, part: str, color: np.ndarray | None, label: np.ndarray | None, **frame
    ) -> list[np.ndarray]:
        """One mask per instance of ``part`` seen in the image (a scene's two door leaves are
        one part name, two instances), as an instance-segmenting model returns them."""
        name = self.resolve(part)
        if label is None:
            raise ValueError("LabelImageSegmenter needs the label image")
        label = np.asarray(label).reshape(label.shape[0], label.shape[1])
        if name is None:
            return []
        masks = [label == value for value in self._labels[name]]
        return [m for m in masks if m.any()]


def make_segmenter(name: str, part_labels, shapes=None) -> PartSegmenter:
    """The segmenter called ``name``: ``label`` (the label-image oracle, a stand-in for a
    trained model) or ``geometric`` (RGB-D geometry, colour and priors, no simulator ground
    truth; ``shapes``, ``cube_detection.Shapes``, are the rigid tasks' known models).

    ``part_labels`` (part name → render labels, the scene's ground truth) is read by the
    oracle alone; a station without any (``None``: a hardware station) gives the oracle an
    empty vocabulary."""
    if name == "label":
        return LabelImageSegmenter(part_labels or {})
    if name == "geometric":
        from relafford_drake.perception.geometric_segmentation import GeometricSegmenter

        return GeometricSegmenter(shapes=shapes)
    raise ValueError(f"unknown segmenter {name!r}; use one of {', '.join(SEGMENTERS)}")


class PromptedMaskModel(Protocol):
    """What a text-prompted segmentation network (SAM3, Grounded-SAM, OWL-ViT + SAM) is to
    :class:`PromptedModelSegmenter`.

    Called with the colour image, (H, W, 3) uint8 RGB, row-major with the origin at the top
    left (as Drake's ``ImageRgba8U`` data without its alpha channel), and a list of part names;
    returns detections ``(prompt, mask, score)``: ``prompt`` one of the names, ``mask`` an
    (H, W) boolean array in the same pixel grid, ``score`` in [0, 1]. Several detections per
    prompt are instances (two door leaves).
    """

    def __call__(
        self, rgb: np.ndarray, prompts: list[str]
    ) -> list[tuple[str, np.ndarray, float]]: ...


class PromptedModelSegmenter:
    """A :class:`PartSegmenter` around a text-prompted mask network (see
    :class:`PromptedMaskModel`): the network runs once per frame on the frame's prompts (the
    graph's part names, else the one asked), and a part's mask is the union of its
    detections scoring at least ``min_score``. No network weights ship with this project; a
    user plugs one in, e.g. ``PromptedModelSegmenter(lambda rgb, prompts: run_sam3(...))``.

    The network segments perception's frames (which have the colour image); the tracker, which
    reads depth only, then crops each frame by the parts' predicted poses, as for the
    geometric segmenter (``segments_every_frame`` false).
    """

    segments_every_frame = False

    def __init__(self, model: PromptedMaskModel, min_score: float = 0.5):
        self._model = model
        self._min_score = min_score
        self._cache: tuple | None = None

    def resolve(self, part: str) -> str | None:
        return part.lower().strip() or None

    def _detections(self, color, prompts) -> list[tuple[str, np.ndarray, float]]:
        if color is None:
            raise ValueError("PromptedModelSegmenter needs the colour image")
        rgb = np.ascontiguousarray(np.asarray(color)[..., :3], np.uint8)
        key = (id(color), tuple(prompts))
        if self._cache is None or self._cache[0] != key:
            found = self._model(rgb, list(prompts))
            self._cache = (key, [(p.lower(), np.asarray(m, bool), float(s)) for p, m, s in found])
        return self._cache[1]

    def instances(self, part, color, label, prompts=(), **frame) -> list[np.ndarray]:
        name = part.lower().strip()
        asked = tuple(sorted({name, *(p.lower() for p in prompts)}))
        return [
            m
            for p, m, s in self._detections(color, asked)
            if p == name and s >= self._min_score and m.any()
        ]

    def mask(self, part, color, label, prompts=(), **frame) -> np.ndarray:
        masks = self.instances(part, color, label, prompts=prompts)
        if not masks:
            h, w = np.asarray(color).shape[:2]
            return np.zeros((h, w), bool)
        return np.logical_or.reduce(masks)
