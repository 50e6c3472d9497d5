"""The track-to-track distance the detector's graph is built on.

``d_ij`` is the time-averaged OSPA(2) base distance (Beard, Vo & Vo 2020) between the box
tracks of persons i and j, with cut-off 1 and the normalized GIoU distance
(Rezatofighi et al. 2019) as base metric:

.. math::

    d_{ij} = \\frac{1}{|F_i \\cup F_j|} \\sum_{t \\in F_i \\cup F_j} c_t, \\qquad
    c_t = \\begin{cases} (1 - \\mathrm{GIoU}(b_i^t, b_j^t)) / 2 & t \\in F_i \\cap F_j \\\\
                         1 & \\text{otherwise} \\end{cases}

where ``F_i`` is the set of frames in which person i has a box. ``d`` lies in [0, 1], is
symmetric and 0 on identical tracks; it is exactly 1 for tracks that never coexist.

**Recency weighting** (``recency_halflife`` h > 0 window frames, off by default): each frame
t of a T-frame window counts with the weight ``w_t = 2 ** (-(T - 1 - t) / h)`` (1 at the key
frame, halving every h frames back) in both sums,

.. math::

    d_{ij} = \\frac{\\sum_{t \\in F_i \\cup F_j} w_t c_t}{\\sum_{t \\in F_i \\cup F_j} w_t},

so two people who walked together and then apart read as apart once the recent frames
outweigh the old ones, where the uniform mean (the paper's, h = 0) still reads them as
close. The weights depend on the frame's place in the window only, so D stays invariant
under any map of the boxes that preserves GIoU.

On a 360-degree panorama (``window.wrap``) the GIoU is also computed with one box shifted by
one image width and the larger GIoU (smaller distance) is kept, so people on either side
of the seam are neighbours.
"""

from __future__ import annotations

import numpy as np

from .tracks import TrackWindow, WindowError

__all__ = [
    "iou",
    "giou",
    "pairwise_giou",
    "recency_weights",
    "shared_track_distance",
    "track_distance",
    "box_track_distance",
]


def iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Intersection over union of boxes ``a`` and ``b`` (xyxy), broadcast over leading dims.

    Args:
        a, b: ``float[..., 4]`` boxes.

    Returns:
        ``float[...]`` in [0, 1] (the inputs' float type, at least float32); 0 where the
        union is empty (degenerate boxes).
    """
    dtype = np.result_type(np.asarray(a).dtype, np.asarray(b).dtype, np.float32)
    a, b = np.asarray(a, dtype), np.asarray(b, dtype)
    iw = np.minimum(a[..., 2], b[..., 2]) - np.maximum(a[..., 0], b[..., 0])
    ih = np.minimum(a[..., 3], b[..., 3]) - np.maximum(a[..., 1], b[..., 1])
    inter = np.clip(iw, 0, None) * np.clip(ih, 0, None)
    union = (
        (a[..., 2] - a[..., 0]) * (a[..., 3] - a[..., 1])
        + (b[..., 2] - b[..., 0]) * (b[..., 3] - b[..., 1])
        - inter
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(union > 0, inter / union, dtype.type(0))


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


# Pair-frame blocks of about this many elements keep the scratch arrays in cache.
_BLOCK_ELEMENTS = 1 << 16


def recency_weights(T: int, halflife: float) -> np.ndarray | None:
    """``float32[T]`` frame weights ``2 ** (-(T - 1 - t) / halflife)`` (1 at the key frame, the
    last), or None for ``halflife`` 0 (uniform: the paper's mean over frames).

    Raises:
        ValueError: a negative or non-finite ``halflife``.
    """
    if not (np.isfinite(halflife) and halflife >= 0):
        raise ValueError(f"recency_weights: halflife must be >= 0 frames, got {halflife!r}")
    if halflife == 0:
        return None
    age = np.arange(T - 1, -1, -1, dtype=np.float64)  # frames before the key frame
    return np.exp2(-age / float(halflife)).astype(np.float32)


def track_distance(
    window: TrackWindow, recency_halflife: float = 0.0, frames: str = "union"
) -> np.ndarray:
    """Time-averaged OSPA(2)-GIoU distance between every pair of tracks in ``window``.

    Args:
        window: a :class:`~groupdet.tracks.TrackWindow` with n people over T frames.
        recency_halflife: 0 (the paper's uniform mean over frames) or h > 0 window frames:
            the frames weighted by :func:`recency_weights` (see the module docstring).
        frames: ``"union"`` (OSPA's, the paper's: a frame where only one of the two has a
            box counts as the cut-off 1) or ``"shared"``: the mean over the frames both are
            seen (:func:`shared_track_distance`).

    Returns:
        ``float32[n, n]`` in [0, 1]: symmetric, zero diagonal, 1 for tracks that never
        coexist. Unitless. On a wrapping window the seam is handled (see
        :func:`box_track_distance`).
    """
    wrap_width = window.image_size[0] if window.wrap else None
    weights = recency_weights(window.T, recency_halflife)
    if frames == "shared":
        return shared_track_distance(window.boxes, window.present, wrap_width, weights)
    if frames != "union":
        raise ValueError(f"track_distance: frames must be 'union' or 'shared', got {frames!r}")
    return box_track_distance(window.boxes, window.present, wrap_width, weights)


def _checked(
    boxes: np.ndarray, present: np.ndarray, weights: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """``boxes`` as ``float32[n, T, 4]``, ``present`` as ``bool[n, T]`` and ``weights`` as
    ``float32[T]`` (or None), checked.

    Raises:
        WindowError: shapes that do not match, or weights not positive and finite.
    """
    boxes = np.asarray(boxes, np.float32)
    present = np.asarray(present, bool)
    if boxes.ndim != 3 or boxes.shape[2] != 4 or present.shape != boxes.shape[:2]:
        raise WindowError(
            f"boxes [n, T, 4] and present [n, T] expected, got {boxes.shape} and {present.shape}"
        )
    if weights is not None:
        T = present.shape[1]
        weights = np.asarray(weights, np.float32)
        if weights.shape != (T,) or not (np.isfinite(weights).all() and (weights > 0).all()):
            raise WindowError(
                f"weights: expected {T} positive finite frame weights, got {weights!r}"
            )
    return boxes, present, weights


def shared_track_distance(
    boxes: np.ndarray,
    present: np.ndarray,
    wrap_width: float | None = None,
    weights: np.ndarray | None = None,
) -> np.ndarray:
    """The track distance over the frames both tracks are seen:
    ``d_ij = sum_{t in F_i & F_j} w_t c_t / sum_{t in F_i & F_j} w_t`` with ``c_t`` the
    normalized GIoU distance, 1 for tracks that share no frame.

    A track that begins inside the window (a person entering the view, or a track the
    tracker restarted) is then read by where it is, not as far from everyone in the frames
    before it began; where both tracks have a box in every frame it is
    :func:`box_track_distance` (to float rounding). Arguments and result as there;
    ``float32[T, n, n]`` of working memory.
    """
    boxes, present, weights = _checked(boxes, present, weights)
    n, T = present.shape
    if n <= 1:
        return np.zeros((n, n), np.float32)
    w = np.ones(T, np.float32) if weights is None else weights
    masked = np.where(present[..., None], boxes, np.float32(np.nan))
    c = (np.float32(1.0) - pairwise_giou(masked, wrap_width)) * np.float32(0.5)  # [T, n, n]
    both = present.T[:, :, None] & present.T[:, None, :]
    num = np.einsum("t,tij->ij", w, np.where(both, c, np.float32(0.0)))
    den = np.einsum("t,tij->ij", w, both.astype(np.float32))
    d = np.where(den > 0, num / np.where(den > 0, den, np.float32(1.0)), np.float32(1.0))
    d = np.clip(d, 0.0, 1.0).astype(np.float32)
    d = np.minimum(d, d.T)  # exact symmetry
    np.fill_diagonal(d, 0.0)
    return d


def box_track_distance(
    boxes: np.ndarray,
    present: np.ndarray,
    wrap_width: float | None = None,
    weights: np.ndarray | None = None,
) -> np.ndarray:
    """The track distance of :func:`track_distance` on raw arrays.

    Args:
        boxes: ``float32[n, T, 4]`` xyxy in any unit; ignored where absent (may be NaN),
            positive width and height where present.
        present: ``bool[n, T]``.
        wrap_width: the image width (boxes' units) if x wraps around, else None.
        weights: ``float[T]`` positive frame weights (:func:`recency_weights`), or None for
            the uniform mean (the paper's; bit for bit what it was before weights existed).

    Returns:
        ``float32[n, n]`` in [0, 1], symmetric, zero diagonal; exactly 1 for tracks that
        share no frame (also when neither has any box).

    How it is computed (no loop over pairs or frames; a loop over a few row blocks):
    with ``S_ij = sum over t in F_i & F_j of (IoU + union / hull)`` (note
    ``(1 - GIoU) / 2 = 1 - (IoU + union / hull) / 2``), the distance is
    ``d_ij = 1 - S_ij / (2 |F_i | F_j|)``, and ``|F_i | F_j| = |F_i| + |F_j| - |F_i & F_j|``
    comes from one matrix product of the presence masks. ``S`` is computed for the upper
    triangle only, in float32 and in row blocks that fit in cache. Absent boxes get x
    coordinates of +inf (row side) and -inf (column side), which makes their intersection 0
    and their hull infinite, so they contribute exactly 0 without a mask multiply.

    On a panorama the GIoU of two boxes depends on x only through the distance between
    their centres, and is non-increasing in it (both the IoU and union / hull are), so the
    best of the shifts ``{-W, 0, +W}`` is the one with the smallest ``|dx + kW|``, i.e.
    ``min(|dx|, ||dx| - W|)``: the y terms are computed once, the x terms once.
    """
    boxes, present_nt, weights = _checked(boxes, present, weights)
    n, T = present_nt.shape
    if n <= 1:
        return np.zeros((n, n), np.float32)
    f32 = np.float32
    present = present_nt.T  # bool[T, n]
    b = np.transpose(boxes, (2, 1, 0))  # [4, T, n], NaN where absent
    x1, y1, x2, y2 = (np.where(present, b[c], f32(0.0)).astype(f32) for c in range(4))
    # Dummy finite extents for absent boxes (they never matter: the x terms make the
    # pair's contribution exactly 0), positive so no division by zero can occur.
    y2 = np.where(present, y2, f32(1.0)).astype(f32)
    area = ((np.where(present, x2, f32(1.0)) - x1) * (y2 - y1)).astype(f32)
    inf = f32(np.inf)
    wrap = wrap_width is not None
    if wrap:
        width = f32(wrap_width)
        cx = (x1 + x2) * f32(0.5)
        hw = np.where(present, (x2 - x1) * f32(0.5), f32(0.5)).astype(f32)
        xa_row = np.where(present, cx, inf).astype(f32)
        xa_col = np.where(present, cx, -inf).astype(f32)
        xb_row = xb_col = hw
    else:
        xa_row = np.where(present, x1, inf).astype(f32)
        xa_col = np.where(present, x1, -inf).astype(f32)
        xb_row = np.where(present, x2, inf).astype(f32)
        xb_col = np.where(present, x2, -inf).astype(f32)

    S = np.zeros((n, n), f32)
    rows = max(1, _BLOCK_ELEMENTS // (T * n))
    scratch = np.empty((5, T * min(rows, n - 1) * n), f32)  # reused by every block
    for r0 in range(0, n - 1, rows):
        r1 = min(r0 + rows, n - 1)
        shape = (T, r1 - r0, n - r0)
        size = shape[0] * shape[1] * shape[2]
        R = (slice(None), slice(r0, r1), None)
        C = (slice(None), None, slice(r0, None))
        iw, hx, tmp, ih, hy = (scratch[q, :size].reshape(shape) for q in range(5))
        if wrap:
            # ad = circular centre distance; m = max(ad, |hw_i - hw_j|) handles nesting.
            np.subtract(xa_row[R], xa_col[C], out=tmp)
            np.abs(tmp, out=tmp)
            np.subtract(tmp, width, out=hx)
            np.abs(hx, out=hx)
            np.minimum(tmp, hx, out=tmp)
            np.subtract(xb_row[R], xb_col[C], out=hx)
            np.abs(hx, out=hx)
            np.maximum(tmp, hx, out=tmp)
            np.add(xb_row[R], xb_col[C], out=hx)  # sum of half widths
            np.subtract(hx, tmp, out=iw)
            np.add(hx, tmp, out=hx)  # hull width
        else:
            np.minimum(xb_row[R], xb_col[C], out=iw)
            np.maximum(xa_row[R], xa_col[C], out=tmp)
            np.subtract(iw, tmp, out=iw)
            np.maximum(xb_row[R], xb_col[C], out=hx)
            np.minimum(xa_row[R], xa_col[C], out=tmp)
            np.subtract(hx, tmp, out=hx)
        np.maximum(iw, f32(0.0), out=iw)
        np.minimum(y2[R], y2[C], out=ih)
        np.maximum(y1[R], y1[C], out=tmp)
        np.subtract(ih, tmp, out=ih)
        np.maximum(ih, f32(0.0), out=ih)
        np.maximum(y2[R], y2[C], out=hy)
        np.minimum(y1[R], y1[C], out=tmp)
        np.subtract(hy, tmp, out=hy)
        inter = np.multiply(iw, ih, out=iw)
        hull = np.multiply(hx, hy, out=hx)
        union = np.add(area[R], area[C], out=ih)
        np.subtract(union, inter, out=union)
        np.divide(inter, union, out=inter)  # IoU
        np.divide(union, hull, out=hull)  # union / hull
        np.add(inter, hull, out=inter)
        if weights is not None:
            np.multiply(inter, weights[:, None, None], out=inter)
        np.add.reduce(inter, axis=0, out=S[r0:r1, r0:])

    pf = present_nt.astype(f32)
    if weights is None:
        both = pf @ pf.T
        count = pf.sum(axis=1)
        floor = f32(1.0)  # a frame count: at least 1 where it matters
    else:  # the weighted size of F_i | F_j
        pw = pf * weights[None, :]
        both = pw @ pf.T
        count = pw.sum(axis=1)
        floor = f32(np.finfo(np.float32).tiny)
    # S = 0 where the two share no frame, so d = 1 there (no evidence).
    union_frames = count[:, None] + count[None, :] - both
    d = f32(1.0) - S / (f32(2.0) * np.maximum(union_frames, floor))
    d = np.triu(np.clip(d, f32(0.0), f32(1.0)), 1)
    d = d + d.T
    return d.astype(f32, copy=False)
