"""Social groups as objects: walking units, standing F-formations, queues.

- A **walking unit** is a person alone or a group spawned together: its members share a
  route (the same waypoints, the same goal point in each) and one desired speed (groups walk
  slower as they grow, Moussaid et al. 2010); the group forces of :mod:`simcrowd.crowd.forces`
  keep them together.
- A **standing group** (F-formation, Kendon 1990) keeps its members on a circle around a
  shared o-space centre, facing it, with a small idle motion (an Ornstein-Uhlenbeck
  wander of each member's spot). People join (a passer-by walks to a free spot) and leave
  (a member walks off to an exit); spots are re-spaced evenly around the circle, keeping
  the members' order.
- A **queue** lines units up behind a head point; the unit at the head is served, then
  leaves.

Group ids (the labels every output frame carries) are unique over a run: a standing group
that shrinks to one person loses its id, and if it grows again it gets a new one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..scenario import Formation as FormationSpec
from ..scenario import Queue as QueueSpec

__all__ = [
    "group_speed_factor",
    "sample_unit_size",
    "formation_radius",
    "formation_spots",
    "abreast_offsets",
    "StandingGroup",
    "QueueLine",
]

# Mean walking speed of groups relative to people alone, by size (Moussaid et al. 2010,
# Fig. 2: 1.27, 1.12, 1.08, 0.92 m/s for 1-4 members).
_SPEED_FACTOR = (1.0, 0.88, 0.85, 0.75, 0.72, 0.70)


def group_speed_factor(size: int) -> float:
    """Desired speed of a walking group of ``size`` relative to its members' mean."""
    return _SPEED_FACTOR[min(size, len(_SPEED_FACTOR)) - 1]


def sample_unit_size(sizes: tuple[tuple[int, float], ...], rng: np.random.Generator) -> int:
    """Draw a unit size from ``((size, weight), ...)`` (weights sum to 1)."""
    values = np.array([s for s, _ in sizes])
    weights = np.array([w for _, w in sizes])
    return int(values[rng.choice(len(values), p=weights / weights.sum())])


def formation_radius(size: int, minimum: float | None = None, scale: float = 1.0) -> float:
    """Radius (m) of the circle an F-formation of ``size`` stands on: neighbours ~0.75 m apart
    times ``scale`` (a scenario's ``group_spacing``), at least ``minimum`` m."""
    r = 0.45 if size < 3 else max(0.45, 0.75 / (2 * math.sin(math.pi / size)))
    r = r * scale
    return r if minimum is None else max(r, minimum)


def formation_spots(center, angles: np.ndarray, radius: float) -> np.ndarray:
    """Spots ``float64[k, 2]`` m on the circle of ``radius`` around ``center`` at ``angles`` (rad)."""
    return np.asarray(center, float)[None, :] + radius * np.stack(
        [np.cos(angles), np.sin(angles)], axis=1
    )


def abreast_offsets(size: int, direction: np.ndarray, spacing: float = 0.75) -> np.ndarray:
    """Start offsets ``float64[size, 2]`` m for a walking group: side by side across ``direction``.

    Groups of more than three start in two rows (a line of 4+ abreast does not fit most paths).
    """
    d = np.asarray(direction, float)
    d = d / max(float(np.hypot(*d)), 1e-9)
    side = np.array([-d[1], d[0]])
    per_row = size if size <= 3 else math.ceil(size / 2)
    out = []
    for k in range(size):
        row, col = divmod(k, per_row)
        n_row = min(per_row, size - row * per_row)
        out.append(side * (col - (n_row - 1) / 2) * spacing - d * row * spacing)
    return np.array(out)


