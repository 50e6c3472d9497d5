"""Group spaces: the ground a social group claims, and the tests a robot's motion is judged by.

- A **walking** group's space is the convex hull of its members' positions inflated by
  ``inflate`` = the largest member body radius + ``margin`` (a pair is a capsule, one
  member a disc).
- A **standing** group (an F-formation) claims its **o-space**: the disc around the
  members' mean position whose radius is the members' mean distance from it (the ring
  they stand on; entering it means standing between them).

Two tests per robot step, from ``a`` (the robot's position before the step) to ``b``
(after it):

- *intrusion*: ``b`` lies in the group space (a per-step inside test);
- *cut-through*: the step segment ``a``-``b`` crosses a member-to-member segment (the robot
  passed between two members) or meets the group space anywhere along it. Segment tests
  catch a fast crossing that falls between two steps, which inside tests miss.

Everything is numpy on ``float64`` arrays; lengths in meters.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

__all__ = [
    "GroupSpace",
    "group_spaces",
    "nearby_group_spaces",
    "space_events",
    "convex_hull",
    "point_segment_distance",
    "segments_intersect",
    "segment_segment_distance",
    "label_index",
    "label_sizes",
    "DEFAULT_MARGIN",
]

#: Margin (m) added to the body radius around a walking group's hull.
DEFAULT_MARGIN = 0.3


def convex_hull(points: np.ndarray) -> np.ndarray:
    """The convex hull of ``points`` ``float[k, 2]``: vertices ``float64[h, 2]`` counter-clockwise
    (Andrew's monotone chain; 1 or 2 points, or collinear points, give their extreme points)."""
    pts = np.unique(np.asarray(points, np.float64).reshape(-1, 2), axis=0)  # sorted by x, then y
    if len(pts) <= 2:
        return pts

    def half(seq):
        out: list = []
        for p in seq:
            while (
                len(out) >= 2
                and (
                    (out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                    - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])
                )
                <= 0
            ):
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1], np.float64)


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points ``p`` ``[..., 2]`` to segments ``a``-``b`` ``[..., 2]`` (broadcast)."""
    ab = b - a
    denom = np.maximum(np.einsum("...i,...i->...", ab, ab), 1e-18)
    t = np.clip(np.einsum("...i,...i->...", p - a, ab) / denom, 0.0, 1.0)
    d = p - (a + t[..., None] * ab)
    return np.sqrt(np.einsum("...i,...i->...", d, d))


#: Label indexes of the last few label arrays seen, by (dtype, shape, bytes): a scene's
#: group labels change only when somebody joins or leaves a group, so most steps find theirs.
_LABEL_CACHE: dict = {}
_LABEL_CACHE_SIZE = 8


def _label_entry(labels: np.ndarray) -> dict:
    """The cache entry of integer ``labels`` (non-empty), made on first sight: ``"all"`` the
    label index of every entry (see :func:`label_index`); ``"grouped"`` filled in by
    :func:`_grouped_index`. Its arrays are read-only (they are shared)."""
    key = (labels.dtype.str, labels.shape, labels.tobytes())
    entry = _LABEL_CACHE.get(key)
    if entry is None:
        entry = {"all": _count_labels(labels)}
        for arr in entry["all"]:
            arr.setflags(write=False)
        if len(_LABEL_CACHE) >= _LABEL_CACHE_SIZE:
            del _LABEL_CACHE[next(iter(_LABEL_CACHE))]
        _LABEL_CACHE[key] = entry
    return entry


def _count_labels(labels: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lo, hi = int(labels.min()), int(labels.max())
    if lo < -1 or hi >= 4 * labels.size + 1024:
        return np.unique(labels, return_inverse=True, return_counts=True)
    shifted = labels.astype(np.int64).ravel() + 1
    c = np.bincount(shifted)
    present = np.flatnonzero(c)
    slot = np.empty(c.shape[0], np.int64)
    slot[present] = np.arange(present.shape[0])
    return (
        (present - 1).astype(labels.dtype, copy=False),
        slot[shifted].reshape(labels.shape),
        c[present],
    )


def label_index(labels: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``np.unique(labels, return_inverse=True, return_counts=True)`` for integer labels
    ``int[n]`` (group labels, -1 alone): the sorted distinct labels, each entry's index
    into them ``int64[n]`` and their counts ``int64[L]``; by counting when the labels are
    small (>= -1 and below ``4 n + 1024``), as np.unique otherwise. Integer labels' results
    are kept for the next call with equal labels and are read-only arrays."""
    labels = np.asarray(labels)
    if labels.size == 0 or labels.dtype.kind not in "iu":
        return np.unique(labels, return_inverse=True, return_counts=True)
    return _label_entry(labels)["all"]


