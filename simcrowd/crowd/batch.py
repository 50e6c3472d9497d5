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
from types import SimpleNamespace

import numpy as np

from . import forces
from .agents import WALK, People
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

__all__ = ["accelerations_many", "step_many", "STACK_MIN"]

#: Fewest worlds whose facing directions and route checks :func:`step_many` stacks (with
#: fewer, each world's own methods are cheaper than the stacked passes).
STACK_MIN = 3


def accelerations_many(
    worlds: Sequence[tuple[People, RobotPose | None, float]],
    walls: Walls,
    params: SteeringParams,
) -> list[np.ndarray]:
    """:func:`accelerations` of several independent worlds at once: ``worlds`` is a list of
    ``(people, robot, robot_radius)`` (as that function's arguments) that share ``walls`` and
    ``params``; returns each world's ``float64[n_w, 2]`` m/s^2, bit for bit what
    :func:`accelerations` gives for it alone.

    The worlds' rows are stacked (each world's people, then its robot) and every array
    operation runs once over all of them; the neighbour pairs are searched per world (their
    order decides the order of the force sums) and never join two worlds. Group labels are
    compared only within a pair, so they need no offset.
    """
    sizes = [pe.n for pe, _, _ in worlds]
    if not worlds:
        return []
    if len(worlds) == 1 or sum(sizes) == 0:
        return [
            accelerations(pe, walls, params, rb, rr) if pe.n else np.zeros((0, 2))
            for pe, rb, rr in worlds
        ]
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
    acc = _accelerations(
        stacked,
        walls,
        params,
        look,
        ext,
        cat(pairs),
        robot_rows if robots else None,
        prow,
        rows(cat(wgs), -1, -1, np.int64) if grouped else None,
    )
    return np.split(acc, np.cumsum(sizes)[:-1])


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
    :meth:`~simcrowd.crowd.simulation.Simulation.step` would); simulations whose time step,
    walls or steering parameters differ from the first's are stepped on their own.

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
        same = s.dt == first.dt and s.params == first.params and _same_walls(s.walls, first.walls)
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
    accs = accelerations_many(worlds, first.walls, first.params)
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


def _after_moves(sims: Sequence) -> None:
    """:meth:`Behaviour.after_move` of every simulation: each world's joiners, then the
    routes of the worlds where somebody reached a leg's end, left the map or stands in their
    sink area (those tests, from :meth:`Behaviour._advance_routes`, over the stacked rows;
    a world where none holds would not change there, so it is not visited)."""
    for s in sims:
        s.behaviour._join_arrivals()
    stores = [s.people for s in sims]
    cat = np.concatenate
    mode = cat([p.mode for p in stores])
    pos = cat([p.position for p in stores])
    target = cat([p.target for p in stores])
    reach = cat([p.reach for p in stores])
    sink = cat([p.sink for p in stores])
    n = np.array([p.n for p in stores], np.int64)
    world = np.repeat(np.arange(len(sims)), n)
    walking = mode == WALK
    to = pos - target
    d = np.sqrt(to[:, 0] * to[:, 0] + to[:, 1] * to[:, 1])
    act = walking & (d < reach)
    bounds = np.array([[b.x0, b.y0, b.x1, b.y1] for b in (s.scenario.bounds for s in sims)])
    bx = bounds[world]
    x, y = pos[:, 0], pos[:, 1]
    act |= (x < bx[:, 0]) | (x > bx[:, 2]) | (y < bx[:, 1]) | (y > bx[:, 3])
    boxes = [s.behaviour._sink_boxes for s in sims]
    sizes = np.array([len(b) for b in boxes], np.int64)
    if sizes.any():
        first = np.concatenate(([0], np.cumsum(sizes)[:-1]))
        at = np.minimum(np.maximum(sink, 0) + first[world], int(sizes.sum()) - 1)
        box = cat(boxes)[at]
        act |= (
            walking
            & (sink >= 0)
            & (sizes[world] > 0)
            & (x >= box[:, 0])
            & (x <= box[:, 2])
            & (y >= box[:, 1])
            & (y <= box[:, 3])
        )
    for k in np.unique(world[act]).tolist():
        sims[k].behaviour._advance_routes()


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
