"""Steering: where everybody wants to go, as accelerations, and where they face.

Usable without a :class:`~simcrowd.crowd.simulation.Simulation` (a navigation environment calls
the same functions): everything works on a :class:`~simcrowd.crowd.agents.People` store, the
walls as :class:`Walls` and the robot's pose.

- :func:`accelerations`: the social force model of one step, vectorised over everybody
  (:mod:`simcrowd.crowd.forces`): desired velocity towards each person's target (slowing down to
  stop on a spot, speed capped by the free space ahead), pedestrian repulsion (weaker among
  friends, none inside a standing group, stronger from the robot), evasion, wall
  repulsion, Moussaid et al. 2010's group forces for walking groups.
- :func:`capped_velocity`: the velocity after one step, capped at a factor of the desired
  speed.
- :func:`update_heading`: walking people face where they (smoothly) go; slow people turn
  towards a fixed direction where they have one (a standing group's centre, a queue's head).

Units: meters, seconds, radians; accelerations in m/s^2.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from groupdet.params import Interval, Validated

from . import forces
from .agents import APPROACH, STAND, WALK, People
from .state import RobotPose

__all__ = [
    "SteeringParams",
    "Walls",
    "accelerations",
    "wall_repulsion",
    "capped_velocity",
    "update_heading",
    "wrap_angle",
]

_POSITIVE = [Interval(float, 0, None, closed="neither")]

# Heading model: the walking heading follows the velocity smoothed over this time (s) ...
HEADING_SMOOTHING_TIME = 0.3
# ... once the smoothed speed exceeds this (m/s); slower people turn to their fixed direction
# (where they have one) within about this time (s).
HEADING_MIN_SPEED = 0.3
TURN_TIME = 0.5

_clip = forces.clip_ufunc


@dataclass(frozen=True)
class SteeringParams(Validated):
    """Steering model parameters (accelerations in m/s^2, lengths in m, times in s).

    Attributes:
        tau: relaxation time of the driving force.
        headway_time: T of the speed cap ``v <= gap / T`` (free space ahead).
        ped_strength, ped_range, anisotropy: A, B, lambda of the pedestrian repulsion.
        neighbour_cutoff: radius of the neighbour search.
        same_group_weight: factor on the pedestrian repulsion between members of one group.
        evasion_strength, evasion_range: sidestep oncoming or slower people in one's path.
        wall_strength, wall_range, wall_cutoff: wall repulsion.
        gaze, gaze_half_angle: Moussaid's beta1 and the vision field's half width (rad).
        attraction: beta2. attraction_reach: the attraction acts beyond (N - 1) times this
            from the centre of a group of N. member_repulsion, member_margin: beta3 and d0
            (beyond r_i + r_k).
        arrive_time: people slow down to reach a standing spot in about this time.
        max_speed_factor: speeds are capped at this factor times the desired speed.
    """

    tau: float = 0.5
    headway_time: float = 0.35
    ped_strength: float = 1.0
    ped_range: float = 0.15
    anisotropy: float = 0.6
    neighbour_cutoff: float = 2.0
    same_group_weight: float = 0.3
    evasion_strength: float = 1.0
    evasion_range: float = 0.6
    wall_strength: float = 5.0
    wall_range: float = 0.1
    wall_cutoff: float = 1.0
    gaze: float = 4.0
    gaze_half_angle: float = math.pi / 2
    attraction: float = 3.0
    attraction_reach: float = 0.5
    member_repulsion: float = 1.0
    member_margin: float = 0.35
    arrive_time: float = 0.6
    max_speed_factor: float = 1.3

    constraints: ClassVar = {
        "tau": _POSITIVE,
        "headway_time": _POSITIVE,
        "ped_range": _POSITIVE,
        "anisotropy": [Interval(float, 0, 1)],
        "neighbour_cutoff": _POSITIVE,
        "wall_range": _POSITIVE,
        "wall_cutoff": _POSITIVE,
        "arrive_time": _POSITIVE,
        "attraction_reach": _POSITIVE,
        "max_speed_factor": _POSITIVE,
    }


class Walls:
    """Wall and obstacle edges as two arrays of end points.

    Args:
        segments: ``[((x0, y0), (x1, y1)), ...]`` in meters (a scenario's ``wall_segments()``).

    Attributes:
        a, b: ``float64[m, 2]`` first and second end points, meters.
    """

    def __init__(self, segments: Sequence) -> None:
        self.a = np.array([a for a, _ in segments], float).reshape(-1, 2)
        self.b = np.array([b for _, b in segments], float).reshape(-1, 2)
        self._ab: tuple | None = None
        self._rep: tuple | None = None

    def __len__(self) -> int:
        return int(self.a.shape[0])

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Distance ``float64[k, m]`` m from each of ``points`` ``float[k, 2]`` to each segment."""
        return forces.segment_distance(points, self.a, self.b)[1]

    def repulsion_terms(self, cutoff: float) -> tuple[np.ndarray, ...]:
        """Per-segment rows ``float64[1, m]`` for :func:`wall_repulsion`: first end point
        ``ax, ay``, direction ``ux, uy``, squared length ``ll`` (at least 1e-12) and the
        bounding box grown by ``cutoff`` m (``x0, x1, y0, y1``); cached per ``cutoff``."""
        if self._rep is None or self._rep[0] != cutoff:
            rows = []
            for (ax, ay), (bx, by) in zip(self.a.tolist(), self.b.tolist()):
                ux, uy = bx - ax, by - ay
                rows.append(
                    (
                        ax,
                        ay,
                        ux,
                        uy,
                        max(ux * ux + uy * uy, 1e-12),
                        min(ax, bx) - cutoff,
                        max(ax, bx) + cutoff,
                        min(ay, by) - cutoff,
                        max(ay, by) + cutoff,
                    )
                )
            cols = np.array(rows, float).reshape(-1, 9).T
            self._rep = (cutoff, tuple(np.ascontiguousarray(c)[None, :] for c in cols))
        return self._rep[1]

    def nearest(self, x: float, y: float) -> float:
        """Distance (m) from the point ``(x, y)`` m to the nearest segment (inf without any):
        ``distance([[x, y]]).min()``, the same operations written out for one point."""
        if self._ab is None:
            ab = self.b - self.a
            self._ab = (
                ab[:, 0].copy(),
                ab[:, 1].copy(),
                np.maximum(ab[:, 0] * ab[:, 0] + ab[:, 1] * ab[:, 1], 1e-12),
                self.a[:, 0].copy(),
                self.a[:, 1].copy(),
            )
        if not len(self):
            return math.inf
        ux, uy, ll, ax, ay = self._ab
        qx = x - ax
        qy = y - ay
        t = _clip((qx * ux + qy * uy) / ll, 0.0, 1.0)
        dx = qx - t * ux
        dy = qy - t * uy
        return float(np.sqrt(dx * dx + dy * dy).min())


def _unit(v: np.ndarray, eps: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """:func:`forces.unit` for ``float[n, 2]`` vectors (the norm written out: the same values)."""
    x, y = v[:, 0], v[:, 1]
    norm = np.sqrt(x * x + y * y)
    return v / np.maximum(norm, eps)[:, None], norm


def wall_repulsion(
    position: np.ndarray,
    radius: np.ndarray,
    walls: Walls,
    strength: float,
    range_: float,
    cutoff: float,
) -> np.ndarray:
    """:func:`forces.wall_repulsion` ``float64[n, 2]`` m/s^2 for all segments of ``walls`` at
    once (``[n, m]`` arrays instead of a loop over the segments); each person's terms are
    summed in segment order, as there, so the values are the same."""
    n, m = position.shape[0], len(walls)
    force = np.zeros((n, 2))
    if n == 0 or m == 0:
        return force
    ax, ay, ux, uy, ll, x0, x1, y0, y1 = walls.repulsion_terms(cutoff)
    px, py = position[:, 0:1], position[:, 1:2]
    near = (px > x0) & (px < x1) & (py > y0) & (py < y1)
    if not near.any():
        return force
    qx = px - ax
    qy = py - ay
    t = _clip((qx * ux + qy * uy) / ll, 0.0, 1.0)
    dx = qx - t * ux
    dy = qy - t * uy
    dist = np.sqrt(dx * dx + dy * dy)
    mag = np.where(
        dist < cutoff, strength * np.exp((radius[:, None] - dist) / range_), 0.0
    ) / np.maximum(dist, 1e-9)
    fx = np.where(near, mag * dx, 0.0)
    fy = np.where(near, mag * dy, 0.0)
    if m == 1:
        force[:, 0] = fx[:, 0]
        force[:, 1] = fy[:, 0]
    else:
        # sequential sums over the segments (+ 0.0: a sum from 0, as the loop's, has no -0.0)
        force[:, 0] = np.cumsum(fx, axis=1)[:, -1]
        force[:, 1] = np.cumsum(fy, axis=1)[:, -1]
    force += 0.0
    return force


def accelerations(
    people: People,
    walls: Walls,
    params: SteeringParams,
    robot: RobotPose | None = None,
    robot_radius: float = 0.0,
) -> np.ndarray:
    """Accelerations ``float64[n, 2]`` m/s^2 of everybody in ``people`` at their current state.

    The sum, in this order, of :func:`forces.driving` (desired speed capped by
    :func:`forces.headway`), :func:`forces.pair_repulsion`, :func:`forces.evasion`,
    :func:`forces.wall_repulsion` and, for walking groups, :func:`forces.group_gaze`,
    :func:`forces.group_attraction` and :func:`forces.group_repulsion`. The pair forces are
    computed here in one pass over the neighbour pairs (their shared differences, distances
    and gathers once), with the same floating-point operations in the same order as those
    functions, so the result is bit for bit what composing them gives
    (``tests/simcrowd/test_steering_fast.py`` checks it on random crowds).

    Args:
        people: positions, velocities, targets, headings, modes, radii, desired speeds, group
            labels (and the walking groups) of everybody.
        walls: the walls to keep clear of.
        params: the model's parameters.
        robot: the robot's pose and velocity, None without a robot (it is one more body to
            keep clear of; people give it a wider berth).
        robot_radius: the robot's radius, meters.
    """
    n = people.n
    pos, vel = people.position, people.velocity
    look = _look(people, *_unit(people.target - pos))
    cols = look[3:]
    if robot is not None:
        cat = np.concatenate
        ext = (
            cat((pos, ((robot.x, robot.y),))),
            cat((people.radius, (robot_radius,)), dtype=np.float64),
            cat((look[0], ((math.cos(robot.yaw), math.sin(robot.yaw)),))),
            cat((vel, ((robot.vx, robot.vy),))),
            cat((people.group, (-2,)), dtype=np.int64),
            cat((cols[0], (False,))),
            cat((cols[1], (0.0,))),
        )
    else:
        ext = (pos, people.radius, look[0], vel, people.group, cols[0], cols[1])
    pairs = forces.neighbour_pairs(ext[0], params.neighbour_cutoff)
    wg = people.walking_groups()
    grouped = bool((wg >= 0).any())
    if grouped and robot is not None:
        wg = np.concatenate((wg, (-1,)))
    robot_rows = None if robot is None else np.array([n])
    return _accelerations(
        people, walls, params, look, ext, pairs, robot_rows, None, wg if grouped else None
    )


def _look(people, e: np.ndarray, dist: np.ndarray) -> tuple[np.ndarray, ...]:
    """``(look, e, dist, stand, walk_v0)``: where everybody looks (``float64[n, 2]``: the
    unit direction to the target ``e`` when moving, else the heading), ``e``, the distance to
    the target, who stands (``bool[n]``) and the desired speed of the moving (``float64[n]``,
    0 for the others)."""
    n = people.n
    mode = people.mode
    moving = (mode == WALK) | (mode == APPROACH)
    look = np.empty((n, 2))
    look[:, 0] = np.cos(people.heading)
    look[:, 1] = np.sin(people.heading)
    np.copyto(look, e, where=moving[:, None])
    return look, e, dist, mode == STAND, np.where(moving, people.v0, 0.0)


def _accelerations(
    people,
    walls: Walls,
    params: SteeringParams,
    look3: tuple[np.ndarray, ...],
    ext: tuple[np.ndarray, ...],
    pairs: np.ndarray,
    robot_rows: np.ndarray | None,
    prow: np.ndarray | None,
    wg_x: np.ndarray | None,
) -> np.ndarray:
    """The sum of :func:`accelerations` over rows ``ext`` (people and robots: positions,
    radii, look directions, velocities, group labels, standing, moving desired speeds),
    ``pairs`` of those rows; ``robot_rows`` the robots' rows (None: none), ``prow`` the
    people's rows (None: the first ``people.n``), ``wg_x`` the walking-group labels of the
    rows (None: no walking group anywhere). ``params.member_margin`` may be a
    ``float64[m]`` per row and ``params.attraction_reach`` a ``float64[n]`` per person, and
    ``walls`` a :class:`Walls` or an object whose ``repulsion(position, radius, strength,
    range_, cutoff)`` gives what :func:`wall_repulsion` would: stacked worlds of their own
    spacing and walls (:func:`simcrowd.crowd.batch.accelerations_many`)."""
    p = params
    n = people.n
    pos, vel = people.position, people.velocity
    mode, radius = people.mode, people.radius
    look, e, dist = look3[:3]
    walk = mode == WALK
    v0 = people.v0
    pos_x, rad_x, look_x, vel_x, group_x, stand_x, walk_v0_x = ext
    m = pos_x.shape[0]
    # desired speed: free speed, slowing down to stop on a spot; capped by the space ahead
    speed = np.where(walk, v0, np.minimum(v0, np.maximum(dist - 0.03, 0.0) / p.arrive_time))
    grouped = wg_x is not None
    rep = np.zeros((m, 2))
    eva = np.zeros((m, 2))
    grep = np.zeros((m, 2)) if grouped else None
    k = pairs.shape[0]
    if k:
        i0, j0 = pairs[:, 0], pairs[:, 1]
        # both directions of every pair: rows a look at rows b ([i0, j0] then [j0, i0]);
        # the second half's differences are the first's negated (exactly)
        a = np.concatenate([i0, j0])
        b = np.concatenate([j0, i0])
        # (x and y columns gathered and subtracted together: the same values as one by one)
        d = pos_x[j0] - pos_x[i0]
        dx, dy = d[:, 0], d[:, 1]
        d2 = np.concatenate([d, -d])
        dx2, dy2 = d2[:, 0], d2[:, 1]
        rsum = rad_x[i0] + rad_x[j0]
        dpair = np.sqrt(dx * dx + dy * dy)
        look_a = look_x[a]
        ex, ey = look_a[:, 0], look_a[:, 1]
        ahead = dx2 * ex + dy2 * ey  # forces.headway / evasion: sgn * (dx ex + dy ey)
        cross = ex * dy2 - ey * dx2  # their sgn * (ex dy - ey dx)
        vel_b = vel_x[b]
        along = vel_b[:, 0] * ex + vel_b[:, 1] * ey
        rsum2 = np.concatenate([rsum, rsum])
        # headway: free distance ahead (inf when clear)
        hit = (ahead > 0) & (np.abs(cross) < rsum2) & (along > 0.1)
        if hit.any():  # (without any, every gap is inf and min(speed, inf) is speed)
            gap = np.full(m, np.inf)
            edge = np.maximum(dpair - rsum, 0.0)
            np.minimum.at(gap, a[hit], np.concatenate([edge, edge])[hit])
            speed = np.minimum(speed, (gap[:n] if prow is None else gap[prow]) / p.headway_time)
        # pedestrian repulsion, weaker among friends, none inside a standing group, stronger from the robot
        gi, gj = group_x[i0], group_x[j0]
        same = gi == gj
        weight = np.where((gi >= 0) & same, p.same_group_weight, 1.0)
        if robot_rows is not None:
            if robot_rows.shape[0] == 1:
                weight = np.where((j0 == robot_rows[0]), 2.0, weight)
            else:
                weight = np.where(np.isin(j0, robot_rows), 2.0, weight)
        weight = np.where(stand_x[i0] & stand_x[j0] & same, 0.0, weight)
        den = np.maximum(dpair, 1e-9)
        nx = -dx / den  # unit vector from j to i (forces.unit(pos[i] - pos[j]))
        ny = -dy / den
        mag = p.ped_strength * np.exp((rsum - dpair) / p.ped_range)
        mag = mag * weight
        lam = p.anisotropy
        cos_i = -(ex[:k] * nx + ey[:k] * ny)  # ex, ey of rows a: those of i0, then of j0
        cos_j = ex[k:] * nx + ey[k:] * ny
        w_i = lam + (1 - lam) * 0.5 * (1 + cos_i)
        w_j = lam + (1 - lam) * 0.5 * (1 + cos_j)
        mi = mag * w_i
        mj = -(mag * w_j)
        rep[:, 0] = np.bincount(i0, mi * nx, m) + np.bincount(j0, mj * nx, m)
        rep[:, 1] = np.bincount(i0, mi * ny, m) + np.bincount(j0, mj * ny, m)
        # evasion: sidestep oncoming or slower people ahead
        near = np.exp((rsum - dpair) / p.evasion_range) * p.evasion_strength
        dist2 = np.concatenate([dpair, dpair])
        hit = (ahead > 0.5 * dist2) & (np.abs(cross) < rsum2 + 0.2) & (along < walk_v0_x[a] - 0.2)
        hits = hit.nonzero()[0]
        if hits.size:
            split = int(hits.searchsorted(k))
            for h in (hits[:split], hits[split:]):  # the first direction's pairs, then the second's
                if not h.size:
                    continue
                ih = a[h]
                emag = near[h % k] * np.where(cross[h] < -0.05, 1.0, -1.0)
                eva[:, 0] += np.bincount(ih, -emag * ey[h], m)
                eva[:, 1] += np.bincount(ih, emag * ex[h], m)
        if grouped:
            gsame = ((wg_x[i0] >= 0) & (wg_x[i0] == wg_x[j0])).nonzero()[0]
            if gsame.size:
                gi_, gj_ = i0[gsame], j0[gsame]
                # d0 times the group's spacing factor (x 1.0 leaves the value as it is), read
                # by row: stacked worlds interleave people and robots
                spacing_x = np.ones(m)
                spacing_x[slice(n) if prow is None else prow] = people.spacing
                margin = p.member_margin  # a float, or one per row (stacked worlds)
                if isinstance(margin, np.ndarray):
                    margin = margin[gi_]
                on = dpair[gsame] < rsum[gsame] + margin * spacing_x[gi_]
                fx = p.member_repulsion * on * nx[gsame]
                fy = p.member_repulsion * on * ny[gsame]
                grep[:, 0] = np.bincount(gi_, fx, m) - np.bincount(gj_, fx, m)
                grep[:, 1] = np.bincount(gi_, fy, m) - np.bincount(gj_, fy, m)
    acc = forces.driving(vel, e * speed[:, None], p.tau)
    acc += rep[:n] if prow is None else rep[prow]
    acc += eva[:n] if prow is None else eva[prow]
    if isinstance(walls, Walls):
        acc += wall_repulsion(pos, radius, walls, p.wall_strength, p.wall_range, p.wall_cutoff)
    else:
        acc += walls.repulsion(pos, radius, p.wall_strength, p.wall_range, p.wall_cutoff)
    if grouped:
        gaze, attraction = _group_gaze_attraction(people, pos, vel, e, p)
        # (in a world without walking groups these rows are +0.0 and change nothing: after
        # the repulsion's sums are added, no acceleration is -0.0)
        acc += gaze
        acc += attraction
        acc += grep[:n] if prow is None else grep[prow]
    return acc


def _group_gaze_attraction(
    people: People, pos: np.ndarray, vel: np.ndarray, e: np.ndarray, p: SteeringParams
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`forces.group_gaze` and :func:`forces.group_attraction` (``float64[n, 2]`` m/s^2
    each, the same operations) from one set of group totals; the members' rows come from
    the store's cache (:meth:`People.walking_group_members`)."""
    n = pos.shape[0]
    rows, gi, count = people.walking_group_members()
    G = count.shape[0]
    mpos = pos[rows]
    total = np.empty((G, 2))
    total[:, 0] = np.bincount(gi, mpos[:, 0], G)
    total[:, 1] = np.bincount(gi, mpos[:, 1], G)
    # gaze: the centre of the other members must be within the vision field
    gaze = np.zeros((n, 2))
    others = count[gi] - 1
    ok = others > 0
    if ok.all():
        idx, gk, pk, ok_others = rows, gi, mpos, others
    else:
        idx, gk, pk, ok_others = rows[ok], gi[ok], mpos[ok], others[ok]
    centre = (total[gk] - pk) / ok_others[:, None]
    to_c, _ = _unit(centre - pk)
    look = e[idx]
    cosang = _clip(to_c[:, 0] * look[:, 0] + to_c[:, 1] * look[:, 1], -1.0, 1.0)
    alpha = np.maximum(np.arccos(cosang) - p.gaze_half_angle, 0.0)
    gaze[idx] = -p.gaze * alpha[:, None] * vel[idx]
    # attraction to the group's centre of mass beyond (N - 1) reach
    attraction = np.zeros((n, 2))
    u, dist = _unit((total / np.maximum(count, 1)[:, None])[gi] - mpos)
    reach = p.attraction_reach  # a float, or one per person (stacked worlds)
    if isinstance(reach, np.ndarray):
        reach = reach[rows]
    on = dist > others * reach * people.spacing[rows]  # others: count[gi] - 1
    attraction[rows] = p.attraction * on[:, None] * u
    return gaze, attraction


def capped_velocity(velocity: np.ndarray, v0: np.ndarray, params: SteeringParams) -> np.ndarray:
    """``velocity`` ``float64[n, 2]`` m/s with each speed capped at ``max_speed_factor``
    times the desired speed ``v0`` ``float[n]`` m/s (at least 0.3 m/s); scaled in place and
    returned."""
    cap = params.max_speed_factor * np.maximum(v0, 0.3)
    vx, vy = velocity[:, 0], velocity[:, 1]
    speed = np.sqrt(vx * vx + vy * vy)
    velocity *= np.minimum(1.0, cap / np.maximum(speed, 1e-9))[:, None]
    return velocity


def update_heading(people: People, face: np.ndarray, dt: float) -> None:
    """Advance everybody's ``heading`` by one step of ``dt`` s (in place in ``people``).

    The smoothed velocity ``heading_velocity`` follows ``velocity`` with a time constant of
    0.3 s; above 0.3 m/s the heading is its direction. Slower people with a fixed direction,
    ``face`` ``float64[n]`` rad (NaN for none), turn towards it within about 0.5 s.
    """
    people.heading_velocity += (people.velocity - people.heading_velocity) * min(
        1.0, dt / HEADING_SMOOTHING_TIME
    )
    hv = people.heading_velocity
    hx, hy = hv[:, 0], hv[:, 1]
    hs = np.sqrt(hx * hx + hy * hy)
    h = np.where(hs > HEADING_MIN_SPEED, np.arctan2(hy, hx), people.heading)
    fixed = (~np.isnan(face) & (hs < HEADING_MIN_SPEED)).nonzero()[0]
    if fixed.size:
        hf = h[fixed]
        h[fixed] = hf + wrap_angle(face[fixed] - hf) * min(1.0, dt / TURN_TIME)
    people.heading = wrap_angle(h)


def wrap_angle(a):
    """Angles (rad, float or array) wrapped to ``[-pi, pi)``."""
    return (a + np.pi) % (2 * np.pi) - np.pi
