"""Scenario records: the frozen, validated description of a scene.

A scenario describes a map (bounds, walls, obstacles), where people come from and go to
(sources with rates and routes, waypoints, sinks, queues), the social groups (group-size
distribution, standing conversational groups with join/leave rates), person attributes,
an optional robot, the sensor (:class:`~simcrowd.sensors.config.SensorConfig`: camera,
visibility, detector and tracker noise), duration, frame rate and seed. The records are
built by :mod:`.parse` from a YAML file (``docs/scenarios.md`` is the annotated schema).

Every record checks itself on construction (:class:`groupdet.params.Validated`, the ranges
of :data:`.limits.LIMITS`): a record built in Python, or changed with
:func:`dataclasses.replace`, is refused as a file holding the same values would be. A part
alone raises :class:`~groupdet.errors.ConfigError` (``Source.rate: expected a number in
[0.0, 50.0], got 60``); :class:`Scenario` also checks what its parts refer to (route names,
sinks, areas clear of walls, the people a spawn area fits, the bytes a run writes) and
raises :class:`~simcrowd.errors.ScenarioError` naming its file and the key path
(``campus.yaml: sources[0].rate: ...``).

All lengths are meters, times seconds, rates per second.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

from groupdet.errors import ConfigError
from groupdet.params import STRING, Interval, Satisfies, Validated, check_params

from ..errors import ScenarioError
from ..sensors.config import SensorConfig
from .geometry import WorldShape
from .limits import GROUP_SIZE, LIMITS, budget_problem, initial_problem

__all__ = [
    "Distribution",
    "Rect",
    "Waypoint",
    "Sink",
    "Source",
    "Formation",
    "Queue",
    "RobotSpec",
    "NavSpec",
    "PeopleSpec",
    "Scenario",
    "DEFAULT_GROUP_SIZES",
    "sizes_problem",
    "initial_problem",
]

# Weights of spawned units by size (1 = a person alone). About 40 % of people walk alone,
# most groups are pairs, a few have 3-6 members: like the UCY scenes (31-45 % alone).
DEFAULT_GROUP_SIZES: tuple[tuple[int, float], ...] = (
    (1, 0.60),
    (2, 0.30),
    (3, 0.07),
    (4, 0.02),
    (5, 0.007),
    (6, 0.003),
)


def _is_finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _is_point(v: Any) -> bool:
    return isinstance(v, tuple) and len(v) == 2 and all(map(_is_finite, v))


_FINITE = Satisfies(_is_finite, "a finite number")
_POINT = Satisfies(_is_point, "a point (x, y) of finite numbers")
_NAMES = Satisfies(
    lambda v: isinstance(v, tuple) and all(isinstance(n, str) for n in v), "a tuple of names"
)


def _limits(record: str, *names: str, optional: tuple[str, ...] = ()) -> dict[str, list]:
    """The constraints of ``record``'s fields ``names`` from :data:`.limits.LIMITS`."""
    return {n: [LIMITS[f"{record}.{n}"]] + ([None] if n in optional else []) for n in names}


def _instance(cls: type, what: str) -> Satisfies:
    return Satisfies(lambda v: isinstance(v, cls), what)


def sizes_problem(sizes: Any) -> str | None:
    """Why ``sizes`` is not a valid ``group_sizes`` (``((size, weight), ...)``: sizes 1-12,
    weights >= 0 summing to 1), or None."""
    ok = (
        isinstance(sizes, tuple)
        and len(sizes) > 0
        and all(isinstance(e, tuple) and len(e) == 2 for e in sizes)
        and all(GROUP_SIZE.is_satisfied_by(k) and _is_finite(w) and w >= 0 for k, w in sizes)
        and abs(sum(w for _, w in sizes) - 1.0) <= 1e-9
    )
    return (
        None
        if ok
        else f"expected ((size, weight), ...) with sizes 1-12 and weights >= 0 summing to 1, got {sizes!r}"
    )