def _grouped_index(group: np.ndarray):
    """For group labels ``int[n]`` (-1 alone): ``(sel, labels, inv, counts, any_pair)`` with
    ``sel`` the indices of the grouped people ``int64[s]`` and ``labels, inv, counts`` the
    label index of ``group[sel]`` (as :func:`label_index`); ``None`` when nobody is grouped
    or the labels are not integers (callers fall back to the plain computation)."""
    if group.ndim != 1 or group.size == 0 or group.dtype.kind not in "iu":
        return None
    entry = _label_entry(group)
    got = entry.get("grouped")
    if got is None:
        labels, inv, counts = entry["all"]
        k = int(np.searchsorted(labels, 0))  # negative labels (-1: alone) come first
        if k:
            sel = np.flatnonzero(inv >= k)
            labels, inv, counts = labels[k:], inv[sel] - k, counts[k:]
        else:
            sel = np.arange(group.size)
        got = (sel, labels, inv, counts, bool((counts >= 2).any()))
        for arr in got[:4]:
            arr.setflags(write=False)
        entry["grouped"] = got
    return got


def label_sizes(labels: np.ndarray):
    """:func:`label_index` of group labels ``int[n]`` (-1 alone) with two more things:
    ``(labels, inv, counts, size, real)``, ``size`` ``int64[n]`` each entry's group size
    (1 for the alone, negative labels) and ``real`` ``int64[r]`` the indices into ``labels``
    of the groups of two or more (non-negative labels), ascending. Kept with the label
    index for equal labels (read-only arrays)."""
    labels = np.asarray(labels)

    def sizes(lab, inv, counts):
        return (
            lab,
            inv,
            counts,
            np.where(labels >= 0, counts[inv], 1),
            ((lab >= 0) & (counts >= 2)).nonzero()[0],
        )

    if labels.size == 0 or labels.dtype.kind not in "iu":
        return sizes(*np.unique(labels, return_inverse=True, return_counts=True))
    entry = _label_entry(labels)
    got = entry.get("sizes")
    if got is None:
        got = sizes(*entry["all"])
        for arr in got[3:]:
            arr.setflags(write=False)
        entry["sizes"] = got
    return got


def _cross(o, p, q):
    return (p[..., 0] - o[..., 0]) * (q[..., 1] - o[..., 1]) - (p[..., 1] - o[..., 1]) * (
        q[..., 0] - o[..., 0]
    )


