"""Several independent simulations stepped together: the steering of all of them in one set
of array operations.

:func:`step_many` advances a list of :class:`~simcrowd.crowd.simulation.Simulation`\\ s of
one scenario (the same walls and steering parameters) by one step each. What is per world
stays per world: the events before and after moving (:class:`~simcrowd.crowd.behaviour.Behaviour`),
the neighbour search (its pair order fixes the order of the force sums) and pymunk's contact
resolution (one space per world); the forces, the largest part of a step of a small crowd,
are computed by :func:`accelerations_many` over the stacked rows of every world. Each
simulation ends bit for bit where :meth:`Simulation.step` would have taken it.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Sequence
from dataclasses import fields
from types import SimpleNamespace

import numpy as np

from . import forces
from .agents import WALK, People
from .forces import clip_ufunc
from .groups import store_idle, wander_all
from .state import RobotPose
from .steering import (
    SteeringParams,
    Walls,
    _accelerations,
    _look,
    _unit,
    accelerations,
    capped_velocity,
    update_heading,
)

__all__ = ["accelerations_many", "step_many", "same_but_spacing", "STACK_MIN"]

#: Fewest worlds whose facing directions and route checks :func:`step_many` stacks (with
#: fewer, each world's own methods are cheaper than the stacked passes).
STACK_MIN = 3


def accelerations_many(
    worlds: Sequence[tuple[People, RobotPose | None, float]],
    walls: Walls | Sequence[Walls],
    params: SteeringParams | Sequence[SteeringParams],
) -> list[np.ndarray]:
    """:func:`accelerations` of several independent worlds at once: ``worlds`` is a list of
    ``(people, robot, robot_radius)`` (as that function's arguments); ``walls`` and
    ``params`` are the worlds' shared ones or one per world (parameters that differ only in
    ``member_margin`` and ``attraction_reach``, as a scenario's ``group_spacing`` makes
    them: :func:`same_but_spacing`). Returns each world's ``float64[n_w, 2]`` m/s^2, bit for
    bit what :func:`accelerations` gives for it alone.

    The worlds' rows are stacked (each world's people, then its robot) and every array
    operation runs once over all of them; the neighbour pairs are searched per world (their
    order decides the order of the force sums) and never join two worlds. Group labels are
    compared only within a pair, so they need no offset. Worlds of other walls get each
    person's own world's segments, in their order, in rows padded with segments out of
    everybody's reach (their terms are +0.0: the sequential sums keep their values); the
    spacing parameters become one value per row.
    """
    sizes = [pe.n for pe, _, _ in worlds]
    if not worlds:
        return []
    walls_w = [walls] * len(worlds) if isinstance(walls, Walls) else list(walls)
    params_w = [params] * len(worlds) if isinstance(params, SteeringParams) else list(params)
    if len(worlds) == 1 or sum(sizes) == 0:
        return [
            accelerations(pe, wl, pa, rb, rr) if pe.n else np.zeros((0, 2))
            for (pe, rb, rr), wl, pa in zip(worlds, walls_w, params_w)
        ]
    params = params_w[0]
    if any(not same_but_spacing(pa, params) for pa in params_w):
        raise ValueError(
            "accelerations_many: the worlds' steering parameters differ beyond spacing"
        )
    cat = np.concatenate
    stacked = _Stacked([pe for pe, _, _ in worlds])
    pos, vel = stacked.position, stacked.velocity
    look = _look(stacked, *_unit(stacked.target - pos))
    stand, walk_v0 = look[3:]
    # the extended rows: every world's people (in world order), then the robots
    N = stacked.n
    n_w = np.array(sizes, np.int64)
    p_start = np.concatenate(([0], np.cumsum(n_w)[:-1])).tolist()
    robots = [(k, rb, rr) for k, (_, rb, rr) in enumerate(worlds) if rb is not None]
    R = len(robots)
    rb_pose = np.array([(rb.x, rb.y, rb.yaw, rb.vx, rb.vy, rr) for _, rb, rr in robots]).reshape(
        -1, 6
    )
    groups = cat([pe.group for pe, _, _ in worlds])
    if R:
        yaw = rb_pose[:, 2].tolist()
        ext = (
            cat((pos, rb_pose[:, 0:2])),
            cat((stacked.radius, rb_pose[:, 5])),
            cat((look[0], [(math.cos(y), math.sin(y)) for y in yaw])),
            cat((vel, rb_pose[:, 3:5])),
            cat((groups, np.full(R, -2, np.int64))),
            cat((stand, np.zeros(R, bool))),
            cat((walk_v0, np.zeros(R))),
        )
    else:
        ext = (pos, stacked.radius, look[0], vel, groups, stand, walk_v0)
    robot_row = {k: N + r for r, (k, _, _) in enumerate(robots)}
    pairs, members, wgs = [], ([], [], []), []
    g_at = 0
    for k, (pe, rb, _) in enumerate(worlds):
        n, p0 = sizes[k], p_start[k]
        # the neighbour search on the rows accelerations() gives it: the people, the robot
        own = pe.position if rb is None else cat((pe.position, ((rb.x, rb.y),)))
        local = forces.neighbour_pairs(own, params.neighbour_cutoff)
        rows_k = local + p0
        if rb is not None:
            rows_k[local == n] = robot_row[k]
        pairs.append(rows_k)
        wg = pe.walking_groups()
        wgs.append(wg)
        if n and (wg >= 0).any():
            mrows, gi, count = pe.walking_group_members()
            members[0].append(mrows + p0)
            members[1].append(gi + g_at)
            members[2].append(count)
            g_at += count.shape[0]
    grouped = g_at > 0
    if grouped:
        stacked.members = tuple(cat(x) for x in members)
    walls_x = walls_w[0]
    if any(not _same_walls(wl, walls_x) for wl in walls_w):
        walls_x = _RowWalls(walls_w, n_w, params.wall_cutoff)
    params_x = params
    if any(pa is not params for pa in params_w):  # (equal ones give the same rows)
        params_x = SimpleNamespace(**{f.name: getattr(params, f.name) for f in fields(params)})
        margin = [pa.member_margin for pa in params_w]
        params_x.member_margin = cat((np.repeat(margin, n_w), [margin[k] for k, _, _ in robots]))
        params_x.attraction_reach = np.repeat([pa.attraction_reach for pa in params_w], n_w)
    wg_x = None
    if grouped:
        wg_x = cat(wgs) if not R else cat((*wgs, np.full(R, -1, np.int64)))
    acc = _accelerations(
        stacked,
        walls_x,
        params_x,
        look,
        ext,
        cat(pairs),
        N + np.arange(R) if R else None,
        None,
        wg_x,
    )
    return np.split(acc, np.cumsum(sizes)[:-1])


def same_but_spacing(a: SteeringParams, b: SteeringParams) -> bool:
    """Whether ``a`` and ``b`` are equal but for ``member_margin`` and ``attraction_reach``
    (the two that a scenario's ``group_spacing`` scales): such worlds step together."""
    if a is b:
        return True
    hit = _SAME.get((id(a), id(b)))
    if hit is not None and hit[0] is a and hit[1] is b:
        return hit[2]
    da, db = dict(vars(a)), dict(vars(b))
    for key in _SPACING:
        da.pop(key, None)
        db.pop(key, None)
    same = type(a) is type(b) and da == db
    if len(_SAME) >= 256:
        _SAME.clear()
    _SAME[(id(a), id(b))] = (a, b, same)  # (the pair kept alive: its ids stay theirs)
    return same


_SPACING = ("member_margin", "attraction_reach")
_SAME: dict[tuple[int, int], tuple] = {}


class _RowWalls:
    """The walls of stacked worlds, each person near its own world's segments only:
    :meth:`repulsion` is :func:`~simcrowd.crowd.steering.wall_repulsion` of every world on
    its own people, computed over the (person, segment) pairs within a segment's bounding
    box (every other term is +0.0), summed per person in segment order."""

    _cache: tuple | None = None  # (walls, cutoff, terms [9, S], segments and first of each)
    _pairs: tuple | None = None  # (the _cache entry, head counts, pair rows, pair segments)

    def __init__(self, walls: Sequence[Walls], n_w: np.ndarray, cutoff: float) -> None:
        c = _RowWalls._cache
        if (
            c is None
            or c[1] != cutoff
            or len(c[0]) != len(walls)
            or any(a is not b for a, b in zip(c[0], walls))
        ):
            own = [wl for wl in walls if len(wl)]
            terms = (
                np.concatenate([np.concatenate(wl.repulsion_terms(cutoff)) for wl in own], axis=1)
                if own
                else np.zeros((9, 0))
            )
            m_w = np.array([len(wl) for wl in walls], np.int64)
            seg_start = np.concatenate(([0], np.cumsum(m_w)[:-1]))
            _RowWalls._cache = c = (tuple(walls), cutoff, terms, m_w, seg_start)
        self._cutoff = cutoff
        self._terms = c[2]
        # every (person, segment of the person's world) pair: by person, then segment (kept
        # while the walls and the worlds' head counts stay)
        key = tuple(n_w.tolist())
        p = _RowWalls._pairs
        if p is None or p[0] is not c or p[1] != key:
            row_world = np.repeat(np.arange(len(walls)), n_w)
            per_row = c[3][row_world]
            r = np.repeat(np.arange(row_world.shape[0]), per_row)
            first = np.cumsum(per_row) - per_row  # each row's first pair
            k = np.arange(r.shape[0]) - first[r] + c[4][row_world][r]
            _RowWalls._pairs = p = (c, key, r, k)
        self._r, self._k = p[2], p[3]

    def repulsion(
        self,
        position: np.ndarray,
        radius: np.ndarray,
        strength: float,
        range_: float,
        cutoff: float,
    ) -> np.ndarray:
        """``float64[n, 2]`` m/s^2, bit for bit each world's own
        :func:`~simcrowd.crowd.steering.wall_repulsion` (the same operations on each term;
        the sums from +0.0 in segment order, then + 0.0, as there)."""
        if cutoff != self._cutoff:
            raise ValueError(f"_RowWalls: made for cutoff {self._cutoff}, asked for {cutoff}")
        n = position.shape[0]
        force = np.zeros((n, 2))
        ax, ay, ux, uy, ll, x0, x1, y0, y1 = self._terms
        if n == 0 or ax.shape[0] == 0:
            return force
        r, k = self._r, self._k
        px, py = position[r, 0], position[r, 1]
        near = ((px > x0[k]) & (px < x1[k]) & (py > y0[k]) & (py < y1[k])).nonzero()[0]
        if not near.size:
            return force
        r, k = r[near], k[near]
        qx = position[r, 0] - ax[k]
        qy = position[r, 1] - ay[k]
        ux, uy = ux[k], uy[k]
        t = clip_ufunc((qx * ux + qy * uy) / ll[k], 0.0, 1.0)
        dx = qx - t * ux
        dy = qy - t * uy
        dist = np.sqrt(dx * dx + dy * dy)
        mag = np.where(
            dist < cutoff, strength * np.exp((radius[r] - dist) / range_), 0.0
        ) / np.maximum(dist, 1e-9)
        force[:, 0] = np.bincount(r, mag * dx, n)
        force[:, 1] = np.bincount(r, mag * dy, n)
        force += 0.0
        return force


class _Stacked:
    """The columns of several :class:`People` stores stacked (what :func:`_accelerations`
    reads of a store); ``members``: the stacked :meth:`People.walking_group_members`."""

    def __init__(self, stores: Sequence[People]):
        cat = np.concatenate
        for key in ("position", "velocity", "target", "heading", "mode", "radius", "v0", "spacing"):
            setattr(self, key, cat([getattr(pe, key) for pe in stores]))
        self.n = int(self.position.shape[0])
        self.members: tuple | None = None

    def walking_group_members(self):
        return self.members


#: walls found equal to another world's (a Walls' arrays are not changed once made)
_EQUAL_WALLS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _same_walls(a: Walls, b: Walls) -> bool:
    if a is b or _EQUAL_WALLS.get(a) is b:
        return True
    same = a.a.shape == b.a.shape and np.array_equal(a.a, b.a) and np.array_equal(a.b, b.b)
    if same:
        _EQUAL_WALLS[a] = b
    return same


def step_many(sims: Sequence) -> None:
    """Advance every simulation of ``sims`` by one step (each exactly as its own
    :meth:`~simcrowd.crowd.simulation.Simulation.step` would); simulations whose time step
    or steering parameters (but for the spacing ones, :func:`same_but_spacing`) differ from
    the first's are stepped on their own. Walls may differ.

    The phases of :meth:`Simulation.step`, each for every simulation before the next:
    events before moving and the robots' commands (per world); the accelerations
    (:func:`accelerations_many`), the capped velocities (stacked); pymunk (per world); the
    headings (stacked, :func:`~simcrowd.crowd.steering.update_heading`'s operations); events
    after moving (per world).
    """
    if not sims:
        return
    first = sims[0]
    together, alone = [], []
    for s in sims:
        same = s.dt == first.dt and same_but_spacing(s.params, first.params)
        (together if same else alone).append(s)
    for s in alone:
        s.step()
    if not together:
        return
    if len(together) < STACK_MIN:
        for s in together:
            s.begin_step()
    else:
        _begin_steps(together)
    worlds = []
    for s in together:
        robot = s.world.robot_pose() if s.robot_visible else None
        worlds.append((s.people, robot, s.world.robot_radius if robot is not None else 0.0))
    accs = accelerations_many(worlds, [s.walls for s in together], [s.params for s in together])
    moving = [s for s in together if s.n]
    dt = first.dt
    if moving:
        cat = np.concatenate
        acc = cat([a for s, a in zip(together, accs) if s.n])
        vel = cat([s.people.velocity for s in moving])
        v0 = cat([s.people.v0 for s in moving])
        vel = capped_velocity(vel + acc * dt, v0, first.params)
        at = 0
        for s in moving:
            n = s.n
            s.people.position, s.people.velocity = s.world.step(vel[at : at + n], dt)
            at += n
        few = len(moving) < STACK_MIN  # (the stacked passes cost more than they save)
        face = cat([s.behaviour.facing() for s in moving]) if few else _facing(moving)
        _update_headings(moving, face, dt)
        if few:
            for s in moving:
                s.behaviour.after_move()
        else:
            _after_moves(moving)
    for s in together:
        if not s.n:
            s.world.step(np.zeros((0, 2)), dt)
        s.step_index += 1
        s.time = s.step_index * dt


def _begin_steps(sims: Sequence) -> None:
    """:meth:`~simcrowd.crowd.simulation.Simulation.begin_step` of every simulation, each
    world's events in their order (arrivals, standing groups, queues, walking groups, then the
    robot's command), phase by phase over the worlds: the standing groups' idle motions of the
    worlds where nobody joins or leaves them (:func:`_wander_many`, each world's normal draws
    from its own generator) and the standing members' targets (their spots) of all worlds
    each in one set of array operations."""
    quiet = []
    for s in sims:
        b = s.behaviour
        b._arrivals(s.time)
        if b._standing_quiet():
            quiet.append(b)
        else:
            b._standing_draws()
    _wander_many(quiet)
    at_rows, rings, idles = [], [], []
    for s in sims:
        b = s.behaviour
        rows, _ = b._standing_rows()
        if rows.size:
            with_members = [sg for sg in b.standing if sg.members]
            rings += [sg._ring_rows() for sg in with_members]
            idles += [sg._idle_rows() for sg in with_members]
            at_rows.append((s.people, rows))
    if at_rows:  # (groups.standing_spots of every world: the same sums)
        spots = np.concatenate(rings) + np.concatenate(idles)
        at = 0
        for people, rows in at_rows:
            k = rows.shape[0]
            people.target[rows] = spots[at : at + k]
            at += k
    for s in sims:
        b = s.behaviour
        b._incoming_targets()
        b._queue_events()
        if b._walk_events:
            b._walking_events()
        if s.robot is not None:
            s.robot.control(s.dt)


def _wander_many(behaviours: Sequence) -> None:
    """:func:`~simcrowd.crowd.groups.wander_all` of every behaviour's standing groups: each
    world's normal draws in one call to its own generator (as there), the offsets of every
    world advanced by one set of array operations (the same products and sums per row)."""
    a = None
    rows, keys, groups, scale, noise = [], [], [], [], []
    for b in behaviours:
        moving = [g for g in b.standing if g.spec.idle > 0]
        if not moving:
            continue
        a_w = math.exp(-b.dt / 2.0)  # (wander's default timescale)
        if a is None:
            a = a_w
        elif a_w != a:  # (another time step: on its own)
            wander_all(b.standing, b.dt, b.rng)
            continue
        root = math.sqrt(1 - a * a)
        k_w = 0
        for g in moving:
            keys.append(tuple(g.members))
            rows.append(g._idle_rows())
            groups.append(g)
            scale.append(g.spec.idle * root)
            k_w += len(g.members)
        noise.append(b.rng.normal(size=(k_w, 2)))
    if not groups:
        return
    sizes = [len(k) for k in keys]
    cat = np.concatenate
    after = a * cat(rows) + np.repeat(scale, sizes)[:, None] * cat(noise)
    store_idle(groups, keys, after)


def _facing(sims: Sequence) -> np.ndarray:
    """:meth:`Behaviour.facing` of every simulation, stacked (``float64[sum n]`` rad, NaN for
    those without a fixed direction): the standing people's directions to their group's
    centre in one pass over all worlds, then each world's queues."""
    n = [s.n for s in sims]
    face = np.full(sum(n), np.nan)
    rows, centre, pos = [], [], []
    at = 0
    for s, k in zip(sims, n):
        r, c = s.behaviour._standing_rows()
        if r.size:
            rows.append(r + at)
            centre.append(c)
            pos.append(s.people.position[r])
        at += k
    if rows:
        d = np.concatenate(centre) - np.concatenate(pos)
        face[np.concatenate(rows)] = [math.atan2(dy, dx) for dx, dy in d.tolist()]
    at = 0
    for s, k in zip(sims, n):
        people = s.people
        for q in s.behaviour.queues.values():
            for unit in q.units:
                for pid in unit:
                    face[at + people.row(pid)] = math.atan2(
                        -q.spec.direction[1], -q.spec.direction[0]
                    )
        at += k
    return face


def _update_headings(sims: Sequence, face: np.ndarray, dt: float) -> None:
    """:func:`~simcrowd.crowd.steering.update_heading` of every simulation's people at once
    (the same element-wise operations on their stacked rows)."""
    cat = np.concatenate

    rows = SimpleNamespace(  # the columns update_heading reads and writes, stacked
        heading_velocity=cat([s.people.heading_velocity for s in sims]),
        velocity=cat([s.people.velocity for s in sims]),
        heading=cat([s.people.heading for s in sims]),
    )
    update_heading(rows, face, dt)
    at = 0
    for s in sims:
        n = s.n
        s.people.heading_velocity[...] = rows.heading_velocity[at : at + n]
        s.people.heading = rows.heading[at : at + n].copy()
        at += n


def _after_moves(sims: Sequence) -> None:
    """:meth:`~simcrowd.crowd.behaviour.Behaviour.after_move` of every simulation: the
    joiners world by world, then the routes of the worlds where they have anything to do.
    Someone walking within reach of their target, outside the map or inside their sink
    (the tests of ``Behaviour._advance_routes``, the same operations, over every world's
    people at once): a world with none of these leaves that step unchanged, so it is not
    called."""
    for s in sims:
        s.behaviour._join_arrivals()
    people = [s.people for s in sims]
    n_w = [p.n for p in people]
    cat = np.concatenate
    pos = cat([p.position for p in people])
    walking = cat([p.mode for p in people]) == WALK
    to = pos - cat([p.target for p in people])
    d = np.sqrt(to[:, 0] * to[:, 0] + to[:, 1] * to[:, 1])
    event = walking & (d < cat([p.reach for p in people]))
    b = np.repeat(
        [(r.x0, r.x1, r.y0, r.y1) for r in (s.scenario.bounds for s in sims)], n_w, axis=0
    ).reshape(-1, 4)
    x, y = pos[:, 0], pos[:, 1]
    event |= (x < b[:, 0]) | (x > b[:, 1]) | (y < b[:, 2]) | (y > b[:, 3])
    boxes = [s.behaviour._sink_boxes for s in sims]
    if any(len(bx) for bx in boxes):
        table = cat(boxes)
        first = np.repeat(np.cumsum([len(bx) for bx in boxes]) - [len(bx) for bx in boxes], n_w)
        sink = cat([p.sink for p in people])
        at = walking & (sink >= 0) & np.repeat([len(bx) > 0 for bx in boxes], n_w)
        box = table[np.minimum(first + np.maximum(sink, 0), table.shape[0] - 1)]
        event |= at & (x >= box[:, 0]) & (x <= box[:, 2]) & (y >= box[:, 1]) & (y <= box[:, 3])
    world = np.repeat(np.arange(len(sims)), n_w)
    busy = np.bincount(world[event], minlength=len(sims))
    for s, k in zip(sims, busy.tolist()):
        if k:
            s.behaviour._advance_routes()