@dataclass(frozen=True)
class Distribution(Validated):
    """A normal distribution clipped to ``[min, max]`` (``std`` 0 gives a constant); every
    person attribute is positive."""

    mean: float
    std: float
    min: float
    max: float

    constraints: ClassVar = _limits("Distribution", "mean", "std", "min", "max")

    def check(self) -> None:
        super().check()
        if not self.min <= self.mean <= self.max:
            raise ConfigError(
                "Distribution",
                f"expected min <= mean <= max, got {self.min:g} <= {self.mean:g} <= {self.max:g}",
            )


@dataclass(frozen=True)
class Rect(Validated):
    """An axis-aligned rectangle ``[x0, y0, x1, y1]`` in meters, ``x0 < x1``, ``y0 < y1``."""

    x0: float
    y0: float
    x1: float
    y1: float

    constraints: ClassVar = {k: [_FINITE] for k in ("x0", "y0", "x1", "y1")}

    def check(self) -> None:
        super().check()
        if not (self.x0 < self.x1 and self.y0 < self.y1):
            raise ConfigError(
                "Rect",
                f"expected x0 < x1 and y0 < y1, got [{self.x0:g}, {self.y0:g}, {self.x1:g}, {self.y1:g}]",
            )

    @property
    def center(self) -> tuple[float, float]:
        return ((self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2)

    @property
    def area(self) -> float:
        return (self.x1 - self.x0) * (self.y1 - self.y0)

    def contains(self, x: float, y: float) -> bool:
        return self.x0 <= x <= self.x1 and self.y0 <= y <= self.y1


@dataclass(frozen=True)
class Waypoint(Validated):
    """A point people walk through; reached within ``radius`` m."""

    name: str
    x: float
    y: float
    radius: float

    constraints: ClassVar = {
        "name": [STRING],
        "x": [_FINITE],
        "y": [_FINITE],
        **_limits("Waypoint", "radius"),
    }


@dataclass(frozen=True)
class Sink(Validated):
    """An area where people leave the scene."""

    name: str
    area: Rect

    constraints: ClassVar = {"name": [STRING], "area": [_instance(Rect, "a Rect")]}


@dataclass(frozen=True)
class Source(Validated):
    """Where walking units (people alone or groups) enter.

    Attributes:
        name: source name.
        area: spawn rectangle.
        rate: units per second (Poisson arrivals); 0 for none after the start.
        initial: units placed at time 0.
        route: waypoint names, ending with a sink or a queue name.
        group_sizes: ``((size, weight), ...)``, weights summing to 1.
        start, stop: arrivals only within ``[start, stop)`` seconds.
        leave_rate: per member of a walking group, per second: a member leaves the group
            mid-walk, walking alone to one of ``exits`` (0: groups stay together).
        exits: sink names leavers walk to.
        join_rate: per walking group of this source, per second: the nearest person walking
            alone within :data:`.limits.WALK_JOIN_REACH` m joins it (takes its route); 0 for none.
        spacing: factor on the scenario's ``group_spacing`` for this source's walking groups
            (their start spacing, member margin and attraction reach); default 1.
    """

    name: str
    area: Rect
    rate: float
    initial: int
    route: tuple[str, ...]
    group_sizes: tuple[tuple[int, float], ...]
    start: float
    stop: float
    leave_rate: float = 0.0
    exits: tuple[str, ...] = ()
    join_rate: float = 0.0
    spacing: float = 1.0

    constraints: ClassVar = {
        "name": [STRING],
        "area": [_instance(Rect, "a Rect")],
        "route": [
            Satisfies(lambda v: _NAMES.is_satisfied_by(v) and len(v) > 0, "a route of names")
        ],
        "exits": [_NAMES],
        **_limits(
            "Source", "rate", "initial", "start", "stop", "leave_rate", "join_rate", "spacing"
        ),
    }

    def check(self) -> None:
        super().check()
        problem = sizes_problem(self.group_sizes)
        if problem:
            raise ConfigError("Source.group_sizes", problem)
        if self.stop < self.start:
            raise ConfigError(
                "Source.stop", f"expected stop >= start ({self.start:g}), got {self.stop:g}"
            )
        if self.leave_rate > 0 and not self.exits:
            raise ConfigError(
                "Source.leave_rate",
                "members who leave need somewhere to go: add exits: [SINK, ...]",
            )


@dataclass(frozen=True)
class Formation(Validated):
    """A standing (or seated) conversational group in F-formation.

    Members stand on a circle of ``radius`` m around the o-space centre, facing it.

    Attributes:
        name: formation name.
        center: o-space centre ``(x, y)``.
        size: members at the start (>= 1).
        radius: circle radius in meters; None = chosen from the size (0.55 m for 2 ... ).
        join_rate: passers-by (people walking alone) who stop to join, per second.
        leave_rate: per member, per second (a member leaves for one of ``exits``).
        max_size: joining stops at this size.
        exits: sink names leavers walk to.
        idle: amplitude of the idle motion in meters (0 when seated).
    """

    name: str
    center: tuple[float, float]
    size: int
    radius: float | None
    join_rate: float
    leave_rate: float
    max_size: int
    exits: tuple[str, ...]
    idle: float

    constraints: ClassVar = {
        "name": [STRING],
        "center": [_POINT],
        "exits": [_NAMES],
        **_limits(
            "Formation",
            "size",
            "radius",
            "join_rate",
            "leave_rate",
            "max_size",
            "idle",
            optional=("radius",),
        ),
    }

    def check(self) -> None:
        super().check()
        if self.max_size < self.size:
            raise ConfigError(
                "Formation.max_size",
                f"expected max_size >= size ({self.size}), got {self.max_size}",
            )
        if self.leave_rate > 0 and not self.exits:
            raise ConfigError(
                "Formation.leave_rate",
                "members who leave need somewhere to go: add exits: [SINK, ...]",
            )


@dataclass(frozen=True)
class Queue(Validated):
    """A line of people waiting to be served at ``head``, growing along ``direction``.

    A unit (person or group) at the head is served for an exponentially distributed time
    of mean ``service_time`` s, then walks to the sink ``exit``.
    """

    name: str
    head: tuple[float, float]
    direction: tuple[float, float]
    spacing: float
    service_time: float
    exit: str

    constraints: ClassVar = {
        "name": [STRING],
        "head": [_POINT],
        "direction": [_POINT],
        "exit": [STRING],
        **_limits("Queue", "spacing", "service_time"),
    }

    def check(self) -> None:
        super().check()
        if math.hypot(*self.direction) == 0:
            raise ConfigError("Queue.direction", "expected a non-zero direction")


@dataclass(frozen=True)
class RobotSpec(Validated):
    """A robot (sensor platform) driving along ``path`` at ``speed`` m/s (a kinematic body)."""

    path: tuple[tuple[float, float], ...]
    speed: float
    radius: float
    loop: bool

    constraints: ClassVar = {
        "path": [
            Satisfies(
                lambda v: isinstance(v, tuple) and len(v) >= 2 and all(map(_is_point, v)),
                "a path of at least 2 points (x, y)",
            )
        ],
        "loop": [Satisfies(lambda v: isinstance(v, bool), "true or false")],
        **_limits("RobotSpec", "speed", "radius"),
    }


@dataclass(frozen=True)
class NavSpec(Validated):
    """A navigation task (the ``nav:`` section): where the robot starts and where it must go.

    Attributes:
        start, goal: rectangles the robot's start and goal are drawn from, each episode.
        min_distance: start and goal at least this far apart (m).
        time_limit: episode length in seconds (the episode is truncated after it).
        robot_radius, v_max, w_max: robot defaults (m, m/s, rad/s) an environment may override.
        clearance: the robot starts at least this far (m, surface to surface) from everybody.
        robot_visible: whether people see and avoid the robot (false: it is invisible to
            them, as in CrowdNav's benchmark; an environment's ``robot_visible=False`` makes
            it invisible in any scene).
    """

    start: Rect
    goal: Rect
    min_distance: float = 0.0
    time_limit: float = 30.0
    robot_radius: float = 0.3
    v_max: float = 1.0
    w_max: float = 1.0
    clearance: float = 0.5
    robot_visible: bool = True

    constraints: ClassVar = {
        "start": [_instance(Rect, "a Rect")],
        "robot_visible": [Satisfies(lambda v: isinstance(v, bool), "true or false")],
        "goal": [_instance(Rect, "a Rect")],
        **_limits(
            "NavSpec",
            "min_distance",
            "time_limit",
            "robot_radius",
            "v_max",
            "w_max",
            "clearance",
        ),
    }

    def check(self) -> None:
        super().check()
        s, g = self.start, self.goal
        # the farthest pair of points of the two rectangles
        far = math.hypot(
            max(abs(g.x1 - s.x0), abs(s.x1 - g.x0)), max(abs(g.y1 - s.y0), abs(s.y1 - g.y0))
        )
        if self.min_distance > far:
            raise ConfigError(
                "NavSpec.min_distance",
                f"no start and goal in the regions are {self.min_distance:g} m apart (at most {far:.3g} m)",
            )


@dataclass(frozen=True)
class PeopleSpec(Validated):
    """Person attribute distributions (per person, drawn at spawn)."""

    speed: Distribution
    radius: Distribution
    height: Distribution
    mass: Distribution

    constraints: ClassVar = {
        k: [_instance(Distribution, "a Distribution")]
        for k in ("speed", "radius", "height", "mass")
    }


@dataclass(frozen=True)
class Scenario(Validated):
    """A validated scenario. Times in seconds, lengths in meters.

    Attributes:
        name, description: free text.
        duration: simulated seconds.
        seed: default seed.
        fps: output frames per second (0.4 s must be a whole number of frames).
        steps_per_frame: simulation steps per output frame (dt = 1 / (fps * steps_per_frame)).
        bounds: the walkable area; people outside it are removed.
        walls: polylines ``((x, y), ...)``.
        obstacles: closed polygons ``((x, y), ...)``.
        people, group_sizes: attribute and group-size distributions.
        waypoints, sinks, sources, formations, queues: by name / in file order.
        robot: the robot, or None.
        sensor: the parsed ``sensor:`` section (defaults: the JRDB panorama, clean
            noise); a camera without a pose in a scenario without a robot stands at the
            centre of ``bounds``, facing +x. Another noise preset (a command line's
            ``--noise``) is ``scenario.sensor.with_noise("harsh")``.
        path: the file it came from ("<string>" if parsed from text).
        group_spacing: scale of the distances within groups (> 0, default 1): walking
            groups' start spacing (0.75 m), member margin d0 and attraction reach, standing
            groups' circle radius. ``simcrowd.datasets.randomize`` varies it.
        nav: the navigation task (``nav:`` section) or None; see
            :class:`~simcrowd.nav.env.GroupNavEnv`.
    """

    name: str
    description: str
    duration: float
    seed: int
    fps: int
    steps_per_frame: int
    bounds: Rect
    walls: tuple[tuple[tuple[float, float], ...], ...]
    obstacles: tuple[tuple[tuple[float, float], ...], ...]
    people: PeopleSpec
    group_sizes: tuple[tuple[int, float], ...]
    waypoints: dict[str, Waypoint] = field(hash=False)
    sinks: dict[str, Sink] = field(hash=False)
    sources: tuple[Source, ...]
    formations: tuple[Formation, ...]
    queues: dict[str, Queue] = field(hash=False)
    robot: RobotSpec | None
    sensor: SensorConfig = field(hash=False)
    path: str
    group_spacing: float = 1.0
    nav: NavSpec | None = None

    # fps and steps_per_frame: a file also keeps fps in 1-120, 0.4 s a whole number of frames
    # and the step <= 0.05 s (the ETH/UCY export); a scenario built in Python (the navigation
    # environment's, at its own rate) needs only positive integers.
    constraints: ClassVar = {
        "name": [STRING],
        "description": [STRING],
        "path": [STRING],
        "fps": [Interval(int, 1, None)],
        "steps_per_frame": [Interval(int, 1, None)],
        "bounds": [_instance(Rect, "a Rect")],
        "people": [_instance(PeopleSpec, "a PeopleSpec")],
        "sensor": [_instance(SensorConfig, "a SensorConfig")],
        "robot": [_instance(RobotSpec, "a RobotSpec"), None],
        "nav": [_instance(NavSpec, "a NavSpec"), None],
        **_limits("Scenario", "duration", "seed", "group_spacing"),
    }

    def check(self) -> None:
        """The fields' ranges, then what the parts refer to and where they are.

        Raises:
            ScenarioError: ``FILE: KEY.PATH: message``, the key path as a scenario file
                spells it (``sources[0].initial``, ``queues[1].exit``).
        """
        try:
            check_params(self, type(self).constraints, "")
        except ConfigError as exc:
            raise ScenarioError(str(self.path), None, exc.key, exc.message) from None
        problem = _scenario_problem(self)
        if problem:
            raise ScenarioError(str(self.path), None, *problem)

    @property
    def dt(self) -> float:
        """Simulation step in seconds."""
        return 1.0 / (self.fps * self.steps_per_frame)

    def wall_segments(self) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        """Every wall and obstacle edge as a segment ``((x0, y0), (x1, y1))``."""
        segs = []
        for line in self.walls:
            segs += list(zip(line[:-1], line[1:]))
        for poly in self.obstacles:
            segs += list(zip(poly, poly[1:] + poly[:1]))
        return segs


def _unknown(name: str, known: dict, what: str) -> str:
    from groupdet.errors import did_you_mean

    return f"no {what} named '{name}'; {did_you_mean(name, known, 'defined:')}"


def _scenario_problem(sc: Scenario) -> tuple[str, str] | None:
    """The first ``(key path, message)`` of what ``sc``'s parts refer to or where they lie
    (in file order), or None."""
    shape = WorldShape(sc.bounds, sc.walls, sc.obstacles)
    for i, line in enumerate(sc.walls):
        for j, (x, y) in enumerate(line):
            if not sc.bounds.contains(x, y):
                return f"world.walls[{i}][{j}]", f"point ({x:g}, {y:g}) lies outside world.bounds"
    problem = sizes_problem(sc.group_sizes)
    if problem:
        return "group_sizes", problem
    for name, w in sc.waypoints.items():
        problem = shape.free_point(w.x, w.y, "waypoint")
        if problem:
            return f"waypoints.{name}.at", problem
    for name, sink in sc.sinks.items():
        if shape.rect_inside(sink.area, "sink area"):
            return f"sinks.{name}", "sink area lies outside world.bounds"
    for i, q in enumerate(sc.queues.values()):
        problem = shape.free_point(*q.head, "queue head")
        if problem:
            return f"queues[{i}].head", problem
        if q.exit not in sc.sinks:
            return f"queues[{i}].exit", _unknown(q.exit, sc.sinks, "sink")
    radius = sc.people.radius.mean
    for i, src in enumerate(sc.sources):
        path = f"sources[{i}]"
        problem = shape.free_area(src.area, "spawn area")
        if problem:
            return f"{path}.area", problem
        for j, name in enumerate(src.route):
            if j == len(src.route) - 1:
                if name not in sc.sinks and name not in sc.queues:
                    return (
                        f"{path}.route[{j}]",
                        "a route must end with a sink or a queue: "
                        + _unknown(name, {**sc.sinks, **sc.queues}, "sink or queue"),
                    )
            elif name not in sc.waypoints:
                return f"{path}.route[{j}]", _unknown(name, sc.waypoints, "waypoint")
        for j, e in enumerate(src.exits):
            if e not in sc.sinks:
                return f"{path}.exits[{j}]", _unknown(e, sc.sinks, "sink")
        problem = initial_problem(src, radius)
        if problem:
            return f"{path}.initial", problem
    for i, f in enumerate(sc.formations):
        problem = shape.inside(*f.center, "formation centre")
        if problem:  # the o-space may hold a table (an obstacle)
            return f"formations[{i}].center", problem
        for j, e in enumerate(f.exits):
            if e not in sc.sinks:
                return f"formations[{i}].exits[{j}]", _unknown(e, sc.sinks, "sink")
    if sc.robot is not None:
        for j, (x, y) in enumerate(sc.robot.path):
            problem = shape.free_point(x, y, "robot path point")
            if problem:
                return f"robot.path[{j}]", problem
    if sc.nav is not None:
        for key in ("start", "goal"):
            problem = shape.free_area(getattr(sc.nav, key), f"{key} region")
            if problem:
                return f"nav.{key}", problem
    problem = budget_problem(sc)
    if problem:
        return "duration", problem
    return None
