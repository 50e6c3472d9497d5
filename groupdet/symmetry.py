"""The exact symmetries of a top view, for a detector whose answers must not depend on them.

A metric scene (``units="meters"``: ETH/UCY footprints, simulated world exports) has no
preferred direction: turning it by 90 degrees or mirroring it maps its axis-aligned
footprint boxes onto axis-aligned boxes of the same size, and who walks with whom is the
same. These eight maps (the rotations by 0, 90, 180 and 270 degrees, each with and without
a mirror of x: the dihedral group D4) change only negations and the order of coordinates, so
they are exact in floating point.

:func:`ground_views` gives the eight images of a window and :func:`combine` averages what a
network says of them, in an order that does not depend on which image came first. A
detector that does both (``Detector(symmetry="ground")``) gives exactly the same affinity,
and so the same groups, for a scene and for any of its eight images, whatever its weights:
the set of eight views of a turned scene is the set of eight views of the scene.

An image (``units="pixels"``) has an up and a down, so it keeps its single view.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from .params import Options
from .tracks import TrackWindow

__all__ = ["SYMMETRIES", "SYMMETRY", "GROUND_ORDER", "ground_views", "transform_boxes", "combine"]

#: ``Detector.symmetry`` values: ``"none"`` (one view) or ``"ground"`` (the eight exact
#: symmetries of a metric window; one view for pixel windows).
SYMMETRIES = ("none", "ground")
#: The constraint of a symmetry value.
SYMMETRY = Options(*SYMMETRIES)
#: Number of views of a metric window under ``"ground"``.
GROUND_ORDER = 8


def transform_boxes(boxes: np.ndarray, quarter_turns: int, mirror: bool) -> np.ndarray:
    """Boxes ``float[..., 4]`` (``x1, y1, x2, y2``, meters) mirrored in x (if ``mirror``), then
    turned counter-clockwise by ``quarter_turns`` x 90 degrees about the origin.

    Exact in floating point: a mirror is ``(x, y) -> (-x, y)`` and a quarter turn
    ``(x, y) -> (-y, x)``; the corners are reordered so that ``x1 <= x2`` and ``y1 <= y2``
    still hold. NaN (absent) entries stay NaN.
    """
    b = np.asarray(boxes)
    x1, y1, x2, y2 = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    if mirror:
        x1, x2 = -x2, -x1
    for _ in range(quarter_turns % 4):
        x1, y1, x2, y2 = -y2, x1, -y1, x2
    return np.stack([x1, y1, x2, y2], axis=-1).astype(b.dtype, copy=False)


def ground_views(window: TrackWindow) -> list[TrackWindow]:
    """The window's images under the eight symmetries of the ground plane (meters), in a
    fixed order (identity first); ``[window]`` for a pixel window or one of nobody."""
    if window.units != "meters" or window.n == 0:
        return [window]
    views = [window]
    for mirror in (False, True):
        for turns in range(4):
            if mirror or turns:
                views.append(replace(window, boxes=transform_boxes(window.boxes, turns, mirror)))
    return views


def combine(affinities: Sequence[np.ndarray], counts: Sequence[float]) -> tuple[np.ndarray, float]:
    """The mean of the views' affinities ``float32[n, n]`` and of their counts.

    The values of each entry are sorted before they are summed, so the result depends on the
    set of views only, not on their order: bit for bit the same for a window and for any of
    its images under :func:`ground_views`.
    """
    stack = np.sort(np.stack([np.asarray(a, np.float32) for a in affinities]), axis=0)
    total = stack[0].astype(np.float32)
    for a in stack[1:]:
        total = total + a
    mean = (total / np.float32(len(affinities))).astype(np.float32)
    np.fill_diagonal(mean, 1.0)
    c = sorted(float(x) for x in counts)
    return mean, float(sum(c) / len(c))
