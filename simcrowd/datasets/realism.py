"""Realism measurements of simulated crowds against published pedestrian facts.

- :func:`weidmann_speed`: Weidmann's (1993) fundamental diagram, speed vs density.
- :func:`corridor_speed`: mean speed at a given density in a long uniform corridor.
- :func:`member_distances`, :func:`abreast_fraction`: walking-group geometry (real scenes:
  median distance between group members 0.78-0.99 m; pairs walk abreast at low density,
  Moussaid et al. 2010).
- :func:`max_overlap`, :func:`wall_crossings`: physical consistency.

Used by ``benchmarks/realism.py`` (which prints the figures) and the tests.
"""

from __future__ import annotations

import math

import numpy as np

from ..crowd.simulation import Simulation
from ..crowd.state import FrameState
from ..scenario import Scenario, parse_scenario

__all__ = [
    "weidmann_speed",
    "corridor_scenario",
    "corridor_speed",
    "member_distances",
    "abreast_fraction",
    "max_overlap",
    "wall_crossings",
]


def weidmann_speed(
    density: float, v0: float = 1.34, gamma: float = 1.913, rho_max: float = 5.4
) -> float:
    """Weidmann's speed (m/s) at ``density`` persons/m^2: ``v0 (1 - exp(-gamma (1/rho - 1/rho_max)))``."""
    return v0 * (1.0 - math.exp(-gamma * (1.0 / density - 1.0 / rho_max)))


def corridor_scenario(length: float = 60.0, width: float = 3.0) -> Scenario:
    """A straight corridor (walls on both long sides) with a sink at its east end."""
    return parse_scenario(
        f"""
name: fd_corridor
duration: 60
group_sizes: {{1: 1}}
world:
  bounds: [0, 0, {length + 20}, {width}]
  walls:
    - [[0, 0], [{length + 20}, 0]]
    - [[0, {width}], [{length + 20}, {width}]]
sinks:
  east: [{length + 19}, 0.1, {length + 20}, {width - 0.1}]
""",
        "<fd corridor>",
    )


def corridor_speed(
    density: float,
    seed: int = 0,
    length: float = 60.0,
    width: float = 3.0,
    t0: float = 4.0,
    t1: float = 12.0,
) -> tuple[float, float]:
    """Mean speed (m/s) and measured density (persons/m^2) in a uniform corridor.

    People alone fill ``[0, length] x [0, width]`` at ``density`` (a jittered hexagonal
    lattice) and all walk east; speeds and density are measured in the middle third of the
    filled stretch between ``t0`` and ``t1`` s, before the ends' waves reach it.
    """
    sc = corridor_scenario(length, width)
    sim = Simulation(sc, seed)
    rng = np.random.default_rng(seed + 1)
    a = math.sqrt(2.0 / (math.sqrt(3.0) * density))  # hexagonal lattice spacing
    rows = max(1, int(round(width / (a * math.sqrt(3) / 2))))
    dy = width / rows
    dx = 1.0 / (density * dy)
    pts = []
    for r in range(rows):
        x = (r % 2) * dx / 2 + dx / 2
        while x < length:
            pts.append((x, dy * (r + 0.5)))
            x += dx
    pts = np.array(pts) + rng.uniform(-0.03, 0.03, (len(pts), 2))
    for p in pts:
        sim.add_unit(p[None], ("east",))
    lo, hi = length / 3, 2 * length / 3
    speeds, counts = [], []
    for f in sim.frames(t1):
        if f.time < t0:
            continue
        m = (f.position[:, 0] > lo) & (f.position[:, 0] < hi)
        speeds.append(f.velocity[m, 0].mean())
        counts.append(m.sum())
    return float(np.mean(speeds)), float(np.mean(counts) / ((hi - lo) * width))


def member_distances(frames: list[FrameState], min_speed: float = 0.5) -> np.ndarray:
    """Distances (m) between all pairs of members of the same group walking at ``min_speed`` m/s or more."""
    out = []
    for f in frames:
        moving = np.linalg.norm(f.velocity, axis=1) >= min_speed
        for g in np.unique(f.group[(f.group >= 0) & moving]):
            idx = np.flatnonzero((f.group == g) & moving)
            p = f.position[idx]
            d = np.linalg.norm(p[:, None] - p[None], axis=2)
            out.extend(d[np.triu_indices(len(idx), 1)])
    return np.asarray(out)


def abreast_fraction(
    frames: list[FrameState], min_speed: float = 0.5, angle_deg: float = 60.0
) -> tuple[float, int]:
    """Fraction of walking pairs (groups of exactly two) side by side, and the number of samples.

    Side by side: the line joining them makes at least ``angle_deg`` with their mean walking direction.
    """
    hits, total = 0, 0
    thresh = math.cos(math.radians(angle_deg))
    for f in frames:
        for g in np.unique(f.group[f.group >= 0]):
            idx = np.flatnonzero(f.group == g)
            if len(idx) != 2:
                continue
            v = f.velocity[idx].mean(axis=0)
            sp = np.linalg.norm(v)
            if np.linalg.norm(f.velocity[idx], axis=1).min() < min_speed or sp < min_speed:
                continue
            d = f.position[idx[1]] - f.position[idx[0]]
            c = abs(float(d @ v)) / (np.linalg.norm(d) * sp + 1e-9)
            hits += c <= thresh
            total += 1
    return (hits / total if total else float("nan")), total


def max_overlap(frame: FrameState) -> float:
    """The largest overlap (m) between two bodies in ``frame`` (0 when none touch)."""
    from scipy.spatial import cKDTree

    if frame.n < 2:
        return 0.0
    pairs = cKDTree(frame.position).query_pairs(
        2 * float(frame.radius.max()), output_type="ndarray"
    )
    if pairs.size == 0:
        return 0.0
    d = np.linalg.norm(frame.position[pairs[:, 0]] - frame.position[pairs[:, 1]], axis=1)
    return float(max(0.0, (frame.radius[pairs[:, 0]] + frame.radius[pairs[:, 1]] - d).max()))


def wall_crossings(frames: list[FrameState], scenario: Scenario) -> int:
    """How many times anybody's path between consecutive frames crosses a wall or obstacle edge."""
    from ..scenario.geometry import segments_intersect as _segments_intersect

    segs = scenario.wall_segments()
    count = 0
    for a, b in zip(frames[:-1], frames[1:]):
        pa = {int(p): a.position[k] for k, p in enumerate(a.ids)}
        for k, p in enumerate(b.ids):
            if int(p) in pa:
                p0, p1 = tuple(pa[int(p)]), tuple(b.position[k])
                count += sum(bool(_segments_intersect(p0, p1, s0, s1)) for s0, s1 in segs)
    return count
