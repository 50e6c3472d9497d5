"""The observations of ``simcrowd/GroupNav-v0``: feature names, the wall rows and the
observation dict built from people arrays in the world frame.

An observation is a ``Dict`` of ``robot`` (9 features, :data:`ROBOT_FEATURES`), ``humans``
(``max_humans`` x 7, :data:`HUMAN_FEATURES`) with ``humans_mask``, ``groups`` (``max_groups``
x 8, :data:`GROUP_FEATURES`) with ``groups_mask`` and ``human_group`` (each human's row in
``groups``, -1 for none), and ``walls`` (``max_walls`` x 4, :data:`WALL_FEATURES`) with
``walls_mask``; everything in the robot frame (x forward, y left), meters and m/s.

Keys added since (later additions go at the end, so that readers of the older keys keep
working; :data:`OBSERVATION_KEYS` lists them all in order):

- ``humans_age`` (``max_humans``, float32, s, in ``[0, BIG]``): per row of ``humans``, the
  time since that person was last detected: 0 with ground truth and for anybody detected
  at this step; above 0 for a tracked person kept through a miss at the tracker's
  predicted position (:mod:`~simcrowd.nav.perception`), padding rows 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from ..crowd.forces import clip_ufunc as _clip
from ..crowd.steering import Walls
from .groupspace import label_sizes

__all__ = [
    "ROBOT_FEATURES",
    "HUMAN_FEATURES",
    "GROUP_FEATURES",
    "WALL_FEATURES",
    "EXTENT_MARGIN",
    "OBSERVATION_KEYS",
    "ObservationLayout",
    "listed_segments",
    "wall_features",
]

ROBOT_FEATURES = (
    "goal_x",
    "goal_y",
    "goal_distance",
    "vx",
    "vy",
    "cos_heading",
    "sin_heading",
    "radius",
    "v_max",
)
HUMAN_FEATURES = ("px", "py", "vx", "vy", "radius", "distance", "group_size")
GROUP_FEATURES = ("cx", "cy", "vx", "vy", "size", "extent", "walking", "confidence")
WALL_FEATURES = ("ax", "ay", "bx", "by")
#: The keys of an observation, in order (added keys last).
OBSERVATION_KEYS = (
    "robot",
    "humans",
    "humans_mask",
    "groups",
    "groups_mask",
    "human_group",
    "walls",
    "walls_mask",
    "humans_age",
)
#: Group extent margin (m) beyond the farthest member's body.
EXTENT_MARGIN = 0.3
#: Every feature is clipped to +-this.
BIG = 1e3


def group_rows(
    inv: np.ndarray,
    counts: np.ndarray,
    rel: np.ndarray,
    vrel: np.ndarray,
    radius: np.ndarray,
    standing: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each label's group summary from its members' rows (shared by the single and the
    stacked observation builds, so that the two agree bit for bit).

    Args:
        inv: ``int[n]`` each person's label index; counts: ``float|int[L]`` members per label.
        rel, vrel: ``float[n, 2]`` positions (m) and velocities (m/s) in the robot frame.
        radius: ``float[n]`` body radii, m. standing: ``bool[n]``.

    Returns:
        ``(centre float[L, 2] m, velocity float[L, 2] m/s, extent float[L] m, standing bool[L])``:
        the members' mean position and velocity, the farthest member's reach from the centre
        (its distance plus its radius), and whether most members stand.
    """
    L = len(counts)
    cen = np.empty((L, 2))
    cen[:, 0] = np.bincount(inv, rel[:, 0], L)
    cen[:, 1] = np.bincount(inv, rel[:, 1], L)
    cen /= counts[:, None]
    gv = np.empty((L, 2))
    gv[:, 0] = np.bincount(inv, vrel[:, 0], L)
    gv[:, 1] = np.bincount(inv, vrel[:, 1], L)
    gv /= counts[:, None]
    d = rel - cen[inv]
    reach = np.hypot(d[:, 0], d[:, 1]) + radius
    ext = np.zeros(L)
    np.maximum.at(ext, inv, reach)
    stand = np.bincount(inv, standing.astype(np.float64), L) / counts > 0.5
    return cen, gv, ext, stand


