"""The crowd simulation: scenario -> world -> one :class:`~simcrowd.state.FrameState` per output frame.

A fixed simulation step ``dt = 1 / (fps * steps_per_frame)`` (1/30 s by default): fixed so
that a run is reproducible bit for bit and the social forces stay stable; the output is
every ``steps_per_frame``-th step (15 fps by default, like JRDB). Each step:

1. events: arrivals at the sources (Poisson), joins and leaves of standing groups, queue
   service; people who reach a waypoint move on to the next, people in a sink leave;
2. steering, vectorised over everybody (:mod:`simcrowd.forces`): desired velocity towards
   the current target (speed capped by the free space ahead), pedestrian, wall and robot
   repulsion, Moussaid group forces for walking groups;
3. physics (:class:`~simcrowd.world.World`, pymunk): new velocities in, contacts resolved,
   positions out.

All randomness comes from one ``numpy.random.Generator`` seeded from the run's seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterator

import numpy as np

from . import forces
from .groups import (QueueLine, StandingGroup, abreast_offsets, formation_radius, group_speed_factor,
                     sample_unit_size)
from .scenario import Distribution, Rect, Scenario
from .state import FrameState
from .world import World

__all__ = ["SteeringParams", "Simulation", "simulate", "WALK", "APPROACH", "STAND", "QUEUE"]

# What a person is doing (``Simulation.mode``).
WALK, APPROACH, STAND, QUEUE = 0, 1, 2, 3


@dataclass(frozen=True)
class SteeringParams:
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
        attraction: beta2. member_repulsion, member_margin: beta3 and d0 (beyond r_i + r_k).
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
    member_repulsion: float = 1.0
    member_margin: float = 0.35
    arrive_time: float = 0.6
    max_speed_factor: float = 1.3

    def __post_init__(self) -> None:
        for name in ("tau", "headway_time", "ped_range", "neighbour_cutoff", "wall_range", "wall_cutoff",
                     "arrive_time", "max_speed_factor"):
            if not getattr(self, name) > 0:
                raise ValueError(f"SteeringParams.{name}: expected a positive number, got {getattr(self, name)!r}")
        if not 0 <= self.anisotropy <= 1:
            raise ValueError(f"SteeringParams.anisotropy: expected a number in [0, 1], got {self.anisotropy!r}")


@dataclass
class _Unit:
    """People who walk together: shared legs (target point, reach radius, kind, name)."""

    members: list[int]
    legs: list[tuple[np.ndarray, float, str, str]]
    leg: int
    group_id: int


_FIELDS = {  # per-person arrays, aligned with the world's rows
    "pid": np.int64, "v0": np.float64, "radius": np.float64, "height": np.float64, "mass": np.float64,
    "unit": np.int64, "group": np.int64, "mode": np.int8, "reach": np.float64, "heading": np.float64,
    "sink": np.int64,  # index of the sink the current leg ends in, -1 if none
}


def _draw(d: Distribution, k: int, rng: np.random.Generator) -> np.ndarray:
    return np.clip(rng.normal(d.mean, d.std, k), d.min, d.max)


class Simulation:
    """A running scenario.

    Args:
        scenario: the validated scenario.
        seed: seed of the run (``scenario.seed`` when None).
        params: steering model parameters.

    Per-person state (row ``k`` = person ``k`` of the current frame) lives in arrays:
    ``pid`` ``int64[n]``, ``position``/``velocity`` ``float64[n, 2]`` (m, m/s), ``heading``
    ``float64[n]`` rad, ``radius``/``height`` m, ``v0`` desired speed m/s, ``group``
    ``int64[n]`` label (-1 alone), ``mode`` ``int8[n]`` (WALK, APPROACH, STAND, QUEUE),
    ``target`` ``float64[n, 2]`` m.

    Robot hook: with ``scenario.robot`` the robot follows its path; call
    :meth:`set_robot_velocity` to drive it yourself instead (a navigation policy).
    """

    def __init__(self, scenario: Scenario, seed: int | None = None, params: SteeringParams = SteeringParams()):
        self.scenario = scenario
        self.params = params
        self.seed = scenario.seed if seed is None else int(seed)
        self.rng = np.random.default_rng(self.seed)
        self.dt = scenario.dt
        self.time = 0.0
        self.step_index = 0
        segs = scenario.wall_segments()
        self.world = World(segs)
        self._seg_a = np.array([a for a, _ in segs], float).reshape(-1, 2)
        self._seg_b = np.array([b for _, b in segs], float).reshape(-1, 2)
        self._sink_index = {name: k for k, name in enumerate(scenario.sinks)}
        self._sink_boxes = np.array([[s.area.x0, s.area.y0, s.area.x1, s.area.y1] for s in scenario.sinks.values()],
                                    float).reshape(-1, 4)
        self.a = {k: np.zeros(0, t) for k, t in _FIELDS.items()}
        self.position = np.zeros((0, 2))
        self.velocity = np.zeros((0, 2))
        self.target = np.zeros((0, 2))
        self._hvel = np.zeros((0, 2))
        self._row: dict[int, int] = {}
        self._units: dict[int, _Unit] = {}
        self._next_pid = 0
        self._next_unit = 0
        self._next_group = 0
        self._pending: dict[int, list[int]] = {i: [] for i in range(len(scenario.sources))}
        self._walk_groups: np.ndarray | None = None
        self.standing: list[StandingGroup] = []
        self.queues = {name: QueueLine(q) for name, q in scenario.queues.items()}
        self._standing_of: dict[int, StandingGroup] = {}
        self._queue_of: dict[int, QueueLine] = {}
        self._robot_external = False
        self._robot_leg = 1
        if scenario.robot is not None:
            (x0, y0), (x1, y1) = scenario.robot.path[0], scenario.robot.path[1]
            self.world.add_robot(x0, y0, scenario.robot.radius, math.atan2(y1 - y0, x1 - x0))
        for spec in scenario.formations:
            self._init_formation(spec)
        for si, src in enumerate(scenario.sources):
            for _ in range(src.initial):
                self._pending[si].append(sample_unit_size(src.group_sizes, self.rng))
            self._place_pending(si, tries=40)

    # ------------------------------------------------------------------ bookkeeping
    @property
    def n(self) -> int:
        return int(self.a["pid"].shape[0])

    def _new_group(self) -> int:
        g = self._next_group
        self._next_group += 1
        return g

    def _append(self, position: np.ndarray, target: np.ndarray, cols: dict[str, np.ndarray]) -> None:
        self.world.add(position, cols["radius"], cols["mass"])
        for k, t in _FIELDS.items():
            self.a[k] = np.concatenate([self.a[k], np.asarray(cols[k], t)])
        self.position = np.concatenate([self.position, position])
        self.velocity = np.concatenate([self.velocity, np.zeros_like(position)])
        self.target = np.concatenate([self.target, target])
        self._hvel = np.concatenate([self._hvel, np.zeros_like(position)])
        self._reindex()

    def _delete(self, rows: np.ndarray) -> None:
        if rows.size == 0:
            return
        for pid in self.a["pid"][rows]:
            pid = int(pid)
            unit = self._units.get(int(self.a["unit"][self._row[pid]]))
            if unit is not None:
                unit.members.remove(pid)
                if not unit.members:
                    del self._units[int(self.a["unit"][self._row[pid]])]
        self.world.remove(rows)
        keep = np.ones(self.n, bool)
        keep[rows] = False
        for k in self.a:
            self.a[k] = self.a[k][keep]
        self.position, self.velocity = self.position[keep], self.velocity[keep]
        self.target, self._hvel = self.target[keep], self._hvel[keep]
        self._reindex()

    def _reindex(self) -> None:
        self._row = {int(p): k for k, p in enumerate(self.a["pid"])}
        self._walk_groups = None

    def _people(self, k: int) -> dict[str, np.ndarray]:
        spec = self.scenario.people
        pids = np.arange(self._next_pid, self._next_pid + k)
        self._next_pid += k
        return {"pid": pids, "v0": _draw(spec.speed, k, self.rng), "radius": _draw(spec.radius, k, self.rng),
                "height": _draw(spec.height, k, self.rng), "mass": _draw(spec.mass, k, self.rng)}

    def _is_free(self, pts: np.ndarray, radius: np.ndarray, area: Rect | None) -> bool:
        """Whether discs at ``pts`` fit: inside ``area`` (if given), clear of walls and people."""
        if area is not None and not all(area.contains(x, y) for x, y in pts):
            return False
        b = self.scenario.bounds
        if not all(b.contains(x, y) for x, y in pts):
            return False
        if self._seg_a.shape[0]:
            _, d = forces._segment_distance(pts, self._seg_a, self._seg_b)
            if (d < radius[:, None] + 0.08).any():
                return False
        if self.n:
            d = np.linalg.norm(self.position[None, :, :] - pts[:, None, :], axis=2)
            if (d < radius[:, None] + self.a["radius"][None, :] + 0.05).any():
                return False
        return True

    # ------------------------------------------------------------------ spawning
    def _route_legs(self, route: tuple[str, ...], offset: np.ndarray) -> list[tuple[np.ndarray, float, str, str]]:
        sc = self.scenario
        legs = []
        for name in route:
            if name in sc.waypoints:
                w = sc.waypoints[name]
                legs.append((np.array([w.x, w.y]) + offset * w.radius * 0.6, w.radius, "waypoint", name))
            elif name in sc.sinks:
                legs.append((self._sink_point(name), 0.5, "sink", name))
            else:
                legs.append((np.asarray(sc.queues[name].head, float), 0.5, "queue", name))
        return legs

    def _sink_point(self, name: str) -> np.ndarray:
        r = self.scenario.sinks[name].area
        mx, my = min(0.3, (r.x1 - r.x0) / 4), min(0.3, (r.y1 - r.y0) / 4)
        return np.array([self.rng.uniform(r.x0 + mx, r.x1 - mx), self.rng.uniform(r.y0 + my, r.y1 - my)])

    def _sink_of(self, leg) -> int:
        return self._sink_index[leg[3]] if leg[2] == "sink" else -1

    def _place_pending(self, si: int, tries: int = 6) -> None:
        src = self.scenario.sources[si]
        still = []
        for size in self._pending[si]:
            if not self._spawn_unit(src, size, tries):
                still.append(size)
        self._pending[si] = still[:50]

    def _spawn_unit(self, src, size: int, tries: int) -> bool:
        radius = _draw(self.scenario.people.radius, size, self.rng)
        offset = self.rng.uniform(-1, 1, 2)
        legs = self._route_legs(src.route, offset)
        r = src.area
        for _ in range(tries):
            c = np.array([self.rng.uniform(r.x0, r.x1), self.rng.uniform(r.y0, r.y1)])
            pts = c + abreast_offsets(size, legs[0][0] - c)
            if self._is_free(pts, radius, r):
                break
        else:
            return False
        self._add_unit(pts, legs, radius)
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
        return self._add_unit(position, legs, _draw(sc.people.radius, position.shape[0], self.rng))

    def _add_unit(self, pts: np.ndarray, legs, radius: np.ndarray) -> np.ndarray:
        size = pts.shape[0]
        people = self._people(size)
        people["radius"] = radius
        uid = self._next_unit
        self._next_unit += 1
        gid = self._new_group() if size > 1 else -1
        v0 = np.full(size, people["v0"].mean() * group_speed_factor(size)) if size > 1 else people["v0"]
        self._units[uid] = _Unit([int(p) for p in people["pid"]], legs, 0, gid)
        direction = legs[0][0] - pts.mean(axis=0)
        heading = math.atan2(direction[1], direction[0])
        cols = {**people, "v0": v0, "unit": np.full(size, uid), "group": np.full(size, gid),
                "mode": np.full(size, WALK), "reach": np.full(size, legs[0][1]), "heading": np.full(size, heading),
                "sink": np.full(size, self._sink_of(legs[0]))}
        self._append(pts, np.repeat(legs[0][0][None], size, 0), cols)
        if legs[0][2] == "queue":
            self._enter_queue(uid, legs[0][3])
        return people["pid"]

    def _init_formation(self, spec) -> None:
        sg = StandingGroup(spec, phase=float(self.rng.uniform(0, 2 * math.pi)))
        self.standing.append(sg)
        k = spec.size
        people = self._people(k)
        angles = sg.phase + 2 * math.pi * np.arange(k) / k
        radius = formation_radius(k, spec.radius)
        pts = np.asarray(spec.center)[None] + radius * np.stack([np.cos(angles), np.sin(angles)], 1)
        sg.members = [int(p) for p in people["pid"]]
        sg.group_id = self._new_group() if k > 1 else -1
        heading = np.arctan2(spec.center[1] - pts[:, 1], spec.center[0] - pts[:, 0])
        cols = {**people, "v0": np.minimum(people["v0"], 1.0), "unit": np.full(k, -1), "group": np.full(k, sg.group_id),
                "mode": np.full(k, STAND), "reach": np.full(k, 0.3), "heading": heading, "sink": np.full(k, -1)}
        self._append(pts, pts.copy(), cols)
        for pid in sg.members:
            self._standing_of[pid] = sg

    # ------------------------------------------------------------------ events
    def _arrivals(self) -> None:
        for si, src in enumerate(self.scenario.sources):
            if src.rate > 0 and src.start <= self.time < src.stop:
                for _ in range(int(self.rng.poisson(src.rate * self.dt))):
                    self._pending[si].append(sample_unit_size(src.group_sizes, self.rng))
            if self._pending[si]:
                self._place_pending(si)

    def _standing_events(self) -> None:
        mode, group = self.a["mode"], self.a["group"]
        for sg in self.standing:
            spec = sg.spec
            sg.wander(self.dt, self.rng)
            # a member leaves
            if spec.leave_rate > 0 and sg.members:
                leave = self.rng.random(len(sg.members)) < spec.leave_rate * self.dt
                for pid in [p for p, lv in zip(sg.members, leave) if lv]:
                    self._leave_standing(sg, pid)
            # a passer-by (walking alone) stops to join
            if spec.join_rate > 0 and sg.members and len(sg.members) + len(sg.incoming) < spec.max_size \
                    and self.rng.random() < spec.join_rate * self.dt:
                alone = np.flatnonzero((mode == WALK) & (group == -1))
                if alone.size:
                    d = np.linalg.norm(self.position[alone] - sg.center, axis=1)
                    ok = d < 10.0
                    if ok.any():
                        row = int(alone[ok][np.argmin(d[ok])])
                        pid = int(self.a["pid"][row])
                        self._detach_from_unit(row)
                        self.a["mode"][row] = APPROACH
                        sg.incoming.add(pid)
                        self._standing_of[pid] = sg
        # spots -> targets
        for sg in self.standing:
            for pid, spot in sg.spots().items():
                self.target[self._row[pid]] = spot
            for pid in sg.incoming:
                row = self._row[pid]
                to = self.position[row] - sg.center
                to /= max(np.linalg.norm(to), 1e-9)
                self.target[row] = sg.center + to * formation_radius(len(sg.members) + 1, sg.spec.radius)

    def _detach_from_unit(self, row: int) -> None:
        pid = int(self.a["pid"][row])
        uid = int(self.a["unit"][row])
        if uid in self._units:
            self._units[uid].members.remove(pid)
            if not self._units[uid].members:
                del self._units[uid]
        self.a["unit"][row] = -1
        self._walk_groups = None

    def _relabel(self, sg: StandingGroup) -> None:
        if len(sg.members) >= 2 and sg.group_id < 0:
            sg.group_id = self._new_group()
        elif len(sg.members) < 2:
            sg.group_id = -1
        for pid in sg.members:
            self.a["group"][self._row[pid]] = sg.group_id

    def _leave_standing(self, sg: StandingGroup, pid: int) -> None:
        sg.remove(pid)
        del self._standing_of[pid]
        row = self._row[pid]
        exit_ = sg.spec.exits[int(self.rng.integers(len(sg.spec.exits)))]
        self._start_walk(row, [(self._sink_point(exit_), 0.5, "sink", exit_)])
        self._relabel(sg)

    def _start_walk(self, row: int, legs) -> None:
        uid = self._next_unit
        self._next_unit += 1
        pid = int(self.a["pid"][row])
        self._units[uid] = _Unit([pid], legs, 0, -1)
        self.a["unit"][row] = uid
        self.a["group"][row] = -1
        self.a["mode"][row] = WALK
        self.a["v0"][row] = max(self.a["v0"][row], 0.8)
        self.a["reach"][row] = legs[0][1]
        self.a["sink"][row] = self._sink_of(legs[0])
        self.target[row] = legs[0][0]
        self._walk_groups = None

    def _join_arrivals(self) -> None:
        for sg in self.standing:
            for pid in list(sg.incoming):
                row = self._row[pid]
                if np.linalg.norm(self.position[row] - self.target[row]) < 0.4:
                    sg.incoming.discard(pid)
                    sg.add(pid, self.position[row])
                    self.a["mode"][row] = STAND
                    self._relabel(sg)

    def _enter_queue(self, uid: int, name: str) -> None:
        q = self.queues[name]
        unit = self._units[uid]
        q.units.append(list(unit.members))
        for pid in unit.members:
            self._queue_of[pid] = q
            self.a["mode"][self._row[pid]] = QUEUE

    def _queue_events(self) -> None:
        for q in self.queues.values():
            spots = q.spots()
            for pid, spot in spots.items():
                self.target[self._row[pid]] = spot
            if not q.units:
                continue
            head = q.units[0]
            if q.service_left is None:
                rows = [self._row[p] for p in head]
                if all(np.linalg.norm(self.position[r] - self.target[r]) < 0.4 for r in rows):
                    q.service_left = float(self.rng.exponential(q.spec.service_time))
            else:
                q.service_left -= self.dt
                if q.service_left <= 0:
                    q.units.pop(0)
                    q.service_left = None
                    exit_ = q.spec.exit
                    point = self._sink_point(exit_)
                    uid = int(self.a["unit"][self._row[head[0]]])
                    unit = self._units[uid]
                    unit.legs = [(point, 0.5, "sink", exit_)]
                    unit.leg = 0
                    for pid in head:
                        row = self._row[pid]
                        del self._queue_of[pid]
                        self.a["mode"][row] = WALK
                        self.target[row] = point
                        self.a["reach"][row] = 0.5
                        self.a["sink"][row] = self._sink_index[exit_]

    def _advance_routes(self) -> None:
        walking = self.a["mode"] == WALK
        d = np.linalg.norm(self.position - self.target, axis=1)
        hit = np.flatnonzero(walking & (d < self.a["reach"]))
        gone = []
        for row in hit:
            uid = int(self.a["unit"][row])
            unit = self._units.get(uid)
            if unit is None:
                continue
            point, _, kind, name = unit.legs[unit.leg]
            if kind == "sink":
                gone.append(row)
                continue
            if np.linalg.norm(self.position[row] - point) >= self.a["reach"][row]:
                continue  # already advanced by a fellow member
            unit.leg += 1
            nxt = unit.legs[unit.leg]
            for pid in unit.members:
                r = self._row[pid]
                self.target[r] = nxt[0]
                self.a["reach"][r] = nxt[1]
                self.a["sink"][r] = self._sink_of(nxt)
            if nxt[2] == "queue":
                self._enter_queue(uid, nxt[3])
        # people inside their sink area, or outside the map, leave
        b = self.scenario.bounds
        x, y = self.position[:, 0], self.position[:, 1]
        out = np.flatnonzero((x < b.x0) | (x > b.x1) | (y < b.y0) | (y > b.y1))
        if len(self._sink_boxes):  # a scenario may have no sinks (standing groups only)
            heading_out = walking & (self.a["sink"] >= 0)
            box = self._sink_boxes[np.maximum(self.a["sink"], 0)].reshape(-1, 4)
            inside = heading_out & (x >= box[:, 0]) & (x <= box[:, 2]) & (y >= box[:, 1]) & (y <= box[:, 3])
            gone += list(np.flatnonzero(inside))
        rows = np.unique(np.concatenate([np.asarray(gone, np.int64), out]))
        for row in rows:
            self._forget(int(self.a["pid"][row]))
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

    # ------------------------------------------------------------------ robot
    def set_robot_velocity(self, vx: float, vy: float, yaw: float | None = None) -> None:
        """Drive the robot (m/s, rad) from outside; its scripted path is abandoned from now on."""
        self._robot_external = True
        self.world.set_robot(vx=vx, vy=vy, yaw=yaw)

    def _robot_control(self) -> None:
        spec = self.scenario.robot
        if spec is None or self._robot_external:
            return
        pose = self.world.robot_pose()
        path = spec.path
        tx, ty = path[self._robot_leg]
        dx, dy = tx - pose.x, ty - pose.y
        dist = math.hypot(dx, dy)
        if dist < max(spec.speed * self.dt, 0.05):
            if self._robot_leg + 1 < len(path):
                self._robot_leg += 1
            elif spec.loop:
                self._robot_leg = 0
            else:
                self.world.set_robot(vx=0.0, vy=0.0)
                return
            tx, ty = path[self._robot_leg]
            dx, dy = tx - pose.x, ty - pose.y
            dist = math.hypot(dx, dy)
        speed = min(spec.speed, dist / self.dt)
        self.world.set_robot(vx=speed * dx / max(dist, 1e-9), vy=speed * dy / max(dist, 1e-9),
                             yaw=math.atan2(dy, dx) if dist > 1e-6 else None)

    # ------------------------------------------------------------------ step
    def _walking_groups(self) -> np.ndarray:
        """Dense walking-group index ``int64[n]`` (-1: alone or not walking)."""
        if self._walk_groups is None:
            g = np.where((self.a["mode"] == WALK) & (self.a["group"] >= 0), self.a["group"], -1)
            out = np.full(self.n, -1, np.int64)
            m = g >= 0
            if m.any():
                _, inv = np.unique(g[m], return_inverse=True)
                out[m] = inv
            self._walk_groups = out
        return self._walk_groups

    def steering(self) -> np.ndarray:
        """Accelerations ``float64[n, 2]`` m/s^2 of everybody at the current state."""
        p = self.params
        pos, vel, a = self.position, self.velocity, self.a
        mode, radius = a["mode"], a["radius"]
        e, dist = forces.unit(self.target - pos)
        facing = np.stack([np.cos(a["heading"]), np.sin(a["heading"])], axis=1)
        moving = (mode == WALK) | (mode == APPROACH)
        look = np.where(moving[:, None], e, facing)
        # the robot is one more body to keep clear of
        robot = self.world.robot_pose()
        if robot is not None:
            pos_x = np.vstack([pos, [[robot.x, robot.y]]])
            rad_x = np.append(radius, self.world.robot_radius)
            look_x = np.vstack([look, [[math.cos(robot.yaw), math.sin(robot.yaw)]]])
        else:
            pos_x, rad_x, look_x = pos, radius, look
        pairs = forces.neighbour_pairs(pos_x, p.neighbour_cutoff)
        n = self.n
        # desired speed: free speed, slowing down to stop on a spot; capped by the space ahead
        v0 = a["v0"]
        speed = np.where(mode == WALK, v0, np.minimum(v0, np.maximum(dist - 0.03, 0.0) / p.arrive_time))
        vel_x = np.vstack([vel, [[robot.vx, robot.vy]]]) if robot is not None else vel
        gap = forces.headway(pos_x, look_x, rad_x, pairs, vel_x)[:n]
        speed = np.minimum(speed, gap / p.headway_time)
        acc = forces.driving(vel, e * speed[:, None], p.tau)
        # pedestrian repulsion: weaker among friends, none inside a standing group
        group_x = np.append(a["group"], -2) if robot is not None else a["group"]
        gi, gj = group_x[pairs[:, 0]], group_x[pairs[:, 1]]
        weight = np.where((gi >= 0) & (gi == gj), p.same_group_weight, 1.0)
        if robot is not None:
            weight = np.where((pairs[:, 1] == n), 2.0, weight)  # keep a wider berth from the robot
        stand_x = np.append(mode == STAND, False) if robot is not None else mode == STAND
        weight = np.where(stand_x[pairs[:, 0]] & stand_x[pairs[:, 1]] & (gi == gj), 0.0, weight)
        acc += forces.pair_repulsion(pos_x, look_x, rad_x, pairs, p.ped_strength, p.ped_range, p.anisotropy, weight)[:n]
        acc += forces.evasion(pos_x, look_x, vel_x, rad_x, pairs, np.where(moving, v0, 0.0) if robot is None
                              else np.append(np.where(moving, v0, 0.0), 0.0), p.evasion_strength, p.evasion_range)[:n]
        acc += forces.wall_repulsion(pos, radius, self._seg_a, self._seg_b, p.wall_strength, p.wall_range, p.wall_cutoff)
        wg = self._walking_groups()
        if (wg >= 0).any():
            acc += forces.group_gaze(pos, vel, e, wg, p.gaze, p.gaze_half_angle)
            acc += forces.group_attraction(pos, wg, p.attraction)
            wg_x = np.append(wg, -1) if robot is not None else wg
            acc += forces.group_repulsion(pos_x, rad_x, wg_x, pairs, p.member_repulsion, p.member_margin)[:n]
        return acc

    def step(self) -> None:
        """Advance the simulation by one step of ``dt`` seconds."""
        self._arrivals()
        self._standing_events()
        self._queue_events()
        self._robot_control()
        dt, p = self.dt, self.params
        if self.n:
            vel = self.velocity + self.steering() * dt
            cap = p.max_speed_factor * np.maximum(self.a["v0"], 0.3)
            _, speed = forces.unit(vel)
            vel *= np.minimum(1.0, cap / np.maximum(speed, 1e-9))[:, None]
            self.position, self.velocity = self.world.step(vel, dt)
            self._update_heading()
            self._join_arrivals()
            self._advance_routes()
        else:
            self.world.step(np.zeros((0, 2)), dt)
        self.step_index += 1
        self.time = self.step_index * dt

    def _update_heading(self) -> None:
        a, dt = self.a, self.dt
        self._hvel += (self.velocity - self._hvel) * min(1.0, dt / 0.3)
        _, hs = forces.unit(self._hvel)
        walk_h = np.arctan2(self._hvel[:, 1], self._hvel[:, 0])
        # standing people face their group's centre, queueing people the queue's head
        face = np.full(self.n, np.nan)
        for sg in self.standing:
            for pid in sg.members:
                r = self._row[pid]
                d = sg.center - self.position[r]
                face[r] = math.atan2(d[1], d[0])
        for q in self.queues.values():
            for unit in q.units:
                for pid in unit:
                    face[self._row[pid]] = math.atan2(-q.spec.direction[1], -q.spec.direction[0])
        h = a["heading"]
        h = np.where(hs > 0.3, walk_h, h)
        fixed = ~np.isnan(face) & (hs < 0.3)
        h = np.where(fixed, h + _wrap(np.nan_to_num(face) - h) * min(1.0, dt / 0.5), h)
        a["heading"] = _wrap(h)

    # ------------------------------------------------------------------ output
    def frame_state(self, frame: int) -> FrameState:
        """The current state as output frame ``frame`` (copies; safe to keep)."""
        a = self.a
        return FrameState(frame=frame, time=round(self.time, 9), ids=a["pid"].copy(), position=self.position.copy(),
                          velocity=self.velocity.copy(), heading=a["heading"].copy(), radius=a["radius"].copy(),
                          height=a["height"].copy(), group=a["group"].copy(), robot=self.world.robot_pose())

    def frames(self, duration: float | None = None, progress: bool = False) -> Iterator[FrameState]:
        """Run for ``duration`` s (the scenario's when None), yielding frame 0 (now) and every output frame after."""
        duration = self.scenario.duration if duration is None else duration
        spf = self.scenario.steps_per_frame
        n_frames = int(math.floor(duration * self.scenario.fps + 1e-9))
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=n_frames, unit="frame", desc=self.scenario.name, leave=False, disable=None)
        yield self.frame_state(0)
        for f in range(1, n_frames + 1):
            for _ in range(spf):
                self.step()
            if bar is not None:
                bar.update(1)
            yield self.frame_state(f)
        if bar is not None:
            bar.close()


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def simulate(scenario: Scenario, seed: int | None = None, duration: float | None = None,
             progress: bool = False) -> Iterator[FrameState]:
    """Frames of a fresh run of ``scenario`` (see :meth:`Simulation.frames`)."""
    return Simulation(scenario, seed).frames(duration, progress)
