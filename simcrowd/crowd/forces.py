"""Steering forces as pure array functions (mass-normalised: m/s^2).

Every force takes per-person arrays and returns ``float64[n, 2]``; neighbours come from a
radius search (:func:`neighbour_pairs`, a scipy ``cKDTree``), never all pairs, so a step
costs O(n log n). The model:

- driving (Helbing & Molnar 1995): relaxation towards the desired velocity,
  ``(v0_i e_i - v_i) / tau``; the desired speed is capped by the free space ahead
  (:func:`headway`, after the collision-free speed model of Tordeux, Chraibi & Seyfried 2016:
  ``v <= gap / T``), which gives a realistic speed-density relation;
- pedestrian repulsion (Helbing et al. 2000): ``A exp((r_ij - d_ij) / B) n_ij``, weighted by
  an anisotropy ``lambda + (1 - lambda) (1 + cos phi) / 2`` (people react less to what is
  behind them);
- wall repulsion: the same exponential from the nearest point of every segment within reach;
- group forces (Moussaid, Perozo, Garnier, Helbing & Theraulaz 2010, PLoS ONE 5(4) e10047):
  gaze ``-beta1 alpha_i v_i`` (slow down when the group's centre leaves the vision field),
  attraction ``beta2 U_i`` to the group's centre beyond ``(N - 1) / 2`` m, repulsion
  ``beta3 W_ik`` between members closer than ``r_i + r_k + d0``. These make pairs walk
  abreast, triples in a V or a line, and groups stretch when space is short.

Contacts are not modelled here: the physics engine (:mod:`simcrowd.crowd.world`) resolves them.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

__all__ = [
    "neighbour_pairs",
    "driving",
    "headway",
    "pair_repulsion",
    "evasion",
    "segment_distance",
    "wall_repulsion",
    "group_gaze",
    "group_attraction",
    "group_repulsion",
    "unit",
    "clip_ufunc",
]


try:  # the ufunc np.clip applies (no argument checks around it): the same values, faster
    from numpy._core.umath import clip as clip_ufunc
except ImportError:  # numpy < 2
    clip_ufunc = np.clip


def unit(v: np.ndarray, eps: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors and norms of ``float[..., 2]`` vectors (zero vectors stay zero)."""
    norm = np.sqrt(np.einsum("...i,...i->...", v, v))
    return v / np.maximum(norm, eps)[..., None], norm


def neighbour_pairs(position: np.ndarray, cutoff: float) -> np.ndarray:
    """Index pairs ``int64[m, 2]`` (i < j) of people closer than ``cutoff`` m.

    ``position`` is ``float[n, 2]`` meters. The order is deterministic for a given input.
    """
    if position.shape[0] < 2:
        return np.zeros((0, 2), np.int64)
    return cKDTree(position).query_pairs(cutoff, output_type="ndarray").astype(np.int64, copy=False)


def driving(velocity: np.ndarray, desired_velocity: np.ndarray, tau: float) -> np.ndarray:
    """Relaxation ``(v_des - v) / tau``: ``float[n, 2]`` m/s in, m/s^2 out; ``tau`` seconds."""
    return (desired_velocity - velocity) / tau


