"""Realism measurements of simulated crowds against published pedestrian facts.

- :func:`weidmann_speed`: Weidmann's (1993) fundamental diagram, speed vs density.
- :func:`corridor_speed`: mean speed at a given density in a long uniform corridor.
- :func:`member_distances`, :func:`abreast_fraction`: walking-group geometry (real scenes:
  median distance between group members 0.78-0.99 m; pairs walk abreast at low density,
  Moussaid et al. 2010).
- :func:`max_overlap`, :func:`wall_crossings`: physical consistency.
- :func:`hard_pairs`: how often a protocol window's key frame holds the hard cases of a
  group detector (strangers close and walking the same way, group members far apart).

Used by ``benchmarks/realism.py`` (which prints the figures) and the tests.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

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
    "HardPairs",
    "hard_pairs",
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


@dataclass(frozen=True)
class HardPairs:
    """Pair counts at the key frames of protocol windows (:func:`hard_pairs`).

    Attributes:
        key_frames: windows counted.
        people: people at those key frames (summed over windows).
        out_pairs: pairs with different ground-truth labels (both labelled).
        out_close: of those, closer than ``near`` m.
        out_hard: of those, both moving and moving the same way.
        in_pairs: pairs with the same label.
        in_far: of those, farther than ``near`` m apart.
    """

    key_frames: int
    people: int
    out_pairs: int
    out_close: int
    out_hard: int
    in_pairs: int
    in_far: int

    @property
    def out_hard_share(self) -> float:
        """Share of out-of-group pairs that are close and move the same way."""
        return self.out_hard / self.out_pairs if self.out_pairs else float("nan")

    @property
    def out_hard_of_close(self) -> float:
        """Share of close out-of-group pairs that move the same way."""
        return self.out_hard / self.out_close if self.out_close else float("nan")

    @property
    def out_hard_per_person(self) -> float:
        """Close same-way out-of-group pairs per person at a key frame."""
        return self.out_hard / self.people if self.people else float("nan")

    @property
    def in_far_share(self) -> float:
        """Share of in-group pairs farther than ``near`` m apart."""
        return self.in_far / self.in_pairs if self.in_pairs else float("nan")

    def __add__(self, other: HardPairs) -> HardPairs:
        return HardPairs(*(a + b for a, b in zip(_counts(self), _counts(other))))


def _counts(h: HardPairs) -> tuple[int, ...]:
    return (h.key_frames, h.people, h.out_pairs, h.out_close, h.out_hard, h.in_pairs, h.in_far)


def hard_pairs(
    windows: Iterable,
    near: float = 1.5,
    max_angle_deg: float = 45.0,
    min_speed: float = 0.3,
    history: float = 0.8,
) -> HardPairs:
    """Count the hard pairs at the key frame (the last column) of world windows.

    A pair is both people present at the key frame with labels >= 0 (``-1``, unknown, is
    never paired); its distance is that of their box centres at the key frame. A person's
    velocity is their centre's displacement from the earliest frame they are present at
    within ``history`` s before the key frame, over that time; a person present at no such
    frame has no velocity. **Moving**: speed >= ``min_speed`` m/s. **The same way**: both
    moving and the angle between their velocities below ``max_angle_deg``.

    Args:
        windows: ``groupdet.tracks.TrackWindow`` objects in meters with ``groups`` and
            ``fps`` (the ETH/UCY protocol's: frames of 25 fps video, a step 0.4 s).
        near: meters.

    Returns:
        :class:`HardPairs` (out-of-group close same-way pairs, in-group far pairs, and
        their totals).
    """
    cos_max = math.cos(math.radians(max_angle_deg))
    total = HardPairs(0, 0, 0, 0, 0, 0, 0)
    for w in windows:
        g = w.groups
        if g is None or w.n == 0:
            continue
        b = w.boxes.astype(np.float64)
        c = np.stack([(b[..., 0] + b[..., 2]) / 2, (b[..., 1] + b[..., 3]) / 2], axis=-1)
        t = (w.frames - w.frames[-1]) / float(w.fps)  # seconds, <= 0
        cols = np.flatnonzero(t >= -history - 1e-9)[:-1]  # the earlier frames within history
        vel = np.full((w.n, 2), np.nan)
        for i in range(w.n):
            have = cols[w.present[i, cols]]
            if have.size:
                j = have[0]
                vel[i] = (c[i, -1] - c[i, j]) / (-t[j])
        speed = np.linalg.norm(vel, axis=1)
        moving = speed >= min_speed  # False where NaN
        labelled = g >= 0
        iu, ju = np.triu_indices(w.n, 1)
        keep = labelled[iu] & labelled[ju]
        iu, ju = iu[keep], ju[keep]
        d = np.linalg.norm(c[iu, -1] - c[ju, -1], axis=1)
        same = g[iu] == g[ju]
        both = moving[iu] & moving[ju]
        cos = np.einsum("ij,ij->i", np.nan_to_num(vel[iu]), np.nan_to_num(vel[ju])) / np.maximum(
            np.nan_to_num(speed[iu]) * np.nan_to_num(speed[ju]), 1e-12
        )
        hard = ~same & (d < near) & both & (cos > cos_max)
        total = total + HardPairs(
            1,
            int(w.n),
            int((~same).sum()),
            int((~same & (d < near)).sum()),
            int(hard.sum()),
            int(same.sum()),
            int((same & (d > near)).sum()),
        )
    return total
