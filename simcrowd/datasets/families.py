"""Scenario families: procedurally randomised situations for training a group detector.

:func:`sample_family` draws one :class:`~simcrowd.scenario.Scenario` of a family from a
``numpy.random.Generator``: the geometry (where groups come from and go to, at what angles,
how far strangers pass from a group, where the camera stands), the group sizes, spacing,
speeds, densities and join / leave rates are all drawn per sample, over the ranges below.
The records are built in Python and check themselves as a parsed file's would
(:mod:`simcrowd.scenario.spec`); the same generator state gives the same scenario. Each
scenario is short (:data:`DURATION`, tens of simulated seconds) and holds a sensor: a
360-degree panorama (the JRDB camera) standing 3-7 m from where the situation plays out,
or (with probability :data:`ROBOT_SHARE`) mounted on a robot driving past it.

Families (:data:`FAMILY_NAMES`):

- ``crossing``: 2-3 walking groups of 2-6 cross at random angles (30-180 degrees apart),
  passing 0-3 m apart, among a few people walking alone;
- ``overtaking``: a slow group of 3-6 is overtaken by people alone and pairs walking the
  same way, 0.5-2 m to its side;
- ``side_by_side``: a one-way stream, 2-4 lanes 1.2-2 m apart, groups of 2-6 and people
  alone at similar speeds (speed std 0.04-0.12 m/s), so that strangers walk alongside groups;
- ``passers_by``: 1-2 standing groups of 2-6, strangers (alone, sometimes in pairs)
  passing 0.5-3 m from their nearest member;
- ``join_leave``: standing groups that people join and leave (join rates 0.05-0.3 /s,
  leave rates 0.02-0.08 /s per member) and walking groups of 2-5 whose members leave
  mid-walk (a source's ``leave_rate``, 0.03-0.12 /s per member) and whom people walking
  alone 1.2-2.5 m beside them join (``join_rate``, 0.1-0.5 /s per group); labels follow the
  ground truth at every frame (a leaver is alone from the step they leave, a joiner of a
  walking group in the group from the step they join, of a standing group from when they
  reach their spot);
- ``occluded``: a standing group of 3-6, 5-10 m from the camera, with 1-2 people standing
  and a stream of people walking between it and the camera (the visibility model lets
  people, not obstacles, hide people, ``docs/sensors.md``);
- ``dense`` and ``sparse``: flows at random angles through one area with standing groups:
  3-5 flows at 0.5-1.5 units /s each and 0-2 standing groups (dense), or 2-4 flows at
  0.02-0.08 units /s and 0-1 standing group (sparse).

Every sample also draws the crowd's desired ``people.speed`` (mean 0.85-1.4 m/s, std
0.15-0.3 m/s; groups walk slower as they grow: the UCY scenes' walkers move at 1.16-1.20
m/s in the zara scenes and 0.84 in students03, std 0.29-0.30, Weidmann's free speed is 1.34
+- 0.26), the scene's ``group_spacing`` (0.75-1.1) and, per source, a factor on it for its
walking groups (``Source.spacing``, 0.85-1.15), so walking groups keep 0.64-1.27 times the
default spacing (at 1 the shipped scenarios' members keep a median .903 m, at .7526 .753 m;
the UCY scenes' .78-.99, ``docs/training-data.md``); the circle of each standing group is
drawn per group (neighbours 0.6-1.2 m apart, personal distance). Walking speed varies per
group through its members' draws and its size. Seeds are drawn in ``[10**6, 2**31)``,
never the small seeds of the check suites; worlds are centred near (40, 40), not the check
suites' 24 m x 14 m room with its camera at (12, 1).

All lengths are meters, times seconds, rates per second, angles radians.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..crowd.state import RobotPose
from ..scenario import (
    Distribution,
    Formation,
    PeopleSpec,
    Rect,
    RobotSpec,
    Scenario,
    Sink,
    Source,
    Waypoint,
)
from ..scenario.sections import DIST_DEFAULTS
from ..sensors.config import PanoramaCamera, SensorConfig

__all__ = ["FAMILY_NAMES", "DURATION", "ROBOT_SHARE", "SEED_RANGE", "sample_family"]

#: Simulated seconds of a sampled scenario, drawn uniformly in this range.
DURATION = (20.0, 30.0)
#: Share of samples whose camera rides on a robot driving past (the others: a fixed panorama).
ROBOT_SHARE = 0.25
#: Seeds of sampled scenarios are drawn in this range.
SEED_RANGE = (10**6, 2**31 - 1)

_FPS, _STEPS = 15, 2  # JRDB's 15 fps, 1/30 s steps (the shipped scenarios')
_MARGIN = 2.0  # bounds around everything placed, meters


def _unit(angle: float) -> np.ndarray:
    return np.array([math.cos(angle), math.sin(angle)])


def _normal(d: np.ndarray) -> np.ndarray:
    return np.array([-d[1], d[0]])


class _Layout:
    """The parts of a scenario being drawn; :meth:`build` makes the validated record."""

    def __init__(self, rng: np.random.Generator, family: str):
        self.rng = rng
        self.family = family
        # the situation plays out around here (away from the origin, so all coordinates
        # are positive)
        self.focus = np.array([40.0, 40.0]) + rng.uniform(-3, 3, 2)
        self.spacing = float(math.exp(rng.uniform(math.log(0.75), math.log(1.1))))
        self.waypoints: dict[str, Waypoint] = {}
        self.sinks: dict[str, Sink] = {}
        self.sources: list[Source] = []
        self.formations: list[Formation] = []
        self.points: list[np.ndarray] = []
        self.notes: list[str] = []

    # ---------------------------------------------------------------- parts
    def rect(self, centre: np.ndarray, half: float) -> Rect:
        x, y = float(centre[0]), float(centre[1])
        r = Rect(round(x - half, 3), round(y - half, 3), round(x + half, 3), round(y + half, 3))
        self.points += [np.array([r.x0, r.y0]), np.array([r.x1, r.y1])]
        return r

    def sink(self, centre: np.ndarray, half: float = 1.0) -> str:
        name = f"sink{len(self.sinks)}"
        self.sinks[name] = Sink(name, self.rect(centre, half))
        return name

    def waypoint(self, at: np.ndarray, radius: float = 0.6) -> str:
        name = f"wp{len(self.waypoints)}"
        self.waypoints[name] = Waypoint(
            name, round(float(at[0]), 3), round(float(at[1]), 3), radius
        )
        self.points.append(np.asarray(at, float))
        return name

    def source(
        self,
        centre: np.ndarray,
        route: tuple[str, ...],
        sizes: tuple[tuple[int, float], ...],
        *,
        rate: float = 0.0,
        initial: int = 1,
        start: float = 0.0,
        half: float | None = None,
        leave_rate: float = 0.0,
        exits: tuple[str, ...] = (),
        join_rate: float = 0.0,
    ) -> str:
        biggest = max(k for k, _ in sizes)
        if half is None:
            half = 1.0 + 0.4 * min(biggest, 3) * self.spacing
        name = f"src{len(self.sources)}"
        # each source's groups keep their own spacing around the scene's
        factor = math.exp(self.rng.uniform(math.log(0.85), math.log(1.15)))
        extra = (
            {"leave_rate": round(float(leave_rate), 4), "exits": exits} if leave_rate > 0 else {}
        )
        if join_rate > 0:
            extra["join_rate"] = round(float(join_rate), 4)
        self.sources.append(
            Source(
                name,
                self.rect(centre, half),
                round(float(rate), 4),
                int(initial),
                route,
                sizes,
                round(float(start), 3),
                math.inf,
                spacing=round(float(factor), 4),
                **extra,
            )
        )
        return name

    def walk(
        self,
        direction: np.ndarray,
        through: np.ndarray,
        back: float,
        ahead: float,
        sizes: tuple[tuple[int, float], ...],
        **kw,
    ) -> str:
        """A source ``back`` m behind ``through`` along ``direction`` whose people walk through
        it (a waypoint) to a sink ``ahead`` m beyond it."""
        wp = self.waypoint(through, 0.6)
        sink = self.sink(through + direction * ahead)
        return self.source(through - direction * back, (wp, sink), sizes, **kw)

    def formation(
        self,
        centre: np.ndarray,
        size: int,
        *,
        radius: float | None = None,
        join_rate: float = 0.0,
        leave_rate: float = 0.0,
        max_size: int | None = None,
        exits: tuple[str, ...] = (),
        idle: float | None = None,
    ) -> Formation:
        if radius is None:  # neighbours 0.6-1.2 m apart (personal distance), drawn per group
            gap = float(self.rng.uniform(0.6, 1.2))
            radius = max(0.3, gap / (2 * math.sin(math.pi / size))) if size >= 2 else 0.3
            radius = min(radius, 5.0)
        idle = float(self.rng.uniform(0.0, 0.08)) if idle is None else idle
        f = Formation(
            f"group{len(self.formations)}",
            (round(float(centre[0]), 3), round(float(centre[1]), 3)),
            int(size),
            round(float(radius), 3),
            round(float(join_rate), 4),
            round(float(leave_rate), 4),
            int(max(size, max_size or size)),
            exits,
            round(idle, 4),
        )
        self.formations.append(f)
        self.points.append(np.asarray(centre, float) + radius + 1.0)
        self.points.append(np.asarray(centre, float) - radius - 1.0)
        return f

    # ---------------------------------------------------------------- the sensor
    def sensor(self, camera_at: np.ndarray | None = None) -> tuple[SensorConfig, RobotSpec | None]:
        """A fixed panorama 3-7 m from the focus, or one on a robot driving past it at
        0.3-1.0 m/s; a fixed one at ``camera_at`` when given."""
        rng = self.rng
        at = self.focus
        if camera_at is None and rng.random() < ROBOT_SHARE:
            side = _unit(rng.uniform(-math.pi, math.pi))
            along = _normal(side)
            mid = at + side * rng.uniform(3.0, 6.0)
            half = rng.uniform(5.0, 9.0)
            path = (mid - along * half, mid + along * half)
            self.points += list(path)
            robot = RobotSpec(
                tuple((round(float(p[0]), 3), round(float(p[1]), 3)) for p in path),
                round(float(rng.uniform(0.3, 1.0)), 3),
                0.35,
                False,
            )
            self.notes.append(f"camera on a robot at {robot.speed:g} m/s")
            return SensorConfig(camera=PanoramaCamera(mount="robot")), robot
        if camera_at is None:
            pos = at + _unit(rng.uniform(-math.pi, math.pi)) * rng.uniform(3.0, 7.0)
        else:
            pos = np.asarray(camera_at, float)
        dist = float(np.linalg.norm(pos - at))
        self.points.append(pos)
        yaw = float(rng.uniform(-math.pi, math.pi))
        pose = RobotPose(round(float(pos[0]), 3), round(float(pos[1]), 3), round(yaw, 4))
        self.notes.append(f"fixed panorama {dist:.1f} m away")
        return SensorConfig(camera=PanoramaCamera(mount="world", pose=pose)), None

    # ---------------------------------------------------------------- the record
    def build(
        self,
        people_speed: tuple[float, float] | None = None,
        camera_at: np.ndarray | None = None,
    ) -> Scenario:
        """The scenario; ``people_speed`` ``(mean, std)`` m/s (default drawn: mean 0.85-1.4,
        std 0.15-0.3); ``camera_at``: a fixed panorama there (default: :meth:`sensor`'s)."""
        rng = self.rng
        sensor, robot = self.sensor(camera_at)
        if people_speed is None:
            people_speed = (rng.uniform(0.85, 1.4), rng.uniform(0.15, 0.3))
        mean, std = (round(float(v), 3) for v in people_speed)
        speed = Distribution(mean, std, min(0.5, mean), max(2.2, mean))
        people = PeopleSpec(
            speed, DIST_DEFAULTS["radius"], DIST_DEFAULTS["height"], DIST_DEFAULTS["mass"]
        )
        pts = np.array(self.points)
        lo, hi = pts.min(axis=0) - _MARGIN, pts.max(axis=0) + _MARGIN
        bounds = Rect(*(round(float(v), 3) for v in (lo[0], lo[1], hi[0], hi[1])))
        duration = round(float(rng.uniform(*DURATION)), 2)
        seed = int(rng.integers(*SEED_RANGE))
        notes = "; ".join([f"group spacing {self.spacing:.2f}", *self.notes])
        return Scenario(
            name=f"family-{self.family}",
            description=f"sampled {self.family} scenario: {notes}",
            duration=duration,
            seed=seed,
            fps=_FPS,
            steps_per_frame=_STEPS,
            bounds=bounds,
            walls=(),
            obstacles=(),
            people=people,
            group_sizes=((1, 1.0),),
            waypoints=self.waypoints,
            sinks=self.sinks,
            sources=tuple(self.sources),
            formations=tuple(self.formations),
            queues={},
            robot=robot,
            sensor=sensor,
            path=f"<family {self.family}>",
            group_spacing=round(self.spacing, 4),
        )


def _standing_radius(f: Formation, spacing: float) -> float:
    """The circle (m) ``f``'s members stand on at the start in a scenario of ``spacing``:
    :func:`simcrowd.crowd.groups.formation_radius`, which this stage may not import."""
    k = f.size
    r = 0.45 if k < 3 else max(0.45, 0.75 / (2 * math.sin(math.pi / k)))
    return max(r * spacing, f.radius if f.radius is not None else 0.0)


def _group_size(rng: np.random.Generator, lo: int = 2, hi: int = 6) -> int:
    """A group size in ``[lo, hi]``, smaller sizes likelier (weights 1 / (k - 1))."""
    ks = np.arange(lo, hi + 1)
    w = 1.0 / (ks - 1)
    return int(rng.choice(ks, p=w / w.sum()))


def _mixed_sizes(rng: np.random.Generator, alone: tuple[float, float] = (0.35, 0.7)):
    """``((size, weight), ...)`` with a drawn share of people alone and groups of 2-6."""
    a = float(rng.uniform(*alone))
    decay = float(rng.uniform(0.25, 0.55))  # weight ratio from one size to the next
    g = np.array([decay**k for k in range(5)])
    g = (1 - a) * g / g.sum()
    weights = [a, *g.tolist()]
    weights[-1] = 1.0 - sum(weights[:-1])  # exactly 1
    return tuple((k + 1, float(w)) for k, w in enumerate(weights))


def _strangers(L: _Layout, n: int, rate: tuple[float, float], reach: float = 4.0) -> None:
    """``n`` flows of people alone (some pairs) crossing the focus area at random angles."""
    rng = L.rng
    for _ in range(n):
        d = _unit(rng.uniform(-math.pi, math.pi))
        through = L.focus + rng.uniform(-reach, reach, 2)
        pairs = float(rng.uniform(0.0, 0.2))
        L.walk(
            d,
            through,
            rng.uniform(6, 10),
            rng.uniform(6, 10),
            ((1, 1.0 - pairs), (2, pairs)),
            rate=rng.uniform(*rate),
            initial=int(rng.integers(0, 2)),
        )


# ---------------------------------------------------------------------------- families


def _crossing(rng: np.random.Generator) -> Scenario:
    L = _Layout(rng, "crossing")
    n = int(rng.integers(2, 4))
    base = rng.uniform(-math.pi, math.pi)
    back0 = rng.uniform(5.0, 9.0)
    angles = [base]
    for _ in range(n - 1):
        angles.append(angles[0] + rng.choice([-1, 1]) * rng.uniform(math.radians(30), math.pi))
    for a in angles:
        d = _unit(a)
        through = L.focus + _normal(d) * rng.uniform(-1.5, 1.5)
        k = _group_size(rng)
        L.walk(d, through, back0 + rng.uniform(-1.5, 1.5), rng.uniform(7, 11), ((k, 1.0),))
    L.notes.append(f"groups at {', '.join(f'{math.degrees(a - base):.0f}' for a in angles)} deg")
    _strangers(L, int(rng.integers(1, 3)), (0.05, 0.3))
    return L.build()


def _overtaking(rng: np.random.Generator) -> Scenario:
    L = _Layout(rng, "overtaking")
    d = _unit(rng.uniform(-math.pi, math.pi))
    side = _normal(d)
    ahead = rng.uniform(9.0, 13.0)
    k = _group_size(rng, 3, 6)
    # the slow group starts just behind the focus; the others start farther back, to its side
    L.walk(d, L.focus, rng.uniform(1.0, 3.0), ahead, ((k, 1.0),))
    for _ in range(int(rng.integers(1, 3))):
        lateral = rng.choice([-1, 1]) * rng.uniform(0.5, 2.0)
        pairs = float(rng.uniform(0.0, 0.35))
        L.walk(
            d,
            L.focus + side * lateral,
            rng.uniform(6.0, 9.0),
            ahead,
            ((1, 1.0 - pairs), (2, pairs)),
            rate=rng.uniform(0.2, 0.6),
            initial=1,
            half=1.0,
        )
    L.notes.append(f"a group of {k} overtaken")
    # the fast walk at Weidmann's speeds; groups walk slower as they grow
    return L.build(people_speed=(rng.uniform(1.2, 1.5), rng.uniform(0.15, 0.3)))


def _side_by_side(rng: np.random.Generator) -> Scenario:
    L = _Layout(rng, "side_by_side")
    d = _unit(rng.uniform(-math.pi, math.pi))
    side = _normal(d)
    lanes = int(rng.integers(2, 5))
    gap = rng.uniform(1.2, 2.0)
    back, ahead = rng.uniform(7.0, 10.0), rng.uniform(8.0, 12.0)
    for i in range(lanes):
        offset = (i - (lanes - 1) / 2) * gap
        L.walk(
            d,
            L.focus + side * offset,
            back + rng.uniform(-1.0, 1.0),
            ahead,
            _mixed_sizes(rng, (0.3, 0.7)),
            rate=rng.uniform(0.15, 0.5),
            initial=int(rng.integers(1, 3)),
            half=0.5 * gap + 0.4,
        )
    L.notes.append(f"{lanes} lanes {gap:.1f} m apart")
    # similar speeds, so that strangers keep alongside
    return L.build(people_speed=(rng.uniform(1.0, 1.4), rng.uniform(0.04, 0.12)))


def _passers_by(rng: np.random.Generator) -> Scenario:
    L = _Layout(rng, "passers_by")
    n = int(rng.integers(1, 3))
    centres = [L.focus]
    if n == 2:
        centres.append(L.focus + _unit(rng.uniform(-math.pi, math.pi)) * rng.uniform(4.0, 7.0))
    passes = []
    for c in centres:
        f = L.formation(c, _group_size(rng))
        for _ in range(int(rng.integers(1, 3))):
            out = _unit(rng.uniform(-math.pi, math.pi))
            gap = float(rng.uniform(0.5, 3.0))  # from the nearest member's centre
            tangent = _normal(out) * rng.choice([-1, 1])
            tangent = tangent * math.cos(rng.uniform(-0.3, 0.3)) + out * rng.uniform(-0.2, 0.2)
            tangent /= np.linalg.norm(tangent)
            pairs = float(rng.uniform(0.0, 0.25))
            L.walk(
                tangent,
                c + out * (_standing_radius(f, L.spacing) + gap),
                rng.uniform(6.0, 9.0),
                rng.uniform(6.0, 9.0),
                ((1, 1.0 - pairs), (2, pairs)),
                rate=rng.uniform(0.15, 0.45),
                initial=int(rng.integers(0, 2)),
                half=0.7,
            )
            passes.append(gap)
    L.notes.append(f"passing {', '.join(f'{g:.1f}' for g in passes)} m from the members")
    return L.build()


def _join_leave(rng: np.random.Generator) -> Scenario:
    L = _Layout(rng, "join_leave")
    exits = tuple(
        L.sink(L.focus + _unit(a) * rng.uniform(9.0, 12.0))
        for a in rng.uniform(-math.pi, math.pi, 2)
    )
    n = int(rng.integers(1, 3))
    for i in range(n):
        c = L.focus + (
            _unit(rng.uniform(-math.pi, math.pi)) * rng.uniform(3.0, 5.0) if i else np.zeros(2)
        )
        size = int(rng.integers(2, 6))
        L.formation(
            c,
            size,
            join_rate=rng.uniform(0.05, 0.3),
            leave_rate=rng.uniform(0.02, 0.08),
            max_size=min(6, size + int(rng.integers(1, 3))),
            exits=exits,
        )
    # people alone walking by (who may join the standing groups), and walking groups whose
    # members may leave and whom people walking alone beside them may join
    _strangers(L, int(rng.integers(1, 3)), (0.15, 0.4), reach=3.0)
    for _ in range(int(rng.integers(1, 3))):
        d = _unit(rng.uniform(-math.pi, math.pi))
        k = _group_size(rng, 2, 5)
        line = L.focus + _normal(d) * rng.uniform(-3.0, 3.0)
        back, ahead = rng.uniform(5.0, 8.0), rng.uniform(8.0, 11.0)
        L.walk(
            d,
            line,
            back,
            ahead,
            ((k, 1.0),),
            rate=rng.uniform(0.0, 0.1),
            leave_rate=rng.uniform(0.03, 0.12),
            exits=exits,
            join_rate=rng.uniform(0.1, 0.5),
        )
        L.walk(
            d,
            line + _normal(d) * rng.choice([-1, 1]) * rng.uniform(1.2, 2.5),
            back + rng.uniform(0.0, 3.0),
            ahead,
            ((1, 1.0),),
            rate=rng.uniform(0.1, 0.3),
            initial=int(rng.integers(0, 2)),
            half=0.8,
        )
    return L.build()


def _occluded(rng: np.random.Generator) -> Scenario:
    L = _Layout(rng, "occluded")
    size = _group_size(rng, 3, 6)
    f = L.formation(L.focus, size)
    toward = _unit(rng.uniform(-math.pi, math.pi))  # from the group to the camera
    dist = float(rng.uniform(5.0, 10.0))
    camera = L.focus + toward * dist
    across = _normal(toward)
    # 1-2 people standing alone in front of it, each hiding about one member
    for _ in range(int(rng.integers(1, 3))):
        at = L.focus + toward * dist * rng.uniform(0.4, 0.8)
        at = at + across * rng.uniform(-1.2, 1.2) * _standing_radius(f, L.spacing)
        L.formation(at, 1, radius=0.3, idle=0.0)
    # a stream walking across the line of sight, between the group and the camera
    through = L.focus + toward * dist * rng.uniform(0.25, 0.6)
    L.walk(
        across * rng.choice([-1, 1]),
        through,
        rng.uniform(6.0, 9.0),
        rng.uniform(6.0, 9.0),
        _mixed_sizes(rng),
        rate=rng.uniform(0.2, 0.6),
        initial=1,
    )
    L.notes.append(f"a group of {size} behind people")
    # the camera stands where the group is hidden from (a fixed panorama)
    return L.build(camera_at=camera)


def _crowd(rng: np.random.Generator, dense: bool) -> Scenario:
    L = _Layout(rng, "dense" if dense else "sparse")
    flows = int(rng.integers(3, 6) if dense else rng.integers(2, 5))
    rate = (0.5, 1.5) if dense else (0.02, 0.08)
    reach = 5.0 if dense else 8.0
    for _ in range(flows):
        d = _unit(rng.uniform(-math.pi, math.pi))
        L.walk(
            d,
            L.focus + rng.uniform(-reach / 2, reach / 2, 2),
            rng.uniform(8.0, 12.0),
            rng.uniform(8.0, 12.0),
            _mixed_sizes(rng),
            rate=rng.uniform(*rate),
            initial=int(rng.integers(3, 7) if dense else rng.integers(1, 3)),
            half=2.0,
        )
    for _ in range(int(rng.integers(0, 3) if dense else rng.integers(0, 2))):
        L.formation(L.focus + rng.uniform(-reach, reach, 2), _group_size(rng))
    L.notes.append(f"{flows} flows")
    return L.build()


_FAMILIES: dict[str, Callable[[np.random.Generator], Scenario]] = {
    "crossing": _crossing,
    "overtaking": _overtaking,
    "side_by_side": _side_by_side,
    "passers_by": _passers_by,
    "join_leave": _join_leave,
    "occluded": _occluded,
    "dense": lambda rng: _crowd(rng, True),
    "sparse": lambda rng: _crowd(rng, False),
}

#: The families :func:`sample_family` knows, in a fixed order.
FAMILY_NAMES: tuple[str, ...] = tuple(_FAMILIES)


def sample_family(name: str, rng: np.random.Generator) -> Scenario:
    """One scenario of family ``name``, drawn from ``rng``.

    Args:
        name: one of :data:`FAMILY_NAMES`.
        rng: the generator every value is drawn from (advanced by the call); the same state
            gives the same scenario.

    Returns:
        A validated :class:`~simcrowd.scenario.Scenario` (``name`` ``family-NAME``, ``path``
        ``<family NAME>``, ``seed`` drawn in :data:`SEED_RANGE`, duration in
        :data:`DURATION`, a panorama camera: fixed with ``mount: world``, or on the robot).

    Raises:
        ValueError: ``name`` is not a family (the message lists them).
    """
    fn = _FAMILIES.get(name)
    if fn is None:
        from groupdet.errors import did_you_mean

        raise ValueError(f"unknown scenario family {name!r}; {did_you_mean(name, _FAMILIES)}")
    return fn(rng)
