"""Shortest paths around group spaces: the cost-to-go of :class:`~simcrowd.nav.mpc.SamplingMPC`.

A planner that looks 1 s ahead needs an estimate of what is left after its rollout; the
straight distance to the goal ignores the group spaces between, and a robot that reads only
that (or how deep the straight line cuts a group) stops in front of a group whose gaps lie to
the side: every move either nears the group or leaves the goal. :func:`path_lengths` is the
length of the shortest path from each point to the goal that keeps out of a set of discs, on
the visibility graph of the discs' circumscribed octagons (each side tangent to its disc),
so that the path bends round a disc as a robot would. Everything is in one frame, meters.
"""

from __future__ import annotations

import numpy as np

__all__ = ["path_lengths"]

#: Corners of the polygon round each disc (its sides are tangent to the disc).
CORNERS = 8


def _crosses(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``bool[...]``: whether segment ``p -> q`` (``[..., 2]``, broadcast) crosses any of the
    segments ``a -> b`` (``[W, 2]``): each pair's end points lie on both sides of the other."""
    if not len(a):
        return np.zeros(np.broadcast_shapes(p.shape, q.shape)[:-1], bool)
    d = (q - p)[..., None, :]  # (..., 1, 2)
    e = b - a  # (W, 2)

    def cross(u, v):
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    pa, pb = a - p[..., None, :], b - p[..., None, :]  # (..., W, 2)
    s1, s2 = cross(d, pa), cross(d, pb)
    ap, aq = p[..., None, :] - a, q[..., None, :] - a
    s3, s4 = cross(e, ap), cross(e, aq)
    return ((s1 * s2 < 0) & (s3 * s4 < 0)).any(-1)


def _blocked(p: np.ndarray, q: np.ndarray, centre: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """``bool[..., ]``: whether segment ``p -> q`` (``[..., 2]``, broadcast) passes inside any
    disc (``centre`` ``[D, 2]``, ``radius`` ``[D]``) by more than 1 mm."""
    d = q - p
    dd = np.maximum((d * d).sum(-1), 1e-12)[..., None]  # (..., 1)
    rel = centre - p[..., None, :]  # (..., D, 2)
    s = np.clip((rel * d[..., None, :]).sum(-1) / dd, 0.0, 1.0)  # (..., D)
    gap = np.linalg.norm(rel - s[..., None] * d[..., None, :], axis=-1) - radius
    return (gap < -1e-3).any(-1)


def path_lengths(
    points: np.ndarray,
    goal: np.ndarray,
    centre: np.ndarray,
    radius: np.ndarray,
    wall_a: np.ndarray | None = None,
    wall_b: np.ndarray | None = None,
    wall_pad: float = 0.5,
) -> np.ndarray:
    """Length in m of the shortest path from each of ``points`` to ``goal`` round the discs
    and the walls.

    Args:
        points: ``float[K, 2]`` start points, m. goal: ``float[2]``, m.
        centre: ``float[D, 2]`` disc centres, m; radius: ``float[D]`` their radii, m.
        wall_a, wall_b: ``float[W, 2]`` wall segments' end points, m (none by default): a
            path never crosses one, and turns round its ends at ``wall_pad`` m (corners
            ``wall_pad`` beyond each end, either side).

    Returns:
        ``float64[K]``: the path lengths, m; the straight distance where the line is clear.
        A start point inside a disc first leaves it the shortest way (radially; again if
        that lands inside another disc), and that way counts: being deeper inside costs
        more, and a disc is never a short cut. A disc that holds the goal does not count;
        where no path keeps out of the discs (the goal walled in), the straight distance.
    """
    points = np.asarray(points, float).reshape(-1, 2)
    goal = np.asarray(goal, float).reshape(2)
    straight = np.linalg.norm(points - goal, axis=1)
    centre = np.asarray(centre, float).reshape(-1, 2)
    radius = np.asarray(radius, float).reshape(-1)
    free = np.linalg.norm(centre - goal, axis=1) > radius  # discs that hold the goal never count
    centre, radius = centre[free], radius[free]
    wa = np.zeros((0, 2)) if wall_a is None else np.asarray(wall_a, float).reshape(-1, 2)
    wb = np.zeros((0, 2)) if wall_b is None else np.asarray(wall_b, float).reshape(-1, 2)
    if not len(centre) and not len(wa):
        return straight

    def blocked(p, q):
        return _blocked(p, q, centre, radius) | _crosses(p, q, wa, wb)

    start, out = points.copy(), np.zeros(len(points))
    for _ in range(len(centre)):
        rel = start[:, None] - centre[None]  # (K, D, 2)
        dist = np.linalg.norm(rel, axis=-1)
        depth = radius[None] - dist
        if not (depth > 0).any():
            break
        k = np.flatnonzero((depth > 0).any(1))
        d = depth[k].argmax(1)
        r = rel[k, d]
        n = np.linalg.norm(r, axis=1, keepdims=True)
        unit = np.where(n > 1e-9, r / np.maximum(n, 1e-9), [1.0, 0.0])
        edge = centre[d] + unit * (radius[d, None] * 1.001)
        out[k] += np.linalg.norm(edge - start[k], axis=1)
        start[k] = edge
    direct = ~blocked(start, goal[None])
    if direct.all():
        return out + np.linalg.norm(start - goal, axis=1)
    # corners of each disc's octagon, dropped where another disc covers them
    a = 2 * np.pi * (np.arange(CORNERS) + 0.5) / CORNERS
    ring = np.stack([np.cos(a), np.sin(a)], -1) / np.cos(np.pi / CORNERS)
    nodes = (centre[:, None] + radius[:, None, None] * ring[None] * 1.001).reshape(-1, 2)
    covered = (np.linalg.norm(nodes[:, None] - centre[None], axis=-1) < radius[None]).any(1)
    nodes = nodes[~covered]
    if len(wa):
        u = wb - wa
        u = u / np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-9)
        nrm = np.stack([-u[:, 1], u[:, 0]], -1)
        ends = [wa - u * wall_pad + s * nrm * wall_pad for s in (1, -1)]
        ends += [wb + u * wall_pad + s * nrm * wall_pad for s in (1, -1)]
        extra = np.concatenate(ends)
        inside = (np.linalg.norm(extra[:, None] - centre[None], axis=-1) < radius[None]).any(1)
        nodes = np.concatenate([nodes, extra[~inside]])
    n = len(nodes)
    # node -> goal distances through the graph (Bellman-Ford on a small dense graph)
    pts = np.concatenate([nodes, goal[None]])  # the goal is node n
    seg = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    w = np.where(~blocked(pts[:, None], pts[None]), seg, np.inf)
    dist = w[:, n].copy()
    dist[n] = 0.0
    for _ in range(n + 1):
        new = np.minimum(dist, (w + dist[None]).min(axis=1))
        if np.array_equal(new, dist):
            break
        dist = new
    to_node = np.linalg.norm(start[:, None] - nodes[None], axis=-1)  # (K, n)
    seen = ~blocked(start[:, None], nodes[None])  # (K, n)
    via = np.where(seen, to_node + dist[None, :n], np.inf).min(axis=1)
    rest = np.where(direct, np.linalg.norm(start - goal, axis=1), via)
    return np.where(np.isfinite(rest), out + rest, straight)
