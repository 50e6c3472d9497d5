"""The track-to-track distance the detector's graph is built on.

``d_ij`` is the time-averaged OSPA(2) base distance (Beard, Vo & Vo 2020) between the box
tracks of persons i and j, with cut-off 1 and the normalized GIoU distance
(Rezatofighi et al. 2019) as base metric:

.. math::

    d_{ij} = \\frac{1}{|F_i \\cup F_j|} \\sum_{t \\in F_i \\cup F_j} c_t, \\qquad
    c_t = \\begin{cases} (1 - \\mathrm{GIoU}(b_i^t, b_j^t)) / 2 & t \\in F_i \\cap F_j \\\\
                         1 & \\text{otherwise} \\end{cases}

where ``F_i`` is the set of frames in which person i has a box. ``d`` lies in [0, 1], is
symmetric and 0 on identical tracks; it is exactly 1 for tracks that never coexist. On a
360-degree panorama (``window.wrap``) the GIoU is also computed with one box shifted by
one image width and the larger GIoU (smaller distance) is kept, so people on either side
of the seam are neighbours.
"""

from __future__ import annotations

import numpy as np

from .tracks import TrackWindow

__all__ = ["giou", "pairwise_giou", "track_distance"]


def giou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Generalized IoU of boxes ``a`` and ``b`` (xyxy), broadcast over leading dims.

    Args:
        a, b: ``float[..., 4]`` boxes with positive width and height.

    Returns:
        ``float[...]`` in [-1, 1].
    """
    dtype = np.result_type(np.asarray(a).dtype, np.asarray(b).dtype, np.float32)
    a, b = np.asarray(a, dtype), np.asarray(b, dtype)
    ix1 = np.maximum(a[..., 0], b[..., 0])
    iy1 = np.maximum(a[..., 1], b[..., 1])
    ix2 = np.minimum(a[..., 2], b[..., 2])
    iy2 = np.minimum(a[..., 3], b[..., 3])
    inter = np.clip(ix2 - ix1, 0, None) * np.clip(iy2 - iy1, 0, None)
    area_a = (a[..., 2] - a[..., 0]) * (a[..., 3] - a[..., 1])
    area_b = (b[..., 2] - b[..., 0]) * (b[..., 3] - b[..., 1])
    union = area_a + area_b - inter
    hull = (np.maximum(a[..., 2], b[..., 2]) - np.minimum(a[..., 0], b[..., 0])) * (
        np.maximum(a[..., 3], b[..., 3]) - np.minimum(a[..., 1], b[..., 1])
    )
    return inter / union - (hull - union) / hull


def pairwise_giou(boxes: np.ndarray, wrap_width: float | None = None) -> np.ndarray:
    """GIoU between all pairs of boxes at each frame.

    Args:
        boxes: ``float32[n, T, 4]`` xyxy (NaN where absent).
        wrap_width: image width in the boxes' units if x wraps around (panorama), else None.

    Returns:
        ``float32[T, n, n]``; NaN where either box is absent.
    """
    bt = np.ascontiguousarray(np.transpose(np.asarray(boxes, np.float32), (1, 0, 2)))  # [T, n, 4]
    a, b = bt[:, :, None, :], bt[:, None, :, :]
    g = giou(a, b)
    if wrap_width:
        shift = np.array([wrap_width, 0, wrap_width, 0], np.float32)
        # Shifting b right by W covers "a left of the seam, b right of it"; shifting b left
        # by W covers the mirror case. Only the nearer copy matters.
        g = np.fmax(g, giou(a, b + shift))
        g = np.fmax(g, giou(a, b - shift))
    return g.astype(np.float32, copy=False)


def track_distance(window: TrackWindow) -> np.ndarray:
    """Time-averaged OSPA(2)-GIoU distance between every pair of tracks in ``window``.

    Args:
        window: a :class:`~groupdet.tracks.TrackWindow` with n people over T frames.

    Returns:
        ``float32[n, n]`` in [0, 1]: symmetric, zero diagonal, 1 for tracks that never
        coexist. Unitless.
    """
    n = window.n
    if n == 0:
        return np.zeros((0, 0), np.float32)
    wrap_width = window.image_size[0] if window.wrap else None
    g = pairwise_giou(window.boxes, wrap_width)  # [T, n, n]
    pt = window.present.T  # [T, n]
    both = pt[:, :, None] & pt[:, None, :]
    either = pt[:, :, None] | pt[:, None, :]
    cost = np.where(both, (1.0 - g) * 0.5, np.float32(1.0))
    cost = np.where(either, cost, np.float32(0.0))
    d = cost.sum(axis=0) / either.sum(axis=0)
    d = np.clip(d, 0.0, 1.0).astype(np.float32)
    d = (d + d.T) * np.float32(0.5)  # remove float asymmetry
    np.fill_diagonal(d, 0.0)
    return d