def listed_segments(scenario, with_bounds: bool = True) -> list:
    """The segments an observation's ``walls`` rows are drawn from, world frame, m: the
    scenario's walls and obstacle edges (``Scenario.wall_segments()``), then, with
    ``with_bounds``, each edge of ``scenario.bounds`` (south, east, north, west) that is not
    already one of them (either direction), so that a corridor's walls on its bounds are not
    listed twice."""
    segs = [tuple(map(tuple, ab)) for ab in scenario.wall_segments()]
    if not with_bounds:
        return segs
    b = scenario.bounds
    x0, y0, x1, y1 = float(b.x0), float(b.y0), float(b.x1), float(b.y1)
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    have = {(tuple(map(float, a)), tuple(map(float, c))) for a, c in segs}
    for a, c in zip(corners, corners[1:] + corners[:1]):
        if (a, c) not in have and (c, a) not in have:
            segs.append((a, c))
    return segs


def wall_features(
    a: np.ndarray, b: np.ndarray, robot_xy, yaw: float, max_walls: int, wall_range: float
) -> tuple[np.ndarray, np.ndarray]:
    """The ``walls`` rows of an observation: the nearest wall segments, clipped to range.

    Each segment ``a[i] -> b[i]`` (world frame, m) is cut to its part within ``wall_range`` m
    of the robot (the chord of the disc of that radius around ``robot_xy``), so that a long
    wall is represented by the sub-segment next to the robot; segments farther than
    ``wall_range`` m (closest point) are left out. The kept parts are sorted by the distance
    of their closest point to the robot (stable), the nearest ``max_walls`` listed.

    Args:
        a, b: ``float[m, 2]`` segment end points, world frame, m (a :class:`Walls`' arrays).
        robot_xy: the robot's position, world frame, m. yaw: its heading, rad.
        max_walls: rows. wall_range: m.

    Returns:
        ``float32[max_walls, 4]`` rows ``[ax, ay, bx, by]``: the clipped part's end points in
        the robot frame (x forward, y left, m; each coordinate within ``±wall_range``), padding
        rows 0; and ``int8[max_walls]`` the mask (1 = a real row).
    """
    rows = np.zeros((max_walls, 4), np.float32)
    mask = np.zeros(max_walls, np.int8)
    if not len(a):
        return rows, mask
    c, s = math.cos(yaw), math.sin(yaw)
    rot_t = np.array([[c, -s], [s, c]])  # row vectors: world -> robot frame is v @ rot_t
    ra = (a - robot_xy) @ rot_t
    rb = (b - robot_xy) @ rot_t
    d = rb - ra
    dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-12)
    ad = np.einsum("ij,ij->i", ra, d)
    # closest point of each segment to the robot (the origin)
    t_close = _clip(-ad / dd, 0.0, 1.0)
    close = ra + t_close[:, None] * d
    dist = np.hypot(close[:, 0], close[:, 1])
    keep = (dist <= wall_range).nonzero()[0]
    if not keep.size:
        return rows, mask
    keep = keep[dist[keep].argsort(kind="stable")][:max_walls]
    ra, d, dd, ad = ra[keep], d[keep], dd[keep], ad[keep]
    # |ra + t d|^2 = R^2: t = (-ad +- sqrt(ad^2 - dd (|ra|^2 - R^2))) / dd
    disc = np.maximum(ad * ad - dd * (np.einsum("ij,ij->i", ra, ra) - wall_range**2), 0.0)
    root = np.sqrt(disc)
    t0 = _clip((-ad - root) / dd, 0.0, 1.0)
    t1 = _clip((-ad + root) / dd, 0.0, 1.0)
    k = len(keep)
    rows[:k, 0:2] = ra + t0[:, None] * d
    rows[:k, 2:4] = ra + t1[:, None] * d
    _clip(rows, -wall_range, wall_range, out=rows)
    mask[:k] = 1
    return rows, mask


