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
from .agents import People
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

__all__ = ["accelerations_many", "step_many", "same_but_spacing"]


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
    # the extended rows: each world's people, then its robot (if it has one)
    n_w = np.array(sizes, np.int64)
    robots = [(k, rb, rr) for k, (_, rb, rr) in enumerate(worlds) if rb is not None]
    m_w = n_w.copy()
    m_w[[k for k, _, _ in robots]] += 1
    start = np.concatenate(([0], np.cumsum(m_w)[:-1]))
    p_start = np.concatenate(([0], np.cumsum(n_w)[:-1]))
    prow = np.arange(stacked.n) + np.repeat(start - p_start, n_w)
    robot_rows = (start + n_w)[[k for k, _, _ in robots]]
    M = int(m_w.sum())

    def rows(people_values, robot_values, fill, dtype=np.float64):
        out = np.full((M, *people_values.shape[1:]), fill, dtype)
        out[prow] = people_values
        if robots:
            out[robot_rows] = robot_values
        return out

    rb_pose = np.array([(rb.x, rb.y, rb.yaw, rb.vx, rb.vy, rr) for _, rb, rr in robots]).reshape(
        -1, 6
    )
    yaw = rb_pose[:, 2].tolist()
    ext = (
        rows(pos, rb_pose[:, 0:2], 0.0),
        rows(stacked.radius, rb_pose[:, 5], 0.0),
        rows(look[0], [(math.cos(y), math.sin(y)) for y in yaw] if robots else 0.0, 0.0),
        rows(vel, rb_pose[:, 3:5], 0.0),
        rows(cat([pe.group for pe, _, _ in worlds]), -2, -2, np.int64),
        rows(stand, False, False, bool),
        rows(walk_v0, 0.0, 0.0),
    )
    pos_x = ext[0]
    pairs, members, wgs = [], ([], [], []), []
    g_at = 0
    for k, (pe, _, _) in enumerate(worlds):
        s0, n, p0 = int(start[k]), sizes[k], int(p_start[k])
        pairs.append(
            forces.neighbour_pairs(pos_x[s0 : s0 + int(m_w[k])], params.neighbour_cutoff) + s0
        )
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
    if any(pa != params for pa in params_w):
        params_x = SimpleNamespace(**{f.name: getattr(params, f.name) for f in fields(params)})
        params_x.member_margin = np.repeat([pa.member_margin for pa in params_w], m_w)
        params_x.attraction_reach = np.repeat([pa.attraction_reach for pa in params_w], n_w)
    acc = _accelerations(
        stacked,
        walls_x,
        params_x,
        look,
        ext,
        cat(pairs),
        robot_rows if robots else None,
        prow,
        rows(cat(wgs), -1, -1, np.int64) if grouped else None,
    )
    return np.split(acc, np.cumsum(sizes)[:-1])


def same_but_spacing(a: SteeringParams, b: SteeringParams) -> bool:
    """Whether ``a`` and ``b`` are equal but for ``member_margin`` and ``attraction_reach``
    (the two that a scenario's ``group_spacing`` scales): such worlds step together."""
    if a is b:
        return True
    da, db = dict(vars(a)), dict(vars(b))
    for key in _SPACING:
        da.pop(key, None)
        db.pop(key, None)
    return type(a) is type(b) and da == db


_SPACING = ("member_margin", "attraction_reach")


class _RowWalls:
    """The walls of stacked worlds as :func:`~simcrowd.crowd.steering.wall_repulsion` reads
    them: :meth:`repulsion_terms` gives every person's row of its own world's
    :meth:`Walls.repulsion_terms` (``float64[n, m]``, ``m`` the most segments of any world),
    padded with segments no one is near (an empty bounding box)."""

    _PAD = (0.0, 0.0, 0.0, 0.0, 1.0, np.inf, -np.inf, np.inf, -np.inf)
    _cache: tuple | None = None  # (walls, cutoff, padded terms [w, 9, m]) of the last worlds

    def __init__(self, walls: Sequence[Walls], n_w: np.ndarray, cutoff: float) -> None:
        self.m = max(len(wl) for wl in walls)
        self._cutoff = cutoff
        key = (tuple(walls), cutoff)
        c = _RowWalls._cache
        if (
            c is None
            or c[1] != cutoff
            or len(c[0]) != len(walls)
            or any(a is not b for a, b in zip(c[0], walls))
        ):
            padded = np.empty((len(walls), 9, self.m))
            padded[:] = np.array(self._PAD)[None, :, None]
            for k, wl in enumerate(walls):
                if len(wl):
                    padded[k, :, : len(wl)] = np.concatenate(wl.repulsion_terms(cutoff))
            _RowWalls._cache = c = (key[0], cutoff, padded)
        self._rows = c[2][np.repeat(np.arange(len(walls)), n_w)]

    def __len__(self) -> int:
        return self.m

    def repulsion_terms(self, cutoff: float) -> tuple[np.ndarray, ...]:
        assert cutoff == self._cutoff
        return tuple(self._rows[:, k, :] for k in range(9))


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
    for s in together:
        s.begin_step()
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
        at, faces = 0, []
        for s in moving:
            n = s.n
            s.people.position, s.people.velocity = s.world.step(vel[at : at + n], dt)
            faces.append(s.behaviour.facing())
            at += n
        _update_headings(moving, cat(faces), dt)
        for s in moving:
            s.behaviour.after_move()
    for s in together:
        if not s.n:
            s.world.step(np.zeros((0, 2)), dt)
        s.step_index += 1
        s.time = s.step_index * dt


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