def headway(
    position: np.ndarray,
    direction: np.ndarray,
    radius: np.ndarray,
    pairs: np.ndarray,
    velocity: np.ndarray,
    min_along: float = 0.1,
) -> np.ndarray:
    """Free distance ahead of each person, ``float64[n]`` meters (inf when the path is clear).

    The gap to the nearest neighbour ``j`` in the person's path who walks the same way: ahead
    along the unit walking ``direction`` ``float[n, 2]``, laterally closer than ``r_i + r_j``,
    with a velocity (``float[n, 2]`` m/s) of at least ``min_along`` m/s along that direction.
    The gap is the distance between the two bodies' edges (0 when touching). Oncoming and
    standing people do not count: one steps around them (repulsion and :func:`evasion`)
    instead of waiting for them.
    """
    n = position.shape[0]
    gap = np.full(n, np.inf)
    if pairs.shape[0] == 0:
        return gap
    i0, j0 = pairs[:, 0], pairs[:, 1]
    dx = position[j0, 0] - position[i0, 0]
    dy = position[j0, 1] - position[i0, 1]
    rsum = radius[i0] + radius[j0]
    edge = np.maximum(np.sqrt(dx * dx + dy * dy) - rsum, 0.0)
    for a, b, sgn in ((i0, j0, 1.0), (j0, i0, -1.0)):
        ex, ey = direction[a, 0], direction[a, 1]
        ahead = sgn * (dx * ex + dy * ey)
        lateral = np.abs(ex * dy - ey * dx)
        along = velocity[b, 0] * ex + velocity[b, 1] * ey
        hit = (ahead > 0) & (lateral < rsum) & (along > min_along)
        if hit.any():
            np.minimum.at(gap, a[hit], edge[hit])
    return gap


def pair_repulsion(
    position: np.ndarray,
    direction: np.ndarray,
    radius: np.ndarray,
    pairs: np.ndarray,
    strength: float,
    range_: float,
    anisotropy: float,
    pair_weight: np.ndarray | None = None,
) -> np.ndarray:
    """Pedestrian repulsion ``float64[n, 2]`` m/s^2.

    ``f_i += A w_i exp((r_i + r_j - d_ij) / B) n_ij`` for each pair, ``n_ij`` the unit vector
    from ``j`` to ``i``, ``w_i = lambda + (1 - lambda) (1 + cos phi_ij) / 2`` with ``phi_ij``
    the angle between ``direction[i]`` (unit, ``float[n, 2]``) and the direction to ``j``.
    With ``anisotropy`` (lambda) 1 the pair forces are equal and opposite.

    Args:
        position: ``float[n, 2]`` meters. radius: ``float[n]`` meters.
        pairs: ``int[m, 2]`` from :func:`neighbour_pairs`.
        strength: A in m/s^2. range_: B in meters. anisotropy: lambda in [0, 1].
        pair_weight: optional ``float[m]`` factor per pair (0 switches a pair off).
    """
    n = position.shape[0]
    force = np.zeros((n, 2))
    if pairs.shape[0] == 0:
        return force
    i, j = pairs[:, 0], pairs[:, 1]
    nij, dist = unit(position[i] - position[j])
    mag = strength * np.exp((radius[i] + radius[j] - dist) / range_)
    if pair_weight is not None:
        mag = mag * pair_weight
    # cos phi for i looking at j is e_i . (-n_ij); for j looking at i it is e_j . n_ij.
    cos_i = -np.einsum("ij,ij->i", direction[i], nij)
    cos_j = np.einsum("ij,ij->i", direction[j], nij)
    w_i = anisotropy + (1 - anisotropy) * 0.5 * (1 + cos_i)
    w_j = anisotropy + (1 - anisotropy) * 0.5 * (1 + cos_j)
    fi = (mag * w_i)[:, None] * nij
    fj = -(mag * w_j)[:, None] * nij
    for k in range(2):
        force[:, k] = np.bincount(i, fi[:, k], n) + np.bincount(j, fj[:, k], n)
    return force


