"""Scenario records: the frozen, validated description of a scene.

A scenario describes a map (bounds, walls, obstacles), where people come from and go to
(sources with rates and routes, waypoints, sinks, queues), the social groups (group-size
distribution, standing conversational groups with join/leave rates), person attributes,
an optional robot, the sensor (:class:`~simcrowd.sensors.config.SensorConfig`: camera,
visibility, detector and tracker noise), duration, frame rate and seed. The records are
built by :mod:`.parse` from a YAML file (``docs/scenarios.md`` is the annotated schema).

All lengths are meters, times seconds, rates per second.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..sensors.config import SensorConfig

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


@dataclass(frozen=True)
class Distribution:
    """A normal distribution clipped to ``[min, max]`` (``std`` 0 gives a constant)."""

    mean: float
    std: float
    min: float
    max: float


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle ``[x0, y0, x1, y1]`` in meters, ``x0 < x1``, ``y0 < y1``."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def center(self) -> tuple[float, float]:
        return ((self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2)

    @property
    def area(self) -> float:
        return (self.x1 - self.x0) * (self.y1 - self.y0)

    def contains(self, x: float, y: float) -> bool:
        return self.x0 <= x <= self.x1 and self.y0 <= y <= self.y1


@dataclass(frozen=True)
class Waypoint:
    """A point people walk through; reached within ``radius`` m."""

    name: str
    x: float
    y: float
    radius: float


@dataclass(frozen=True)
class Sink:
    """An area where people leave the scene."""

    name: str
    area: Rect


@dataclass(frozen=True)
class Source:
    """Where walking units (people alone or groups) enter.

    Attributes:
        name: source name.
        area: spawn rectangle.
        rate: units per second (Poisson arrivals); 0 for none after the start.
        initial: units placed at time 0.
        route: waypoint names, ending with a sink or a queue name.
        group_sizes: ``((size, weight), ...)``, weights summing to 1.
        start, stop: arrivals only within ``[start, stop)`` seconds.
    """

    name: str
    area: Rect
    rate: float
    initial: int
    route: tuple[str, ...]
    group_sizes: tuple[tuple[int, float], ...]
    start: float
    stop: float


@dataclass(frozen=True)
class Formation:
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


@dataclass(frozen=True)
class Queue:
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


@dataclass(frozen=True)
class RobotSpec:
    """A robot (sensor platform) driving along ``path`` at ``speed`` m/s (a kinematic body)."""

    path: tuple[tuple[float, float], ...]
    speed: float
    radius: float
    loop: bool


@dataclass(frozen=True)
class NavSpec:
    """A navigation task (the ``nav:`` section): where the robot starts and where it must go.

    Attributes:
        start, goal: rectangles the robot's start and goal are drawn from, each episode.
        min_distance: start and goal at least this far apart (m).
        time_limit: episode length in seconds (the episode is truncated after it).
        robot_radius, v_max, w_max: robot defaults (m, m/s, rad/s) an environment may override.
        clearance: the robot starts at least this far (m, surface to surface) from everybody.
    """

    start: Rect
    goal: Rect
    min_distance: float = 0.0
    time_limit: float = 30.0
    robot_radius: float = 0.3
    v_max: float = 1.0
    w_max: float = 1.0
    clearance: float = 0.5


@dataclass(frozen=True)
class PeopleSpec:
    """Person attribute distributions (per person, drawn at spawn)."""

    speed: Distribution
    radius: Distribution
    height: Distribution
    mass: Distribution


@dataclass(frozen=True)
class Scenario:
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