@dataclass(frozen=True)
class ObservationLayout:
    """The sizes of an observation: rows of ``humans``, ``groups`` and ``walls`` (the
    nearest kept, the rest masked) and the range of the walls, m."""

    max_humans: int
    max_groups: int
    max_walls: int
    wall_range: float

    def space(self) -> spaces.Dict:
        """The observation space (every feature within +-:data:`BIG`, walls within
        +-``wall_range``)."""
        big = np.float32(BIG)
        m, g = self.max_humans, self.max_groups
        return spaces.Dict(
            {
                "robot": spaces.Box(-big, big, (9,), np.float32),
                "humans": spaces.Box(-big, big, (m, 7), np.float32),
                "humans_mask": spaces.MultiBinary(m),
                "groups": spaces.Box(-big, big, (g, 8), np.float32),
                "groups_mask": spaces.MultiBinary(g),
                "human_group": spaces.Box(-1, g - 1, (m,), np.int64),
                "walls": spaces.Box(
                    np.float32(-self.wall_range),
                    np.float32(self.wall_range),
                    (self.max_walls, 4),
                    np.float32,
                ),
                "walls_mask": spaces.MultiBinary(self.max_walls),
                "humans_age": spaces.Box(np.float32(0), big, (m,), np.float32),
            }
        )

    def build(
        self,
        pos,
        vel,
        radius,
        group,
        standing,
        confidence,
        rxy,
        *,
        yaw: float,
        goal,
        velocity,
        robot_radius: float,
        v_max: float,
        walls: Walls,
        age=None,
    ) -> dict[str, np.ndarray]:
        """The observation dict (vectorised).

        Args:
            pos, vel: ``float[n, 2]`` people's positions (m) and velocities (m/s), world
                frame. radius: ``float[n]`` m. group: ``int[n]`` group labels, -1 alone.
            standing: ``bool[n]`` who stands or queues. confidence: ``float[n]`` grouping
                confidences in [0, 1], or None (all 1).
            rxy: ``float64[2]`` the robot's position, m. yaw: its heading, rad. goal: the goal
                (world, m). velocity: the robot's world velocity, m/s. robot_radius: m.
                v_max: m/s. walls: the world's wall segments.
            age: ``float[n]`` s since each person was last detected, or None (all 0).
        """
        m, G = self.max_humans, self.max_groups
        c, s = math.cos(yaw), math.sin(yaw)
        rot = np.array([[c, s], [-s, c]])  # world -> robot frame
        gvec = rot @ (goal - rxy)
        vr = rot @ velocity
        robot = np.array(
            [gvec[0], gvec[1], math.hypot(*gvec), vr[0], vr[1], c, s, robot_radius, v_max],
            np.float32,
        )
        humans = np.zeros((m, 7), np.float32)
        hmask = np.zeros(m, np.int8)
        groups = np.zeros((G, 8), np.float32)
        gmask = np.zeros(G, np.int8)
        hgroup = np.full(m, -1, np.int64)
        hage = np.zeros(m, np.float32)
        n = len(pos)
        if n:
            rel = (pos - rxy) @ rot.T
            vrel = vel @ rot.T
            dist = np.hypot(rel[:, 0], rel[:, 1])
            order = dist.argsort(kind="stable")[:m]
            k = len(order)
            labels, inv, counts, gsize, real_idx = label_sizes(group)
            humans[:k, 0:2] = rel[order]
            humans[:k, 2:4] = vrel[order]
            humans[:k, 4] = radius[order]
            humans[:k, 5] = dist[order]
            humans[:k, 6] = gsize[order]
            hmask[:k] = 1
            if age is not None:
                hage[:k] = np.minimum(np.asarray(age, np.float64)[order], BIG)
            if real_idx.size:
                L = len(labels)
                cen, gv, ext, stand = group_rows(inv, counts, rel, vrel, radius, standing)
                conf = (
                    (np.bincount(inv, confidence, L) / counts)
                    if confidence is not None
                    else np.ones(L)
                )
                idx = real_idx[np.hypot(*cen[real_idx].T).argsort(kind="stable")][:G]
                j = len(idx)
                groups[:j, 0:2] = cen[idx]
                groups[:j, 2:4] = gv[idx]
                groups[:j, 4] = counts[idx]
                groups[:j, 5] = ext[idx] + EXTENT_MARGIN
                groups[:j, 6] = ~stand[idx]
                groups[:j, 7] = conf[idx]
                gmask[:j] = 1
                row_of_label = np.full(L, -1, np.int64)
                row_of_label[idx] = np.arange(j)
                hgroup[:k] = row_of_label[inv[order]]
        _clip(humans, -BIG, BIG, out=humans)
        _clip(groups, -BIG, BIG, out=groups)
        wall_rows, wmask = wall_features(
            walls.a, walls.b, rxy, yaw, self.max_walls, self.wall_range
        )
        return {
            "robot": _clip(robot, -BIG, BIG),
            "humans": humans,
            "humans_mask": hmask,
            "groups": groups,
            "groups_mask": gmask,
            "human_group": hgroup,
            "walls": wall_rows,
            "walls_mask": wmask,
            "humans_age": hage,
        }