def evasion(
    position: np.ndarray,
    direction: np.ndarray,
    velocity: np.ndarray,
    radius: np.ndarray,
    pairs: np.ndarray,
    desired_speed: np.ndarray,
    strength: float,
    range_: float,
    cone: float = 0.5,
    margin: float = 0.2,
) -> np.ndarray:
    """Sidestep people in one's path who are oncoming or slower, ``float64[n, 2]`` m/s^2.

    For person ``i`` walking along the unit ``direction[i]``, a neighbour ``j`` is in the
    way when it is ahead (``cos`` of the bearing above ``cone``), laterally closer than
    ``r_i + r_j + margin`` and slower along ``e_i`` than ``desired_speed[i] - 0.2`` m/s
    (oncoming people always are). ``i`` then steps sideways, away from the side ``j`` is on
    (to its right when ``j`` is straight ahead: the keep-right convention that makes lanes
    form in counter-flows), with ``A exp((r_i + r_j - d) / B)``. ``velocity`` ``float[n, 2]``
    m/s, ``desired_speed`` ``float[n]`` m/s.
    """
    n = position.shape[0]
    force = np.zeros((n, 2))
    if pairs.shape[0] == 0:
        return force
    i0, j0 = pairs[:, 0], pairs[:, 1]
    dx = position[j0, 0] - position[i0, 0]
    dy = position[j0, 1] - position[i0, 1]
    dist = np.sqrt(dx * dx + dy * dy)
    rsum = radius[i0] + radius[j0]
    near = np.exp((rsum - dist) / range_) * strength
    for i, j, sgn in ((i0, j0, 1.0), (j0, i0, -1.0)):
        ex, ey = direction[i, 0], direction[i, 1]
        ahead = sgn * (dx * ex + dy * ey)
        side = sgn * (ex * dy - ey * dx)  # > 0: j is on i's left
        slower = velocity[j, 0] * ex + velocity[j, 1] * ey < desired_speed[i] - 0.2
        hit = (ahead > cone * dist) & (np.abs(side) < rsum + margin) & slower
        if not hit.any():
            continue
        ih = i[hit]
        mag = near[hit] * np.where(side[hit] < -0.05, 1.0, -1.0)  # +1: step left, -1: step right
        force[:, 0] += np.bincount(ih, -mag * ey[hit], n)
        force[:, 1] += np.bincount(ih, mag * ex[hit], n)
    return force


