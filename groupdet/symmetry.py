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

``symmetry="canonical"`` is exact too at an eighth of the cost: the network reads only the
image (:func:`canonical_maps`) in which the window's net motion (:func:`net_motion`, the sum
over people of their displacement over the window) points most along +x, then most along
+y. The net motion of a turned or mirrored window is the turned or mirrored net motion, bit
for bit, so a scene and each of its images pick the same image of it. Where the choice ties
(no net motion, or motion along an axis or a diagonal) the tied images are averaged, as
``"ground"`` averages all eight; for a scene in motion there is one. It reads one view,
not the mean of eight, so its affinities are those of the plain network on that view (the
averaging's gain in F1 is not there; ``docs/detector.md``, "Latency").
``symmetry="canonical2"`` (:func:`canonical_pair_maps`) averages two images, the canonical
one and its mirror across the motion axis: exact as well, at a quarter of the cost.

An image (``units="pixels"``) has an up and a down, so it keeps its single view.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from .params import Options
from .tracks import TrackWindow

__all__ = [
    "SYMMETRIES",
    "SYMMETRY",
    "GROUND_ORDER",
    "GROUND_MAPS",
    "ground_views",
    "view_features",
    "transform_boxes",
    "transform_points",
    "net_motion",
    "canonical_maps",
    "canonical_pair_maps",
    "compose_maps",
    "canonical_image",
    "combine",
]

#: ``Detector.symmetry`` values: ``"none"`` (one view), ``"ground"`` (the mean over the eight
#: exact symmetries of a metric window) or ``"canonical"`` (the one canonical image of a
#: metric window; :func:`canonical_maps`) or ``"canonical2"`` (that image and its mirror across
#: the motion axis; :func:`canonical_pair_maps`); pixel windows keep one view.
SYMMETRIES = ("none", "ground", "canonical", "canonical2")
#: The constraint of a symmetry value.
SYMMETRY = Options(*SYMMETRIES)
#: Number of views of a metric window under ``"ground"``.
GROUND_ORDER = 8
#: The eight maps ``(quarter_turns, mirror)`` in the order of :func:`ground_views`
#: (identity first).
GROUND_MAPS = tuple((turns, mirror) for mirror in (False, True) for turns in range(4))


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


def transform_points(points: np.ndarray, quarter_turns: int, mirror: bool) -> np.ndarray:
    """Points ``float[..., 2]`` (``x, y``) under the map of :func:`transform_boxes`: mirrored
    in x (``(x, y) -> (-x, y)``) if ``mirror``, then turned by ``quarter_turns`` x 90 degrees
    (``(x, y) -> (-y, x)``); exact in floating point."""
    p = np.asarray(points)
    x, y = p[..., 0], p[..., 1]
    if mirror:
        x = -x
    for _ in range(quarter_turns % 4):
        x, y = -y, x
    return np.stack([x, y], axis=-1).astype(p.dtype, copy=False)


def net_motion(window: TrackWindow) -> np.ndarray:
    """``float64[2]`` (meters for a metric window): the sum over people of the displacement of
    their box centre from their first frame in the window to the key frame.

    Computed so that it moves with the boxes bit for bit: a centre is ``(x1 + x2) / 2`` (a
    mirror or a turn negates or swaps the two terms, which changes no rounding) and the sum
    runs over people in their order, so ``net_motion`` of a window's image under a map of
    :data:`GROUND_MAPS` is :func:`transform_points` of its ``net_motion``, exactly.
    """
    if window.n == 0:
        return np.zeros(2)
    first = np.argmax(window.present, axis=1)
    start = window.boxes[np.arange(window.n), first].astype(np.float64)
    end = window.boxes[:, -1].astype(np.float64)
    centre = lambda b: np.stack([(b[:, 0] + b[:, 2]) * 0.5, (b[:, 1] + b[:, 3]) * 0.5], axis=1)
    shift = centre(end) - centre(start)
    return np.array([math.fsum(shift[:, 0].tolist()), math.fsum(shift[:, 1].tolist())])


def canonical_maps(window: TrackWindow) -> list[tuple[int, bool]]:
    """The maps of :data:`GROUND_MAPS` that put the window's :func:`net_motion` at its
    lexicographic largest ``(x, y)`` (most along +x, then most along +y): one map for a
    window in motion off the axes and diagonals, two or more where the choice ties (all
    eight with no net motion). ``[(0, False)]`` (the window as it is) for a pixel window or
    one of nobody.

    Exactly invariant: for a window's image under any map of :data:`GROUND_MAPS`, the images
    these maps make are the images the window's own maps make, bit for bit.
    """
    if window.units != "meters" or window.n == 0:
        return [(0, False)]
    m = net_motion(window)
    images = [tuple(transform_points(m, t, f).tolist()) for t, f in GROUND_MAPS]
    best = max(images)
    return [g for g, v in zip(GROUND_MAPS, images) if v == best]


def compose_maps(first: tuple[int, bool], then: tuple[int, bool]) -> tuple[int, bool]:
    """The map of :data:`GROUND_MAPS` that does ``first``, then ``then``: bit for bit, since
    each is a negation or a swap of coordinates (a mirror after a turn is the turn the other
    way after the mirror)."""
    t1, m1 = first
    t2, m2 = then
    return ((t2 + (-t1 if m2 else t1)) % 4, m1 != m2)


#: ``(x, y) -> (x, -y)``: the mirror across the x axis, along which a canonical image's net
#: motion points.
MOTION_MIRROR = (2, True)


def canonical_pair_maps(window: TrackWindow) -> list[tuple[int, bool]]:
    """:func:`canonical_maps` and, after each, the mirror across the motion axis
    (:data:`MOTION_MIRROR`), without repeats: two maps for a window in motion off the axes
    and diagonals. Exactly invariant, as :func:`canonical_maps` is: a window's image picks the
    same canonical images, and so the same mirrors of them."""
    if window.units != "meters" or window.n == 0:
        return [(0, False)]
    maps = canonical_maps(window)
    out: list[tuple[int, bool]] = []
    for g in maps + [compose_maps(g, MOTION_MIRROR) for g in maps]:
        if g not in out:
            out.append(g)
    return out


def canonical_image(window: TrackWindow) -> TrackWindow:
    """The window's image under the first of its :func:`canonical_maps` (the window itself
    for a pixel window, one of nobody, or one already canonical): what a network trained
    on canonical images (``TrainConfig.symmetry="canonical"``) is given. Boxes only change
    (:func:`transform_boxes`, exact); ids, presence, scores and labels are kept."""
    turns, mirror = canonical_maps(window)[0]
    if not turns and not mirror:
        return window
    return replace(window, boxes=transform_boxes(window.boxes, turns, mirror))


def view_features(x: np.ndarray, maps: Sequence[tuple[int, bool]]) -> list[np.ndarray]:
    """The detector's node input of a metric window's images, from the window's own.

    Args:
        x: ``float32[n, T, C]`` (:func:`groupdet.nn.features.window_features` of a
            ``units="meters"`` window: boxes relative to the key-frame centroid, over
            ``meter_scale``, once or twice (``pixel_frame="both"``), and the presence flag).
        maps: ``(quarter_turns, mirror)`` pairs (:data:`GROUND_MAPS`).

    Returns:
        One ``float32[n, T, C]`` per map: bit for bit the node input of the window's image
        under it (the centroid of the image is the image of the centroid, and negating or
        swapping coordinates before or after subtracting it and dividing by the scale gives
        the same floats), without building the image window.
    """
    x = np.asarray(x, np.float32)
    c = x.shape[-1]  # blocks of four coordinates, then the presence flag
    return [
        np.concatenate(
            [transform_boxes(x[..., k : k + 4], t, m) for k in range(0, c - 1, 4)]
            + [x[..., c - 1 :]],
            axis=-1,
        )
        for t, m in maps
    ]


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
