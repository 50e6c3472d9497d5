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
   :class:`VisibilityConfig` (defaults): ``Fully_visible`` if ``visible >= 0.9``,
   ``Mostly_visible`` if ``>= 0.5``, ``Severely_occluded`` if ``>= 0.1``, else
   ``Fully_occluded``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cameras import Projection

__all__ = ["OCCLUSION_TAGS", "VisibilityConfig", "Visibility", "visibility", "occlusion_tags"]

#: JRDB occlusion attribute values, indexed by the ``occlusion`` code (0 = least occluded).
OCCLUSION_TAGS = ("Fully_visible", "Mostly_visible", "Severely_occluded", "Fully_occluded")


@dataclass(frozen=True)
class VisibilityConfig:
    """Which people a camera reports and how their occlusion is tagged.

    Attributes:
        max_range: meters; farther people are dropped (JRDB annotates to about 25 m).
        min_box_height: pixels; shorter boxes are dropped.
        min_in_image: fraction of the box inside the image below which a person is dropped.
        fully_visible, mostly_visible, severely_occluded: lower bounds of the visible
            fraction for the first three tags (decreasing); below the last: Fully_occluded.
        grid: lattice size per box side for the occlusion estimate (``grid**2`` points).
    """

    max_range: float = 25.0
    min_box_height: float = 10.0
    min_in_image: float = 0.25
    fully_visible: float = 0.9
    mostly_visible: float = 0.5
    severely_occluded: float = 0.1
    grid: int = 8

    def __post_init__(self) -> None:
        if not self.max_range > 0:
            raise ValueError(f"max_range: expected > 0 meters, got {self.max_range}")
        if not self.min_box_height >= 0:
            raise ValueError(f"min_box_height: expected >= 0 pixels, got {self.min_box_height}")
        if not 0 < self.min_in_image <= 1:
            raise ValueError(f"min_in_image: expected a fraction in (0, 1], got {self.min_in_image}")
        if not 1 >= self.fully_visible > self.mostly_visible > self.severely_occluded > 0:
            raise ValueError(
                "fully_visible > mostly_visible > severely_occluded > 0 (fractions) expected, got "
                f"{self.fully_visible}, {self.mostly_visible}, {self.severely_occluded}"
            )
        if not (isinstance(self.grid, int) and 2 <= self.grid <= 32):
            raise ValueError(f"grid: expected an int in [2, 32], got {self.grid!r}")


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


def _covered_fraction(boxes: np.ndarray, depth: np.ndarray, width: float, wrap: bool, grid: int) -> np.ndarray:
    """Fraction of each box ``float[m, 4]`` covered by the boxes of nearer people."""
    m = boxes.shape[0]
    out = np.zeros(m)
    if m < 2:
        return out
    x1, y1, x2, y2 = boxes.T
    # Candidate occluders: j nearer than i and boxes overlapping (also across the seam).
    yo = (y1[None, :] < y2[:, None]) & (y1[:, None] < y2[None, :])
    xo = (x1[None, :] < x2[:, None]) & (x1[:, None] < x2[None, :])
    if wrap:
        xo |= (x1[None, :] + width < x2[:, None]) | (x1[:, None] + width < x2[None, :])
    cand = yo & xo & (depth[None, :] < depth[:, None])
    ii, jj = np.nonzero(cand)  # row-major: ii sorted
    if ii.size == 0:
        return out
    t = (np.arange(grid) + 0.5) / grid
    w = x2 - x1
    h = y2 - y1
    px = (x1[ii, None] + t[None, :] * w[ii, None])[:, :, None]  # [P, g, 1]
    py = (y1[ii, None] + t[None, :] * h[ii, None])[:, None, :]  # [P, 1, g]
    ox1, ox2 = x1[jj, None, None], x2[jj, None, None]
    inx = (px >= ox1) & (px < ox2)
    if wrap:
        pxm = np.mod(px, width)
        inx = ((pxm >= ox1) & (pxm < ox2)) | ((pxm + width >= ox1) & (pxm + width < ox2))
    iny = (py >= y1[jj, None, None]) & (py < y2[jj, None, None])
    cov = (inx & iny).reshape(ii.size, grid * grid)
    starts = np.flatnonzero(np.r_[True, ii[1:] != ii[:-1]])
    per_i = np.logical_or.reduceat(cov, starts, axis=0)
    out[ii[starts]] = per_i.mean(axis=1)
    return out


def visibility(proj: Projection, image_size: tuple[int, int], wrap: bool, occludes: bool, config: VisibilityConfig) -> Visibility:
    """Range, truncation and occlusion of one frame's projected people (see the module docstring).

    Args:
        proj: the camera's projection of n people.
        image_size: ``(W, H)`` pixels.
        wrap: whether x wraps around at ``W`` (panorama).
        occludes: whether the camera has a depth order (False: nobody occludes anybody).
        config: thresholds.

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
    area = np.clip(clipped[:, 2] - clipped[:, 0], 0, None) * np.clip(clipped[:, 3] - clipped[:, 1], 0, None)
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
        visible[idx] = 1.0 - _covered_fraction(clipped[idx], np.asarray(proj.depth)[idx], W, wrap, config.grid)
    return Visibility(
        keep=keep,
        boxes=clipped,
        in_image=in_image,
        visible=visible,
        occlusion=occlusion_tags(visible, config),
        truncated=in_image < 1.0 - 1e-9,
    )