@dataclass
class StandingGroup:
    """A standing conversational group at run time.

    Attributes:
        spec: the scenario's formation.
        members: person ids, in their order around the circle.
        group_id: the label of the group, -1 while it has fewer than two members.
        phase: angle (rad) of the first member's spot.
        idle: ``{person id: float[2]}`` idle offsets of the spots, meters.
        scale: factor on the circle's radius (the scenario's ``group_spacing``).
    """

    spec: FormationSpec
    members: list[int] = field(default_factory=list)
    group_id: int = -1
    phase: float = 0.0
    idle: dict[int, np.ndarray] = field(default_factory=dict)
    incoming: set[int] = field(default_factory=set)
    scale: float = 1.0
    _ring: tuple | None = field(default=None, init=False, repr=False, compare=False)
    _idle_cache: tuple | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def center(self) -> np.ndarray:
        return np.asarray(self.spec.center, float)

    @property
    def radius(self) -> float:
        return formation_radius(max(len(self.members), 1), self.spec.radius, self.scale)

    def spots(self) -> dict[int, np.ndarray]:
        """Each member's spot (``float64[2]`` m), idle offset included."""
        return dict(zip(self.members, self.spot_array()))

    def spot_array(self) -> np.ndarray:
        """The spots of :attr:`members`, in that order, ``float64[k, 2]`` m, idle offsets included."""
        if not self.members:
            return np.zeros((0, 2))
        return self._ring_rows() + self._idle_rows()

    def _ring_rows(self) -> np.ndarray:
        """The spots of :attr:`members` (at least one) on the circle, without the idle
        offsets, ``float64[k, 2]`` m; kept while the phase, the size and the scale stay."""
        k = len(self.members)
        key = (self.phase, k, self.scale, self.spec.center, self.spec.radius)
        if self._ring is None or self._ring[0] != key:
            angles = self.phase + 2 * math.pi * np.arange(k) / k
            self._ring = (key, formation_spots(self.center, angles, self.radius))
        return self._ring[1]

    def _idle_rows(self) -> np.ndarray:
        """The idle offsets of :attr:`members` as rows ``float64[k, 2]`` (0 where none yet);
        kept from :meth:`wander` while the members stay the same."""
        key = tuple(self.members)
        if self._idle_cache is None or self._idle_cache[0] != key:
            idle = self.idle
            rows = np.array([idle.get(pid, (0.0, 0.0)) for pid in self.members], float).reshape(
                -1, 2
            )
            self._idle_cache = (key, rows)
        return self._idle_cache[1]

    def add(self, pid: int, position: np.ndarray) -> None:
        """Take ``pid`` in at the place of the circle nearest to ``position`` (keeps the order)."""
        ang = math.atan2(position[1] - self.spec.center[1], position[0] - self.spec.center[0])
        k = len(self.members)
        if k == 0:
            self.members = [pid]
            self.phase = ang
            return
        # insert between the two members whose spots enclose the newcomer's angle
        rel = [((self.phase + 2 * math.pi * i / k) - ang) % (2 * math.pi) for i in range(k)]
        nxt = int(np.argmin(rel))
        self.members.insert(nxt, pid)
        self.phase = ang - 2 * math.pi * nxt / (k + 1)

    def remove(self, pid: int) -> None:
        i = self.members.index(pid)
        k = len(self.members)
        self.members.pop(i)
        self.idle.pop(pid, None)
        if i == 0 and k > 1:
            self.phase += 2 * math.pi / k

    def wander(self, dt: float, rng: np.random.Generator, timescale: float = 2.0) -> None:
        """Advance the idle motion: each spot offset follows an Ornstein-Uhlenbeck process of std ``spec.idle``."""
        if self.spec.idle <= 0:
            return
        a = math.exp(-dt / timescale)
        s = self.spec.idle * math.sqrt(1 - a * a)
        key = tuple(self.members)
        rows = self._idle_rows()
        noise = rng.normal(size=(len(key), 2))
        after = a * rows + s * noise
        self.idle.update(zip(key, after))
        self._idle_cache = (key, after)


def wander_all(groups: Sequence[StandingGroup], dt: float, rng: np.random.Generator) -> None:
    """:meth:`StandingGroup.wander` of each of ``groups`` in turn, with nothing else drawn
    from ``rng`` between them: their normal draws taken in one call (consecutive draws, the
    same numbers) and the offsets of all groups advanced by one set of array operations."""
    moving = [g for g in groups if g.spec.idle > 0]
    if not moving:
        return
    a = math.exp(-dt / 2.0)  # (wander's default timescale)
    root = math.sqrt(1 - a * a)
    keys, rows, scale = [], [], []
    for g in moving:
        keys.append(tuple(g.members))
        rows.append(g._idle_rows())
        scale.append(g.spec.idle * root)
    sizes = [len(k) for k in keys]
    noise = rng.normal(size=(sum(sizes), 2))
    if all(v == scale[0] for v in scale):  # (one amplitude: the same products)
        after = a * np.concatenate(rows) + scale[0] * noise
    else:
        after = a * np.concatenate(rows) + np.repeat(scale, sizes)[:, None] * noise
    store_idle(moving, keys, after)


def store_idle(groups: Sequence[StandingGroup], keys: Sequence[tuple], after: np.ndarray) -> None:
    """Give each of ``groups`` its rows of ``after`` (``float64[sum k, 2]`` m, the groups'
    idle offsets in order, ``keys`` their members as they were read) as its idle offsets, and
    keep them as its :meth:`StandingGroup._idle_rows` for the next step."""
    at = 0
    for g, key in zip(groups, keys):
        part = after[at : at + len(key)]
        g.idle.update(zip(key, part))
        g._idle_cache = (key, part)
        at += len(key)


def standing_spots(groups: Sequence[StandingGroup]) -> np.ndarray:
    """``np.concatenate([g.spot_array() for g in groups])`` for groups with members: their
    circles' spots and their idle offsets each stacked, then added once (the same sums)."""
    rings = np.concatenate([g._ring_rows() for g in groups])
    return rings + np.concatenate([g._idle_rows() for g in groups])


@dataclass
class QueueLine:
    """A queue at run time: units (lists of person ids) in order, the first being served.

    Attributes:
        spec: the scenario's queue.
        units: person-id lists, head first.
        service_left: seconds of service left for the head unit (None until it arrives).
    """

    spec: QueueSpec
    units: list[list[int]] = field(default_factory=list)
    service_left: float | None = None

    def spots(self) -> dict[int, np.ndarray]:
        """Where each queued person should stand (``float64[2]`` m), one spacing apart."""
        head = np.asarray(self.spec.head, float)
        d = np.asarray(self.spec.direction, float)
        out, k = {}, 0
        for unit in self.units:
            for pid in unit:
                out[pid] = head + d * self.spec.spacing * k
                k += 1
        return out
