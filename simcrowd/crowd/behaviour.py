"""What the crowd does besides steering: who enters, where they go, who stands, queues and leaves.

:class:`Behaviour` holds the people's plans over a :class:`~simcrowd.crowd.agents.People` store
and the physics :class:`~simcrowd.crowd.world.World` (it adds and removes the bodies):

- **spawning**: each source's units (a person alone or a group, size drawn from the
  source's weights) arrive as a Poisson process and are placed abreast in the source area
  where they fit (clear of walls and people); units that do not fit wait (at most 50 per
  source) and are tried again each step; formations are placed at the start;
- **routes**: a walking unit follows its :class:`Leg` s (waypoints, then a sink or a
  queue) together; reaching a leg's point within its reach moves the whole unit on;
- **standing groups**: members leave at ``leave_rate`` (walking off to one of the exits),
  a passer-by alone within 10 m joins at ``join_rate`` (walks to a free spot, then stands);
- **walking groups**: with a source's ``leave_rate``, members of its groups leave them
  mid-walk (alone, at their own speed, to one of the source's exits); a group left with one
  member is dissolved (the label of the one left is -1); with its ``join_rate``, the
  nearest person walking alone within 3 m joins a group (takes its route, label and speed
  at once, and the group forces draw them in);
- **queues**: units line up behind the head; the head unit, once all there, is served for
  an exponential time, then walks to the queue's exit;
- **sinks**: people inside the sink their route ends in, or outside the map, leave.

Random draws come from the one generator of the run, in a fixed order (the order of the
methods below within a step).
"""

from __future__ import annotations

import math

import numpy as np

from ..scenario import Distribution, Rect, Scenario
from ..scenario.limits import MAX_WAITING_UNITS
from .agents import APPROACH, QUEUE, STAND, WALK, People
from .groups import (
    QueueLine,
    StandingGroup,
    abreast_offsets,
    formation_radius,
    group_speed_factor,
    sample_unit_size,
    standing_spots,
    wander_all,
)
from .steering import Walls
from .walking import Leg, WalkingGroups, WalkingUnit
from .world import World

__all__ = ["Leg", "WalkingUnit", "Behaviour", "draw"]


def draw(d: Distribution, k: int, rng: np.random.Generator) -> np.ndarray:
    """``k`` values ``float64[k]`` of a clipped normal distribution ``d``."""
    return np.clip(rng.normal(d.mean, d.std, k), d.min, d.max)


