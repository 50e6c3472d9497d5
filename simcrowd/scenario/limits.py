"""What a scenario may hold, written once: the parser (:mod:`.parse`), the records' own
checks (:mod:`.spec`) and domain randomisation (:mod:`simcrowd.datasets.randomize`) read
these tables.

- :data:`LIMITS`: the accepted range of every bounded field, ``"Record.field"`` ->
  :class:`~groupdet.params.Interval`;
- :func:`area_capacity`: how many people a random placement fits in a rectangle (a source's
  ``initial`` units must fit in its spawn area);
- :func:`run_bytes`: an upper bound of the bytes a run writes (people x frames), refused
  above :data:`MAX_RUN_BYTES`; :func:`check_free_space` compares it with a disk's free space.

All lengths are meters, times seconds, rates per second.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path
from typing import Any

from groupdet.params import Interval

Scenario = Any  # a simcrowd.scenario.spec.Scenario (this table sits below the records)
Rect = Any  # a simcrowd.scenario.spec.Rect

__all__ = [
    "LIMITS",
    "GROUP_SIZE",
    "MAX_DURATION",
    "PLACEMENT_DENSITY",
    "PLACEMENT_GAP",
    "BYTES_PER_PERSON_FRAME",
    "MAX_RUN_BYTES",
    "mean_unit_size",
    "area_capacity",
    "peak_people",
    "run_bytes",
    "check_free_space",
    "budget_problem",
    "output_budget",
    "initial_problem",
    "WALK_JOIN_REACH",
    "WALK_JOIN_MAX",
]

#: Longest scenario (and ``--duration``) in seconds: one day of simulated time.
MAX_DURATION = 86400.0

#: Accepted values, by ``"Record.field"``. A bound the parser and the records check alike.
LIMITS: dict[str, Interval] = {
    "Scenario.duration": Interval(float, 0.0, MAX_DURATION, closed="right"),
    "Scenario.seed": Interval(int, 0, None),
    "Scenario.fps": Interval(int, 1, 120),
    "Scenario.steps_per_frame": Interval(int, 1, 100),
    "Scenario.group_spacing": Interval(float, 0.5, 2.0),
    "Distribution.mean": Interval(float, 0.0, None, closed="neither"),
    "Distribution.std": Interval(float, 0.0, None),
    "Distribution.min": Interval(float, 0.0, None, closed="neither"),
    "Distribution.max": Interval(float, 0.0, None, closed="neither"),
    "Waypoint.radius": Interval(float, 0.0, None, closed="neither"),
    "Queue.spacing": Interval(float, 0.3, 3.0),
    "Queue.service_time": Interval(float, 0.0, None, closed="neither"),
    "Source.rate": Interval(float, 0.0, 50.0),
    "Source.initial": Interval(int, 0, None),
    "Source.start": Interval(float, 0.0, None),
    "Source.stop": Interval(float, 0.0, None),
    "Source.leave_rate": Interval(float, 0.0, 10.0),
    "Source.join_rate": Interval(float, 0.0, 10.0),
    "Source.spacing": Interval(float, 0.5, 2.0),
    "Formation.size": Interval(int, 1, 12),
    "Formation.radius": Interval(float, 0.2, 5.0),
    "Formation.join_rate": Interval(float, 0.0, 10.0),
    "Formation.leave_rate": Interval(float, 0.0, 10.0),
    "Formation.max_size": Interval(int, 1, 12),
    "Formation.idle": Interval(float, 0.0, 0.5),
    "RobotSpec.speed": Interval(float, 0.0, 5.0),
    "RobotSpec.radius": Interval(float, 0.05, 2.0, closed="right"),
    "NavSpec.min_distance": Interval(float, 0.0, None),
    "NavSpec.time_limit": Interval(float, 0.0, 3600.0, closed="right"),
    "NavSpec.robot_radius": Interval(float, 0.05, 2.0, closed="right"),
    "NavSpec.v_max": Interval(float, 0.0, 5.0, closed="right"),
    "NavSpec.w_max": Interval(float, 0.0, 10.0, closed="right"),
    "NavSpec.clearance": Interval(float, 0.0, 5.0),
}

#: Meters: a person walking alone this close to a walking group (its nearest member) may join
#: it (a source's ``join_rate``).
WALK_JOIN_REACH = 3.0
#: The largest walking group people join.
WALK_JOIN_MAX = 6

#: Sizes of a unit (people who enter together) in ``group_sizes``.
GROUP_SIZE = Interval(int, 1, 12)

#: Covered fraction of a spawn area that placement reaches: :class:`~simcrowd.crowd.behaviour.Behaviour`
#: tries each unit at 40 random spots, so it fills less than random sequential placement's
#: jamming density (0.547 in 2-D). Measured, people alone in a 60 m x 60 m area: 6,000 asked
#: (0.34 covered), all but 10 placed at once (those enter over the next steps); 9,639 asked
#: (0.547), 8,128 placed, 50 waiting, the rest lost (at most 50 units of a source wait).
#: 0.3 keeps every unit.
PLACEMENT_DENSITY = 0.3
#: Units of one source that wait for room in its spawn area (tried again every step); a
#: unit beyond them would be lost, so a source may ask for at most this many initial units
#: more than its area fits at once (:func:`initial_units_limit`).
MAX_WAITING_UNITS = 50
#: Half the free gap (m) placement keeps between two people (0.05 m surface to surface).
PLACEMENT_GAP = 0.025

#: Bytes a run writes per person and output frame: ``states.csv`` (about 66), the ETH/UCY
#: export and ``robot.csv``, rounded up.
BYTES_PER_PERSON_FRAME = 120
#: The most a run (or one generated sequence) may be estimated to write: 20 GB.
MAX_RUN_BYTES = 20 * 10**9


def mean_unit_size(group_sizes: tuple[tuple[int, float], ...]) -> float:
    """Expected people per unit of ``group_sizes`` ``((size, weight), ...)``."""
    total = sum(w for _, w in group_sizes)
    return sum(k * w for k, w in group_sizes) / total if total > 0 else 1.0


def area_capacity(area: Rect, mean_radius: float) -> int:
    """People a random placement fits in ``area`` (their centres inside it), for people of
    mean radius ``mean_radius`` m: ``PLACEMENT_DENSITY x area / (pi (r + PLACEMENT_GAP)^2)``.

    The corridor's 2.2 m x 3.2 m spawn area gives 10; placement there starts leaving people
    for later steps at about 17 and fits at most about 23 at once.
    """
    rho = mean_radius + PLACEMENT_GAP
    return int(PLACEMENT_DENSITY * area.area / (math.pi * rho * rho))


def initial_units_limit(area: Rect, mean_radius: float, unit_size: float) -> int:
    """The most initial units of mean size ``unit_size`` people a source with spawn area
    ``area`` can hold: those placed at once (:func:`area_capacity`) and
    :data:`MAX_WAITING_UNITS` more that enter as room frees; any more would be lost."""
    return int(area_capacity(area, mean_radius) // unit_size) + MAX_WAITING_UNITS


def peak_people(scenario: Scenario, duration: float | None = None) -> float:
    """An upper bound of the people in the scene at once over ``duration`` s (default: the
    scenario's): everybody placed at the start and every arrival (nobody leaving), at most
    what the world's bounds can hold."""
    duration = scenario.duration if duration is None else duration
    n = sum(f.max_size for f in scenario.formations)
    for src in scenario.sources:
        size = mean_unit_size(src.group_sizes)
        active = max(0.0, min(duration, src.stop) - src.start)
        n += (src.initial + src.rate * active) * size
    return min(n, float(area_capacity(scenario.bounds, scenario.people.radius.mean)))


def run_bytes(scenario: Scenario, duration: float | None = None) -> int:
    """An upper bound of the bytes a run of ``duration`` s (default: the scenario's) writes:
    :func:`peak_people` x frames x :data:`BYTES_PER_PERSON_FRAME`."""
    duration = scenario.duration if duration is None else duration
    frames = duration * scenario.fps + 1
    return int(math.ceil(peak_people(scenario, duration) * frames * BYTES_PER_PERSON_FRAME))


def _gb(n: float) -> str:
    return f"{n / 1e9:.3g} GB"


def budget_problem(scenario: Scenario, duration: float | None = None) -> str | None:
    """Why a run of ``scenario`` for ``duration`` s may not start, or None: its
    :func:`run_bytes` estimate above :data:`MAX_RUN_BYTES`."""
    need = run_bytes(scenario, duration)
    if need > MAX_RUN_BYTES:
        return (
            f"a run would write up to {_gb(need)} (people x frames), more than the "
            f"{_gb(MAX_RUN_BYTES)} a run may write: shorten duration or lower the sources' rates"
        )
    return None


def check_free_space(folder: str | Path, need: int, what: str = "--out") -> str | None:
    """Why ``need`` bytes do not fit on the disk of ``folder`` (its nearest existing parent),
    or None."""
    probe = Path(folder).resolve()
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    free = shutil.disk_usage(probe).free
    if need > free:
        return f"{what}: a run would write up to {_gb(need)}, {probe} has {_gb(free)} free"
    return None


def output_budget(
    scenario: Scenario, duration: float | None, folder: str | Path, flag: str = "--duration"
) -> str | None:
    """What stops a run of ``scenario`` for ``duration`` s (None: the scenario's) into
    ``folder`` before any work: a duration above :data:`MAX_DURATION`, an estimate above
    :data:`MAX_RUN_BYTES`, or more than the disk's free space; None when it may run."""
    if duration is not None and duration > MAX_DURATION:
        return f"{flag}: expected at most {MAX_DURATION:g} seconds (one day), got {duration:g}"
    if duration is not None:
        problem = budget_problem(scenario, duration)
        if problem:
            return f"{flag}: {problem}"
    return check_free_space(folder, run_bytes(scenario, duration))


def initial_problem(src: Any, mean_radius: float) -> str | None:
    """Why ``src.initial`` units (``src`` a :class:`~simcrowd.scenario.spec.Source`) do not
    fit in its spawn area (see :func:`area_capacity`), or None."""
    if src.initial == 0:
        return None
    size = mean_unit_size(src.group_sizes)
    limit = initial_units_limit(src.area, mean_radius, size)
    if src.initial <= limit:
        return None
    a = src.area
    fits = area_capacity(a, mean_radius)
    return (
        f"{src.initial} units (about {src.initial * size:.0f} people) do not fit in the spawn "
        f"area ({a.x1 - a.x0:g} m x {a.y1 - a.y0:g} m holds about {fits} people at once, "
        f"{int(fits // size)} units of this source's sizes, and {MAX_WAITING_UNITS} more units "
        f"wait to enter: at most {limit}): lower initial or enlarge area"
    )