def segments_intersect(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Whether segments ``a``-``b`` and ``c``-``d`` (``[..., 2]``, broadcast) cross or touch."""
    d1, d2 = _cross(c, d, a), _cross(c, d, b)
    d3, d4 = _cross(a, b, c), _cross(a, b, d)
    proper = (d1 * d2 < 0) & (d3 * d4 < 0)
    if proper.all():
        return proper
    # touching / collinear overlaps: an end point lies on the other segment
    eps = 1e-12
    touch = (
        ((np.abs(d1) <= eps) & (point_segment_distance(a, c, d) <= 1e-9))
        | ((np.abs(d2) <= eps) & (point_segment_distance(b, c, d) <= 1e-9))
        | ((np.abs(d3) <= eps) & (point_segment_distance(c, a, b) <= 1e-9))
        | ((np.abs(d4) <= eps) & (point_segment_distance(d, a, b) <= 1e-9))
    )
    return proper | touch


def segment_segment_distance(a, b, c, d) -> np.ndarray:
    """Distance between segments ``a``-``b`` and ``c``-``d`` (``[..., 2]``, broadcast)."""
    a, b, c, d = (np.asarray(x, np.float64) for x in (a, b, c, d))
    dist = np.minimum(
        np.minimum(point_segment_distance(a, c, d), point_segment_distance(b, c, d)),
        np.minimum(point_segment_distance(c, a, b), point_segment_distance(d, a, b)),
    )
    return np.where(segments_intersect(a, b, c, d), 0.0, dist)


def _inside_convex(points: np.ndarray, hull: np.ndarray) -> np.ndarray:
    """``bool[m]``: points ``[m, 2]`` inside the counter-clockwise convex polygon ``hull`` (>= 3 vertices)."""
    nxt = np.roll(hull, -1, axis=0)
    c = _cross(hull[None, :, :], nxt[None, :, :], points[:, None, :])
    return (c >= 0).all(axis=1)


@dataclass(frozen=True, eq=False)
class GroupSpace:
    """The space of one group (see the module doc).

    Attributes:
        label: the group's label. members: ``float64[k, 2]`` member positions.
        standing: an F-formation (o-space disc) or a walking group (inflated hull).
        centre: ``float64[2]`` the members' mean position.
        hull: ``float64[h, 2]`` convex hull of the members (counter-clockwise).
        inflate: walking: the hull's inflation (largest body radius + margin), m.
        radius: standing: the o-space disc's radius, m.
    """

    label: int
    members: np.ndarray
    standing: bool
    centre: np.ndarray
    hull: np.ndarray
    inflate: float
    radius: float

    @classmethod
    def of(
        cls,
        label: int,
        members: np.ndarray,
        body_radius: np.ndarray,
        standing: bool,
        margin: float = DEFAULT_MARGIN,
    ) -> GroupSpace:
        """The space of a group with members at ``members`` ``float[k, 2]`` and body radii ``body_radius``."""
        members = np.asarray(members, np.float64).reshape(-1, 2)
        centre = members.mean(axis=0)
        radius = float(np.linalg.norm(members - centre, axis=1).mean()) if standing else 0.0
        inflate = float(np.max(body_radius, initial=0.0)) + float(margin)
        return cls(
            int(label), members, bool(standing), centre, convex_hull(members), inflate, radius
        )

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Distance ``float64[m]`` from ``points`` ``float[m, 2]`` to the group space (0 inside)."""
        p = np.asarray(points, np.float64).reshape(-1, 2)
        if self.standing:
            return np.maximum(np.linalg.norm(p - self.centre, axis=1) - self.radius, 0.0)
        return np.maximum(self._hull_distance(p) - self.inflate, 0.0)

    def _hull_distance(self, p: np.ndarray) -> np.ndarray:
        h = self.hull
        if len(h) == 1:
            return np.linalg.norm(p - h[0], axis=1)
        a, b = h, np.roll(h, -1, axis=0)
        d = point_segment_distance(p[:, None, :], a[None], b[None]).min(axis=1)
        if len(h) >= 3:
            d = np.where(_inside_convex(p, h), 0.0, d)
        return d

    def contains(self, points: np.ndarray) -> np.ndarray:
        """``bool[m]``: which of ``points`` ``float[m, 2]`` lie in the group space."""
        p = np.asarray(points, np.float64).reshape(-1, 2)
        if self.standing:
            return np.linalg.norm(p - self.centre, axis=1) <= self.radius
        return self._hull_distance(p) <= self.inflate

    def segment_meets(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether the segment ``a``-``b`` meets the group space anywhere along it."""
        a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
        if self.standing:
            return bool(point_segment_distance(self.centre, a, b) <= self.radius)
        h = self.hull
        if len(h) == 1:
            return bool(point_segment_distance(h[0], a, b) <= self.inflate)
        if len(h) >= 3 and _inside_convex(a[None], h)[0]:
            return True
        d = segment_segment_distance(a[None], b[None], h, np.roll(h, -1, axis=0)).min()
        return bool(d <= self.inflate)

    def crosses_members(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether the segment ``a``-``b`` crosses a segment between two members."""
        k = len(self.members)
        if k < 2:
            return False
        i, j = np.triu_indices(k, 1)
        return bool(
            segments_intersect(
                np.asarray(a, np.float64),
                np.asarray(b, np.float64),
                self.members[i],
                self.members[j],
            ).any()
        )

    def cut_through(self, a: np.ndarray, b: np.ndarray) -> bool:
        """The robot's step from ``a`` to ``b`` cuts through the group (see the module doc)."""
        return self.crosses_members(a, b) or self.segment_meets(a, b)


def group_spaces(
    position: np.ndarray,
    radius: np.ndarray,
    group: np.ndarray,
    standing: np.ndarray,
    margin: float = DEFAULT_MARGIN,
) -> list[GroupSpace]:
    """The spaces of every group of two or more in a scene.

    Args:
        position: ``float[n, 2]`` everybody's position, m. radius: ``float[n]`` body radii, m.
        group: ``int[n]`` group labels, -1 alone. standing: ``bool[n]`` who stands (a group is
            a standing one when most of its members stand).
        margin: added to the body radius around walking groups, m.

    Returns:
        One :class:`GroupSpace` per label with two or more members, in label order.
    """
    group = np.asarray(group)
    labels, counts = np.unique(group[group >= 0], return_counts=True)
    out = []
    for g in labels[counts >= 2]:
        idx = np.flatnonzero(group == g)
        out.append(
            GroupSpace.of(
                int(g), position[idx], radius[idx], bool(np.mean(standing[idx]) > 0.5), margin
            )
        )
    return out


def space_events(
    spaces: Iterable[GroupSpace], before: np.ndarray, after: np.ndarray
) -> tuple[int, set]:
    """The robot's group-space events of one step.

    Args:
        spaces: the group spaces to test (e.g. :func:`nearby_group_spaces`).
        before, after: ``float[2]`` robot centre before and after the step, meters.

    Returns:
        ``(intrusions, cutting)``: how many spaces hold ``after``, and the labels of the
        spaces the step's segment cuts through (:meth:`GroupSpace.cut_through`).
    """
    inside = 0
    cutting = set()
    for gs in spaces:
        if gs.contains(after[None])[0]:
            inside += 1
        if gs.cut_through(before, after):
            cutting.add(gs.label)
    return inside, cutting


def nearby_group_spaces(
    position: np.ndarray,
    radius: np.ndarray,
    group: np.ndarray,
    standing: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    margin: float = DEFAULT_MARGIN,
) -> list[GroupSpace]:
    """:func:`group_spaces`, only of the groups whose space may reach the segment ``a``-``b``
    (a cheap vectorised cull: a group's space lies in the disc around its members' mean of
    radius farthest member + largest body radius + margin)."""
    group = np.asarray(group)
    got = _grouped_index(group)
    if got is None:
        sel = np.flatnonzero(group >= 0)
        if not sel.size:
            return []
        labels, inv, counts = label_index(group[sel])
        any_pair = bool((counts >= 2).any())
    else:
        sel, labels, inv, counts, any_pair = got
        if not sel.size:
            return []
    if not any_pair:
        return []
    L = len(labels)
    pos = position[sel]
    cen = np.empty((L, 2))
    cen[:, 0] = np.bincount(inv, pos[:, 0], L)
    cen[:, 1] = np.bincount(inv, pos[:, 1], L)
    cen /= counts[:, None]
    reach = np.zeros(L)
    np.maximum.at(reach, inv, np.hypot(*(pos - cen[inv]).T) + radius[sel])
    # point_segment_distance(cen, a, b), written out for one segment
    a = np.asarray(a, np.float64)
    ab = np.asarray(b, np.float64) - a
    denom = max(float(ab[0] * ab[0] + ab[1] * ab[1]), 1e-18)
    ap = cen - a
    t = np.clip((ap[:, 0] * ab[0] + ap[:, 1] * ab[1]) / denom, 0.0, 1.0)
    dx = cen[:, 0] - (a[0] + t * ab[0])
    dy = cen[:, 1] - (a[1] + t * ab[1])
    d = np.sqrt(dx * dx + dy * dy)
    near = (counts >= 2) & (d <= reach + margin + 1e-9)
    out = []
    for g in labels[near]:
        idx = np.flatnonzero(group == g)
        out.append(
            GroupSpace.of(
                int(g), position[idx], radius[idx], bool(np.mean(standing[idx]) > 0.5), margin
            )
        )
    return out