class Behaviour(WalkingGroups):
    """The people's plans and the events that change them.

    Args:
        scenario: the validated scenario.
        people: the person store (the rows of ``world``'s pedestrians).
        world: the physics world; people are added to and removed from it here.
        walls: the scenario's walls (for the spawning clearance).
        rng: the run's random generator.

    Attributes:
        standing: the standing groups, in the scenario's order.
        queues: ``{name: QueueLine}``.
        units: ``{unit id: WalkingUnit}`` of everybody following a route.
    """

    def __init__(
        self,
        scenario: Scenario,
        people: People,
        world: World,
        walls: Walls,
        rng: np.random.Generator,
    ):
        self.scenario = scenario
        self.people = people
        self.world = world
        self.walls = walls
        self.rng = rng
        self.dt = scenario.dt
        self._sink_index = {name: k for k, name in enumerate(scenario.sinks)}
        self._sink_boxes = np.array(
            [[s.area.x0, s.area.y0, s.area.x1, s.area.y1] for s in scenario.sinks.values()], float
        ).reshape(-1, 4)
        self.units: dict[int, WalkingUnit] = {}
        self._next_unit = 0
        self._next_group = 0
        self._pending: dict[int, list[int]] = {i: [] for i in range(len(scenario.sources))}
        self.standing: list[StandingGroup] = []
        self.queues = {name: QueueLine(q) for name, q in scenario.queues.items()}
        self._standing_of: dict[int, StandingGroup] = {}
        self._queue_of: dict[int, QueueLine] = {}
        self._rows_of: dict[int, tuple] = {}
        self._standing_cache: tuple | None = None
        # (standing groups, whether none of them lets anybody join or leave)
        self._quiet: tuple[int, bool] = (-1, True)
        # walking groups whose members may leave or be joined (no draws at all when none)
        self._walk_events = any(src.leave_rate > 0 or src.join_rate > 0 for src in scenario.sources)

    # ------------------------------------------------------------------ bookkeeping
    def _new_group(self) -> int:
        g = self._next_group
        self._next_group += 1
        return g

    def _append(
        self, position: np.ndarray, target: np.ndarray, cols: dict[str, np.ndarray]
    ) -> None:
        self.world.add(position, cols["radius"], cols["mass"])
        self.people.append({**cols, "position": position, "target": target})

    def _delete(self, rows: np.ndarray) -> None:
        if rows.size == 0:
            return
        people = self.people
        for pid in people.pid[rows]:
            pid = int(pid)
            uid = int(people.unit[people.row(pid)])
            unit = self.units.get(uid)
            if unit is not None:
                unit.members.remove(pid)
                if not unit.members:
                    del self.units[uid]
        self.world.remove(rows)
        people.delete(rows)

    def _new_people(self, k: int) -> dict[str, np.ndarray]:
        spec = self.scenario.people
        pids = self.people.new_ids(k)
        return {
            "pid": pids,
            "v0": draw(spec.speed, k, self.rng),
            "radius": draw(spec.radius, k, self.rng),
            "height": draw(spec.height, k, self.rng),
            "mass": draw(spec.mass, k, self.rng),
        }

    def _is_free(self, pts: np.ndarray, radius: np.ndarray, area: Rect | None) -> bool:
        """Whether discs at ``pts`` fit: inside ``area`` (if given), clear of walls and people."""
        if area is not None and not all(area.contains(x, y) for x, y in pts):
            return False
        b = self.scenario.bounds
        if not all(b.contains(x, y) for x, y in pts):
            return False
        if len(self.walls):
            d = self.walls.distance(pts)
            if (d < radius[:, None] + 0.08).any():
                return False
        if self.people.n:
            d = np.linalg.norm(self.people.position[None, :, :] - pts[:, None, :], axis=2)
            if (d < radius[:, None] + self.people.radius[None, :] + 0.05).any():
                return False
        return True

    # ------------------------------------------------------------------ spawning
    def populate(self) -> None:
        """Place the scenario's formations, then each source's initial units."""
        for spec in self.scenario.formations:
            self._init_formation(spec)
        for si, src in enumerate(self.scenario.sources):
            for _ in range(src.initial):
                self._pending[si].append(sample_unit_size(src.group_sizes, self.rng))
            self._place_pending(si, tries=40)

    def _route_legs(self, route: tuple[str, ...], offset: np.ndarray) -> list[Leg]:
        sc = self.scenario
        legs = []
        for name in route:
            if name in sc.waypoints:
                w = sc.waypoints[name]
                legs.append(
                    Leg(np.array([w.x, w.y]) + offset * w.radius * 0.6, w.radius, "waypoint", name)
                )
            elif name in sc.sinks:
                legs.append(Leg(self._sink_point(name), 0.5, "sink", name))
            else:
                legs.append(Leg(np.asarray(sc.queues[name].head, float), 0.5, "queue", name))
        return legs

    def _sink_point(self, name: str) -> np.ndarray:
        r = self.scenario.sinks[name].area
        mx, my = min(0.3, (r.x1 - r.x0) / 4), min(0.3, (r.y1 - r.y0) / 4)
        return np.array(
            [self.rng.uniform(r.x0 + mx, r.x1 - mx), self.rng.uniform(r.y0 + my, r.y1 - my)]
        )

    def _sink_of(self, leg: Leg) -> int:
        return self._sink_index[leg.name] if leg.kind == "sink" else -1

    def _place_pending(self, si: int, tries: int = 6) -> None:
        src = self.scenario.sources[si]
        still = []
        for size in self._pending[si]:
            if not self._spawn_unit(src, size, tries):
                still.append(size)
        self._pending[si] = still[:MAX_WAITING_UNITS]

    def _spawn_unit(self, src, size: int, tries: int) -> bool:
        radius = draw(self.scenario.people.radius, size, self.rng)
        offset = self.rng.uniform(-1, 1, 2)
        legs = self._route_legs(src.route, offset)
        r = src.area
        for _ in range(tries):
            c = np.array([self.rng.uniform(r.x0, r.x1), self.rng.uniform(r.y0, r.y1)])
            pts = c + abreast_offsets(
                size, legs[0].point - c, 0.75 * self.scenario.group_spacing * src.spacing
            )
            if self._is_free(pts, radius, r):
                break
        else:
            return False
        uid = self._next_unit
        self._add_unit(pts, legs, radius, src.spacing)
        if src.leave_rate > 0 or src.join_rate > 0:
            unit = self.units[uid]
            unit.leave_rate, unit.exits, unit.join_rate = src.leave_rate, src.exits, src.join_rate
        return True

    def add_unit(self, position: np.ndarray, route: tuple[str, ...]) -> np.ndarray:
        """Place people walking together (alone when one) at ``position`` ``float[k, 2]`` m, no overlap check.

        ``route``: waypoint names ending with a sink or a queue, as in a scenario's sources.
        Returns their person ids ``int64[k]``.
        """
        position = np.asarray(position, float).reshape(-1, 2)
        sc = self.scenario
        for name in route[:-1]:
            if name not in sc.waypoints:
                raise ValueError(f"route: no waypoint named '{name}'")
        if route[-1] not in sc.sinks and route[-1] not in sc.queues:
            raise ValueError(f"route: must end with a sink or a queue, got '{route[-1]}'")
        legs = self._route_legs(tuple(route), self.rng.uniform(-1, 1, 2))
        return self._add_unit(position, legs, draw(sc.people.radius, position.shape[0], self.rng))

    def _add_unit(
        self, pts: np.ndarray, legs: list[Leg], radius: np.ndarray, spacing: float = 1.0
    ) -> np.ndarray:
        size = pts.shape[0]
        people = self._new_people(size)
        people["radius"] = radius
        uid = self._next_unit
        self._next_unit += 1
        gid = self._new_group() if size > 1 else -1
        v0 = (
            np.full(size, people["v0"].mean() * group_speed_factor(size))
            if size > 1
            else people["v0"]
        )
        self.units[uid] = WalkingUnit([int(p) for p in people["pid"]], legs, 0, gid)
        first = legs[0]
        direction = first.point - pts.mean(axis=0)
        heading = math.atan2(direction[1], direction[0])
        cols = {
            **people,
            "v0": v0,
            "unit": np.full(size, uid),
            "group": np.full(size, gid),
            "mode": np.full(size, WALK),
            "reach": np.full(size, first.reach),
            "heading": np.full(size, heading),
            "sink": np.full(size, self._sink_of(first)),
            "spacing": np.full(size, spacing),
        }
        self._append(pts, np.repeat(first.point[None], size, 0), cols)
        if first.kind == "queue":
            self._enter_queue(uid, first.name)
        return people["pid"]

    def _init_formation(self, spec) -> None:
        sg = StandingGroup(
            spec, phase=float(self.rng.uniform(0, 2 * math.pi)), scale=self.scenario.group_spacing
        )
        self.standing.append(sg)
        k = spec.size
        people = self._new_people(k)
        angles = sg.phase + 2 * math.pi * np.arange(k) / k
        radius = formation_radius(k, spec.radius, self.scenario.group_spacing)
        pts = np.asarray(spec.center)[None] + radius * np.stack([np.cos(angles), np.sin(angles)], 1)
        sg.members = [int(p) for p in people["pid"]]
        sg.group_id = self._new_group() if k > 1 else -1
        heading = np.arctan2(spec.center[1] - pts[:, 1], spec.center[0] - pts[:, 0])
        cols = {
            **people,
            "v0": np.minimum(people["v0"], 1.0),
            "unit": np.full(k, -1),
            "group": np.full(k, sg.group_id),
            "mode": np.full(k, STAND),
            "reach": np.full(k, 0.3),
            "heading": heading,
            "sink": np.full(k, -1),
        }
        self._append(pts, pts.copy(), cols)
        for pid in sg.members:
            self._standing_of[pid] = sg

    # ------------------------------------------------------------------ events
    def before_move(self, time: float) -> None:
        """Events at the start of a step at ``time`` s: arrivals, standing groups, queues."""
        self._arrivals(time)
        self._standing_events()
        self._queue_events()
        if self._walk_events:
            self._walking_events()

    def after_move(self) -> None:
        """Events after the people moved: joiners take their spots, routes advance, people leave."""
        self._join_arrivals()
        self._advance_routes()

    def _arrivals(self, time: float) -> None:
        for si, src in enumerate(self.scenario.sources):
            if src.rate > 0 and src.start <= time < src.stop:
                for _ in range(int(self.rng.poisson(src.rate * self.dt))):
                    self._pending[si].append(sample_unit_size(src.group_sizes, self.rng))
            if self._pending[si]:
                self._place_pending(si)

    def _standing_events(self) -> None:
        if self._standing_quiet():  # the idle motions are all that is drawn, in one call
            wander_all(self.standing, self.dt, self.rng)
        else:
            self._standing_draws()
        # spots -> targets (the members' rows of all groups at once; those walking up to a
        # group are no member of any)
        rows, _ = self._standing_rows()
        if rows.size:
            self.people.target[rows] = standing_spots([sg for sg in self.standing if sg.members])
        self._incoming_targets()

    def _standing_quiet(self) -> bool:
        """Whether no standing group lets anybody join or leave (their idle motions are then
        all that a step draws for them)."""
        if self._quiet[0] != len(self.standing):  # (groups are only ever added)
            specs = [sg.spec for sg in self.standing]
            self._quiet = (len(specs), all(s.leave_rate <= 0 and s.join_rate <= 0 for s in specs))
        return self._quiet[1]

    def _standing_draws(self) -> None:
        """Each standing group in turn: its idle motion, a member leaving, a passer-by joining."""
        people = self.people
        mode, group = people.mode, people.group
        for sg in self.standing:
            spec = sg.spec
            sg.wander(self.dt, self.rng)
            # a member leaves
            if spec.leave_rate > 0 and sg.members:
                leave = self.rng.random(len(sg.members)) < spec.leave_rate * self.dt
                for pid in [p for p, lv in zip(sg.members, leave) if lv]:
                    self._leave_standing(sg, pid)
            # a passer-by (walking alone) stops to join
            if (
                spec.join_rate > 0
                and sg.members
                and len(sg.members) + len(sg.incoming) < spec.max_size
                and self.rng.random() < spec.join_rate * self.dt
            ):
                alone = np.flatnonzero((mode == WALK) & (group == -1))
                if alone.size:
                    d = np.linalg.norm(people.position[alone] - sg.center, axis=1)
                    ok = d < 10.0
                    if ok.any():
                        row = int(alone[ok][np.argmin(d[ok])])
                        pid = int(people.pid[row])
                        self._detach_from_unit(row)
                        people.mode[row] = APPROACH
                        sg.incoming.add(pid)
                        self._standing_of[pid] = sg

    def _incoming_targets(self) -> None:
        """The targets of those walking up to a standing group: their spot on its circle."""
        people = self.people
        for sg in self.standing:
            for pid in sg.incoming:
                row = people.row(pid)
                to = people.position[row] - sg.center
                to /= max(np.linalg.norm(to), 1e-9)
                people.target[row] = sg.center + to * formation_radius(
                    len(sg.members) + 1, sg.spec.radius, sg.scale
                )

    def _member_rows(self, sg: StandingGroup) -> np.ndarray:
        """The rows ``int64[k]`` of ``sg``'s members, in their order (kept while neither the
        members nor the store's rows change)."""
        key = (self.people.layout, tuple(sg.members))
        hit = self._rows_of.get(id(sg))
        if hit is None or hit[0] != key:
            hit = (key, np.array([self.people.row(pid) for pid in sg.members], np.int64))
            self._rows_of[id(sg)] = hit
        return hit[1]

    def _standing_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """The rows ``int64[k]`` of all standing groups' members (group after group, each in
        its members' order) and their group's centre ``float64[k, 2]`` m; kept while neither
        the members nor the store's rows change."""
        key = (self.people.layout, tuple(tuple(sg.members) for sg in self.standing))
        hit = self._standing_cache
        if hit is None or hit[0] != key:
            with_members = [sg for sg in self.standing if sg.members]
            if with_members:
                rows = np.concatenate([self._member_rows(sg) for sg in with_members])
                centre = np.concatenate(
                    [np.repeat(sg.center[None], len(sg.members), 0) for sg in with_members]
                )
            else:
                rows, centre = np.zeros(0, np.int64), np.zeros((0, 2))
            hit = self._standing_cache = (key, rows, centre)
        return hit[1], hit[2]

    def _detach_from_unit(self, row: int) -> None:
        people = self.people
        pid = int(people.pid[row])
        uid = int(people.unit[row])
        if uid in self.units:
            self.units[uid].members.remove(pid)
            if not self.units[uid].members:
                del self.units[uid]
        people.unit[row] = -1
        people.walking_groups_changed()

    def _relabel(self, sg: StandingGroup) -> None:
        if len(sg.members) >= 2 and sg.group_id < 0:
            sg.group_id = self._new_group()
        elif len(sg.members) < 2:
            sg.group_id = -1
        for pid in sg.members:
            self.people.group[self.people.row(pid)] = sg.group_id

    def _leave_standing(self, sg: StandingGroup, pid: int) -> None:
        sg.remove(pid)
        del self._standing_of[pid]
        row = self.people.row(pid)
        exit_ = sg.spec.exits[int(self.rng.integers(len(sg.spec.exits)))]
        self._start_walk(row, [Leg(self._sink_point(exit_), 0.5, "sink", exit_)])
        self._relabel(sg)

    def _start_walk(self, row: int, legs: list[Leg]) -> None:
        people = self.people
        uid = self._next_unit
        self._next_unit += 1
        pid = int(people.pid[row])
        self.units[uid] = WalkingUnit([pid], legs, 0, -1)
        people.unit[row] = uid
        people.group[row] = -1
        people.mode[row] = WALK
        people.v0[row] = max(people.v0[row], 0.8)
        people.reach[row] = legs[0].reach
        people.sink[row] = self._sink_of(legs[0])
        people.target[row] = legs[0].point
        people.walking_groups_changed()

    def _join_arrivals(self) -> None:
        people = self.people
        for sg in self.standing:
            for pid in list(sg.incoming):
                row = people.row(pid)
                if np.linalg.norm(people.position[row] - people.target[row]) < 0.4:
                    sg.incoming.discard(pid)
                    sg.add(pid, people.position[row])
                    people.mode[row] = STAND
                    self._relabel(sg)

    def _enter_queue(self, uid: int, name: str) -> None:
        q = self.queues[name]
        unit = self.units[uid]
        q.units.append(list(unit.members))
        for pid in unit.members:
            self._queue_of[pid] = q
            self.people.mode[self.people.row(pid)] = QUEUE

    def _queue_events(self) -> None:
        people = self.people
        for q in self.queues.values():
            spots = q.spots()
            for pid, spot in spots.items():
                people.target[people.row(pid)] = spot
            if not q.units:
                continue
            head = q.units[0]
            if q.service_left is None:
                rows = [people.row(p) for p in head]
                if all(np.linalg.norm(people.position[r] - people.target[r]) < 0.4 for r in rows):
                    q.service_left = float(self.rng.exponential(q.spec.service_time))
            else:
                q.service_left -= self.dt
                if q.service_left <= 0:
                    q.units.pop(0)
                    q.service_left = None
                    exit_ = q.spec.exit
                    point = self._sink_point(exit_)
                    uid = int(people.unit[people.row(head[0])])
                    unit = self.units[uid]
                    unit.legs = [Leg(point, 0.5, "sink", exit_)]
                    unit.leg = 0
                    for pid in head:
                        row = people.row(pid)
                        del self._queue_of[pid]
                        people.mode[row] = WALK
                        people.target[row] = point
                        people.reach[row] = 0.5
                        people.sink[row] = self._sink_index[exit_]

    def _advance_routes(self) -> None:
        people = self.people
        walking = people.mode == WALK
        to = people.position - people.target
        d = np.sqrt(to[:, 0] * to[:, 0] + to[:, 1] * to[:, 1])
        hit = (walking & (d < people.reach)).nonzero()[0]
        gone = []
        for row in hit:
            uid = int(people.unit[row])
            unit = self.units.get(uid)
            if unit is None:
                continue
            leg = unit.legs[unit.leg]
            if leg.kind == "sink":
                gone.append(row)
                continue
            if np.linalg.norm(people.position[row] - leg.point) >= people.reach[row]:
                continue  # already advanced by a fellow member
            unit.leg += 1
            nxt = unit.legs[unit.leg]
            for pid in unit.members:
                r = people.row(pid)
                people.target[r] = nxt.point
                people.reach[r] = nxt.reach
                people.sink[r] = self._sink_of(nxt)
            if nxt.kind == "queue":
                self._enter_queue(uid, nxt.name)
        # people inside their sink area, or outside the map, leave
        b = self.scenario.bounds
        x, y = people.position[:, 0], people.position[:, 1]
        out = ((x < b.x0) | (x > b.x1) | (y < b.y0) | (y > b.y1)).nonzero()[0]
        if len(self._sink_boxes):  # a scenario may have no sinks (standing groups only)
            heading_out = walking & (people.sink >= 0)
            box = self._sink_boxes[np.maximum(people.sink, 0)].reshape(-1, 4)
            inside = (
                heading_out
                & (x >= box[:, 0])
                & (x <= box[:, 2])
                & (y >= box[:, 1])
                & (y <= box[:, 3])
            )
            gone += list(inside.nonzero()[0])
        if not gone and not out.size:
            return
        rows = np.unique(np.concatenate([np.asarray(gone, np.int64), out]))
        for row in rows:
            self._forget(int(people.pid[row]))
        self._delete(rows)

    def _forget(self, pid: int) -> None:
        """Drop a person who leaves the map from any standing group or queue."""
        sg = self._standing_of.pop(pid, None)
        if sg is not None:
            if pid in sg.incoming:
                sg.incoming.discard(pid)
            else:
                sg.remove(pid)
                self._relabel(sg)
        q = self._queue_of.pop(pid, None)
        if q is not None:
            for k, unit in enumerate(q.units):
                if pid in unit:
                    unit.remove(pid)
                    if not unit:
                        q.units.pop(k)
                        if k == 0:
                            q.service_left = None
                    break

    # ------------------------------------------------------------------ heading
    def facing(self) -> np.ndarray:
        """Where people with a fixed direction face, ``float64[n]`` rad (NaN for the others):
        standing people their group's centre, queueing people the queue's head."""
        people = self.people
        face = np.empty(people.n)
        face.fill(np.nan)
        rows, centre = self._standing_rows()
        if rows.size:
            d = centre - people.position[rows]
            face[rows] = [math.atan2(dy, dx) for dx, dy in d.tolist()]
        for q in self.queues.values():
            for unit in q.units:
                for pid in unit:
                    face[people.row(pid)] = math.atan2(-q.spec.direction[1], -q.spec.direction[0])
        return face
