"""Visibility: which projected people the camera sees, and how much of each.

Given a camera's :class:`~simcrowd.sensors.cameras.Projection` of one frame:

1. **Range.** People farther than ``max_range`` meters, with a box shorter than
   ``min_box_height`` pixels, or without a valid projection are dropped.
2. **Truncation.** Boxes are clipped to the image (rows always; columns unless the camera
   wraps, as a 360-degree panorama does). ``in_image`` is the clipped area over the full
   area; below ``min_in_image`` the person is dropped; otherwise ``truncated`` is true when
   any part is cut off.
3. **Occlusion.** Nearer people (smaller depth) hide farther ones where their clipped
   boxes overlap. The ``visible`` fraction of a box is estimated on a ``grid x grid``
   lattice of cell centres inside it: the share of points no nearer box covers (on a
   panorama the test wraps around the seam). Cameras without depth order (an overhead
   homography) see everyone fully.
4. **Tag.** JRDB's occlusion attribute from ``visible`` with the thresholds of
   :class:`~simcrowd.sensors.config.VisibilityConfig` (defaults): ``Fully_visible`` if ``visible >= 0.9``,
   ``Mostly_visible`` if ``>= 0.5``, ``Severely_occluded`` if ``>= 0.1``, else
   ``Fully_occluded``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from groupdet.datasets.jrdb import (
    OCCLUSION_TAGS,  # indexed by the ``occlusion`` code (0 = least occluded)
)

from .cameras import Projection
from .config import VisibilityConfig

__all__ = ["OCCLUSION_TAGS", "Visibility", "visibility", "occlusion_tags", "frame_blocks"]


@dataclass(frozen=True, eq=False)
class Visibility:
    """What the camera sees of each projected person at one frame (n = projected people).

    Attributes:
        keep: ``bool[n]``, reported (in range, in the image, valid).
        boxes: ``float64[n, 4]`` xyxy pixels, clipped to the image (rows; columns too unless
            the camera wraps, where ``x2`` may exceed the width across the seam).
        in_image: ``float64[n]``, fraction of the full box inside the image.
        visible: ``float64[n]``, fraction of the in-image box not hidden by nearer people.
        occlusion: ``int8[n]``, index into :data:`OCCLUSION_TAGS`.
        truncated: ``bool[n]``, part of the box lies outside the image.
    """

    keep: np.ndarray
    boxes: np.ndarray
    in_image: np.ndarray
    visible: np.ndarray
    occlusion: np.ndarray
    truncated: np.ndarray


def occlusion_tags(visible: np.ndarray, config: VisibilityConfig) -> np.ndarray:
    """``int8[n]`` occlusion codes (see :data:`OCCLUSION_TAGS`) of visible fractions ``float[n]``."""
    v = np.asarray(visible, np.float64)
    bounds = np.array([config.severely_occluded, config.mostly_visible, config.fully_visible])
    return (3 - np.searchsorted(bounds, v, side="right")).astype(np.int8)


def frame_blocks(frame: np.ndarray, max_elements: int = 1 << 20):
    """Padded index blocks of rows that share a frame, for all-pairs work within frames.

    Args:
        frame: ``int64[m]`` frame per row, sorted (non-decreasing).
        max_elements: bound on ``G * N * N`` per block (memory).

    Yields:
        ``int64[G, N]`` row indices, ``-1`` as padding: row ``g`` lists one frame's rows.
    """
    frame = np.asarray(frame)
    if frame.size == 0:
        return
    starts = np.flatnonzero(np.r_[True, frame[1:] != frame[:-1]])
    counts = np.diff(np.r_[starts, frame.size])
    g0 = 0
    while g0 < starts.size:
        n_max = int(counts[g0])
        g1 = g0 + 1
        while g1 < starts.size:
            n_next = max(n_max, int(counts[g1]))
            if (g1 + 1 - g0) * n_next * n_next > max_elements:
                break
            n_max, g1 = n_next, g1 + 1
        k = np.arange(n_max)
        idx = starts[g0:g1, None] + k[None, :]
        yield np.where(k[None, :] < counts[g0:g1, None], idx, -1)
        g0 = g1


def _covered_fraction(
    boxes: np.ndarray, depth: np.ndarray, frame: np.ndarray, width: float, wrap: bool, grid: int
) -> np.ndarray:
    """Fraction of each box ``float[m, 4]`` covered by the boxes of nearer people of its frame.

    ``frame`` (``int64[m]``, sorted) says which rows can occlude each other."""
    m = boxes.shape[0]
    out = np.zeros(m)
    if m < 2:
        return out
    x1, y1, x2, y2 = boxes.T
    t = (np.arange(grid) + 0.5) / grid
    for idx in frame_blocks(frame):
        if idx.shape[1] < 2:
            continue
        ok = idx >= 0
        j = np.where(ok, idx, 0)
        a1, b1, a2, b2, dd = x1[j], y1[j], x2[j], y2[j], depth[j]
        # Candidate occluders: j nearer than i and boxes overlapping (also across the seam).
        yo = (b1[:, None, :] < b2[:, :, None]) & (b1[:, :, None] < b2[:, None, :])
        xo = (a1[:, None, :] < a2[:, :, None]) & (a1[:, :, None] < a2[:, None, :])
        if wrap:
            xo |= (a1[:, None, :] + width < a2[:, :, None]) | (
                a1[:, :, None] + width < a2[:, None, :]
            )
        cand = yo & xo & (dd[:, None, :] < dd[:, :, None]) & ok[:, :, None] & ok[:, None, :]
        g, a, b = np.nonzero(cand)  # row-major: the occluded row idx[g, a] is non-decreasing
        if g.size == 0:
            continue
        ii, jj = idx[g, a], idx[g, b]
        w = x2 - x1
        h = y2 - y1
        px = (x1[ii, None] + t[None, :] * w[ii, None])[:, :, None]  # [P, g, 1]
        py = (y1[ii, None] + t[None, :] * h[ii, None])[:, None, :]  # [P, 1, g]
        ox1, ox2 = x1[jj, None, None], x2[jj, None, None]
        if wrap:
            pxm = np.mod(px, width)
            inx = ((pxm >= ox1) & (pxm < ox2)) | ((pxm + width >= ox1) & (pxm + width < ox2))
        else:
            inx = (px >= ox1) & (px < ox2)
        iny = (py >= y1[jj, None, None]) & (py < y2[jj, None, None])
        cov = (inx & iny).reshape(ii.size, grid * grid)
        starts = np.flatnonzero(np.r_[True, ii[1:] != ii[:-1]])
        per_i = np.logical_or.reduceat(cov, starts, axis=0)
        out[ii[starts]] = per_i.mean(axis=1)
    return out


def visibility(
    proj: Projection,
    image_size: tuple[int, int],
    wrap: bool,
    occludes: bool,
    config: VisibilityConfig,
    frame: np.ndarray | None = None,
) -> Visibility:
    """Range, truncation and occlusion of projected people (see the module docstring).

    Args:
        proj: the camera's projection of n people (of one frame, or of many with ``frame``).
        image_size: ``(W, H)`` pixels.
        wrap: whether x wraps around at ``W`` (panorama).
        occludes: whether the camera has a depth order (False: nobody occludes anybody).
        config: thresholds.
        frame: ``int64[n]`` sorted frame per person when ``proj`` holds several frames
            (people occlude only people of their own frame); None: one frame.

    Returns:
        A :class:`Visibility` over the same n people (``keep`` marks the reported ones).
    """
    W, H = float(image_size[0]), float(image_size[1])
    b = np.asarray(proj.boxes, np.float64)
    n = b.shape[0]
    full_area = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
    clipped = b.copy()
    clipped[:, 1] = np.clip(b[:, 1], 0, H)
    clipped[:, 3] = np.clip(b[:, 3], 0, H)
    if not wrap:
        clipped[:, 0] = np.clip(b[:, 0], 0, W)
        clipped[:, 2] = np.clip(b[:, 2], 0, W)
    area = np.clip(clipped[:, 2] - clipped[:, 0], 0, None) * np.clip(
        clipped[:, 3] - clipped[:, 1], 0, None
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        in_image = np.where(full_area > 0, area / full_area, 0.0)
    keep = (
        np.asarray(proj.valid, bool)
        & np.isfinite(b).all(axis=1)
        & (b[:, 3] - b[:, 1] >= config.min_box_height)
        & (in_image >= config.min_in_image)
    )
    if occludes:
        keep &= np.asarray(proj.range) <= config.max_range
    visible = np.ones(n)
    if occludes and keep.sum() > 1:
        idx = np.flatnonzero(keep)
        fr = np.zeros(idx.size, np.int64) if frame is None else np.asarray(frame)[idx]
        visible[idx] = 1.0 - _covered_fraction(
            clipped[idx], np.asarray(proj.depth)[idx], fr, W, wrap, config.grid
        )
    return Visibility(
        keep=keep,
        boxes=clipped,
        in_image=in_image,
        visible=visible,
        occlusion=occlusion_tags(visible, config),
        truncated=in_image < 1.0 - 1e-9,
    )