def segment_distance(
    position: np.ndarray, a: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Vectors ``float[n, m, 2]`` from the nearest point of each segment to each position, and their norms."""
    ab = b - a  # [m, 2]
    ll = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12)
    ap = position[:, None, :] - a[None, :, :]  # [n, m, 2]
    t = np.clip(np.einsum("nmi,mi->nm", ap, ab) / ll, 0.0, 1.0)
    diff = ap - t[..., None] * ab[None, :, :]
    return diff, np.sqrt(np.einsum("nmi,nmi->nm", diff, diff))


def wall_repulsion(
    position: np.ndarray,
    radius: np.ndarray,
    seg_a: np.ndarray,
    seg_b: np.ndarray,
    strength: float,
    range_: float,
    cutoff: float,
) -> np.ndarray:
    """Wall repulsion ``float64[n, 2]`` m/s^2: ``A exp((r_i - d_iw) / B)`` away from each segment within ``cutoff`` m.

    Args:
        position: ``float[n, 2]`` meters. radius: ``float[n]`` meters.
        seg_a, seg_b: ``float[m, 2]`` segment end points in meters.
        strength: A in m/s^2. range_: B in meters.
    """
    n = position.shape[0]
    force = np.zeros((n, 2))
    if n == 0 or seg_a.shape[0] == 0:
        return force
    px, py = position[:, 0], position[:, 1]
    for (ax, ay), (bx, by) in zip(seg_a.tolist(), seg_b.tolist()):
        # only people within reach of the segment's bounding box
        near = np.flatnonzero(
            (px > min(ax, bx) - cutoff)
            & (px < max(ax, bx) + cutoff)
            & (py > min(ay, by) - cutoff)
            & (py < max(ay, by) + cutoff)
        )
        if near.size == 0:
            continue
        ux, uy = bx - ax, by - ay
        ll = max(ux * ux + uy * uy, 1e-12)
        qx, qy = px[near] - ax, py[near] - ay
        t = np.clip((qx * ux + qy * uy) / ll, 0.0, 1.0)
        dx, dy = qx - t * ux, qy - t * uy
        dist = np.sqrt(dx * dx + dy * dy)
        mag = np.where(
            dist < cutoff, strength * np.exp((radius[near] - dist) / range_), 0.0
        ) / np.maximum(dist, 1e-9)
        force[near, 0] += mag * dx
        force[near, 1] += mag * dy
    return force


def _group_totals(position: np.ndarray, group: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Members per group ``float64[G]`` and the sum of their positions ``float64[G, 2]``.

    ``group``: ``int[n]`` dense group index, -1 for none; requires at least one member.
    """
    member = group >= 0
    g = group[member]
    n_groups = int(group.max()) + 1
    count = np.bincount(g, minlength=n_groups).astype(float)
    total = np.stack(
        [np.bincount(g, position[member, k], n_groups) for k in range(position.shape[1])], axis=1
    )
    return count, total


def group_gaze(
    position: np.ndarray,
    velocity: np.ndarray,
    direction: np.ndarray,
    group: np.ndarray,
    strength: float,
    half_angle: float,
) -> np.ndarray:
    """Moussaid's gaze force ``-beta1 alpha_i v_i``, ``float64[n, 2]`` m/s^2.

    ``alpha_i`` (radians) is how far the head must turn beyond ``half_angle`` (the vision
    field's half width) to see the centre of the other members of ``i``'s group, looking
    along ``direction[i]``. ``group``: ``int[n]`` dense group index, -1 for none (no force).
    """
    n = position.shape[0]
    force = np.zeros((n, 2))
    member = group >= 0
    if not member.any():
        return force
    count, total = _group_totals(position, group)
    gi = group[member]
    others = count[gi] - 1
    ok = others > 0
    idx = np.flatnonzero(member)[ok]
    centre = (total[gi[ok]] - position[idx]) / others[ok][:, None]
    to_c, _ = unit(centre - position[idx])
    cosang = np.clip(np.einsum("ij,ij->i", to_c, direction[idx]), -1.0, 1.0)
    alpha = np.maximum(np.arccos(cosang) - half_angle, 0.0)
    force[idx] = -strength * alpha[:, None] * velocity[idx]
    return force


def group_attraction(
    position: np.ndarray, group: np.ndarray, strength: float, reach: float = 0.5
) -> np.ndarray:
    """Attraction ``beta2 U_i`` to the group's centre of mass, ``float64[n, 2]`` m/s^2.

    Acts when ``i`` is farther than ``(N - 1) reach`` m (Moussaid et al.: ``(N - 1) / 2``) from
    the centre of its group of ``N`` (``group``: ``int[n]`` dense index, -1 none). ``U_i`` is
    the unit vector to the centre.
    """
    n = position.shape[0]
    force = np.zeros((n, 2))
    member = group >= 0
    if not member.any():
        return force
    count, total = _group_totals(position, group)
    centre = total / np.maximum(count, 1)[:, None]
    idx = np.flatnonzero(member)
    gi = group[idx]
    u, dist = unit(centre[gi] - position[idx])
    on = dist > (count[gi] - 1) * reach
    force[idx] = strength * on[:, None] * u
    return force


def group_repulsion(
    position: np.ndarray,
    radius: np.ndarray,
    group: np.ndarray,
    pairs: np.ndarray,
    strength: float,
    margin: float,
) -> np.ndarray:
    """Repulsion ``beta3 W_ik`` between members of one group closer than ``r_i + r_k + margin``.

    ``W_ik`` is the unit vector from ``k`` to ``i``; equal and opposite per pair.
    Returns ``float64[n, 2]`` m/s^2.
    """
    n = position.shape[0]
    force = np.zeros((n, 2))
    if pairs.shape[0] == 0:
        return force
    i, j = pairs[:, 0], pairs[:, 1]
    same = (group[i] >= 0) & (group[i] == group[j])
    i, j = i[same], j[same]
    w, dist = unit(position[i] - position[j])
    f = strength * (dist < radius[i] + radius[j] + margin)[:, None] * w
    for k in range(2):
        force[:, k] = np.bincount(i, f[:, k], n) - np.bincount(j, f[:, k], n)
    return force
