"""Fit the simulator's group spacing to real tracks.

A detector trained on simulated crowds learns how far apart the members of a group keep.
The scenarios' ``group_spacing`` (:class:`~simcrowd.scenario.Scenario`) was set from the
literature (walking members 0.78-0.99 m apart, :mod:`simcrowd.datasets.realism`); a real scene's
groups may keep closer or wider. This module measures the same statistic on real and on
simulated windows and finds the factor on every scenario's ``group_spacing`` that makes
them agree.

The statistic, :func:`member_distances`: for each window and each pair of people with the
same ground-truth group label who are present together in at least one frame, the mean
centre distance over the frames both are present (window units: meters in world mode).
Windows are the ETH/UCY protocol's (:func:`simcrowd.datasets.io.world_samples` for a simulated run,
``groupdet.datasets`` for real data), so both sides are cut and boxed the same way.

:func:`fit_group_spacing` iterates ``scale <- scale x target / median(scale)``: the distance
between members is proportional to the spacing until bodies touch, so this converges in a
few steps where it can; the scale measured closest to the target is returned.

Command line: ``simcrowd calibrate SCENARIO... --real SPEC [--real SPEC ...] --seeds S``;
its scale goes to ``simcrowd run --group-spacing-scale`` and ``simcrowd generate
--group-spacing-scale``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..errors import SimcrowdError
from ..scenario import Scenario
from .randomize import SPACING_LIMITS, scaled_spacing

__all__ = [
    "member_distances",
    "scale_group_spacing",
    "simulated_member_distances",
    "SpacingFit",
    "fit_group_spacing",
]


def member_distances(windows: Iterable) -> np.ndarray:
    """Mean centre distance of every same-group pair, per window.

    Args:
        windows: ``groupdet.tracks.TrackWindow`` objects with ``groups`` (labels ``-1``,
            unknown, are never paired).

    Returns:
        ``float64[m]``, window units (meters for world windows): one entry per window and
        pair of people with the same label who share at least one frame; the mean, over
        the frames both are present, of the distance between their box centres.
    """
    out: list[np.ndarray] = []
    for w in windows:
        g = w.groups
        if g is None or w.n < 2:
            continue
        same = (g[:, None] == g[None, :]) & (g[:, None] >= 0)
        iu = np.triu_indices(w.n, 1)
        pick = same[iu]
        if not pick.any():
            continue
        i, j = iu[0][pick], iu[1][pick]
        b = w.boxes.astype(np.float64)
        c = np.stack(
            [(b[..., 0] + b[..., 2]) / 2, (b[..., 1] + b[..., 3]) / 2], axis=-1
        )  # [n, T, 2]
        both = w.present[i] & w.present[j]  # [m, T]
        d = np.linalg.norm(c[i] - c[j], axis=-1)  # [m, T], NaN where either is absent
        co = both.sum(axis=1)
        keep = co > 0
        mean = np.where(both, np.nan_to_num(d), 0.0).sum(axis=1)[keep] / co[keep]
        out.append(mean)
    return np.concatenate(out) if out else np.zeros(0)


def scale_group_spacing(scenario: Scenario, scale: float) -> Scenario:
    """``scenario`` with ``group_spacing`` multiplied by ``scale``.

    Raises:
        SimcrowdError: ``scale`` is not positive, or the product leaves the range a scenario
            file accepts (:data:`simcrowd.datasets.randomize.SPACING_LIMITS`), naming the scenario.
    """
    if not (isinstance(scale, (int, float)) and np.isfinite(scale) and scale > 0):
        raise SimcrowdError(f"group spacing scale: expected a positive number, got {scale!r}")
    try:
        spacing = scaled_spacing(scenario, float(scale))
    except ValueError as exc:
        raise SimcrowdError(f"{scenario.path}: {exc}, the range a scenario accepts") from None
    return replace(scenario, group_spacing=spacing) if scale != 1.0 else scenario


def simulated_member_distances(
    scenarios: Sequence[Scenario],
    seeds: Sequence[int],
    scale: float = 1.0,
    duration: float | None = None,
) -> np.ndarray:
    """:func:`member_distances` of the ETH/UCY world windows of every scenario x seed run at
    ``scale`` (``float64[m]`` meters; nothing is written)."""
    from ..crowd.simulation import Simulation
    from .io import world_samples

    out = []
    for sc in scenarios:
        scaled = scale_group_spacing(sc, scale)
        for seed in seeds:
            states = list(Simulation(scaled, seed).frames(duration))
            samples = world_samples(states, scaled.fps, f"{sc.name}_{seed}")
            out.append(member_distances(s.window for s in samples))
    return np.concatenate(out) if out else np.zeros(0)


@dataclass(frozen=True)
class SpacingFit:
    """The result of :func:`fit_group_spacing`.

    Attributes:
        target: median member distance of the real windows, m.
        scale: the fitted factor on every scenario's ``group_spacing``.
        median: the simulated median at ``scale``, m.
        history: ``(scale, simulated median m, pairs)`` of every step, in order.
    """

    target: float
    scale: float
    median: float
    history: tuple[tuple[float, float, int], ...]

    def to_dict(self) -> dict:
        return {
            "target_m": self.target,
            "scale": self.scale,
            "median_m": self.median,
            "history": [{"scale": s, "median_m": m, "pairs": n} for s, m, n in self.history],
        }


def fit_group_spacing(
    target: float,
    scenarios: Sequence[Scenario],
    seeds: Sequence[int],
    *,
    steps: int = 4,
    tolerance: float = 0.01,
    duration: float | None = None,
    on_step: Callable[[float, float, int], None] | None = None,
) -> SpacingFit:
    """The factor on ``group_spacing`` that makes the simulated median member distance ``target``.

    Args:
        target: the real windows' median member distance, m (``median(member_distances(real))``).
        scenarios: the scenarios to fit (one common factor).
        seeds: the world seeds simulated at each step.
        steps: at most this many simulated steps (the first at scale 1).
        tolerance: stop when the simulated median is within this many meters of ``target``.
        duration: seconds simulated per run (default: each scenario's).
        on_step: called with ``(scale, median m, pairs)`` after each step (progress).

    Returns:
        :class:`SpacingFit`; its ``scale`` is the step whose median was closest to ``target``.

    Raises:
        SimcrowdError: ``target`` is not a positive distance, no simulated group pair was
            seen, or a step would leave the accepted spacing range.
    """
    if not (np.isfinite(target) and target > 0):
        raise SimcrowdError(f"target member distance: expected meters > 0, got {target!r}")
    if steps < 1:
        raise SimcrowdError(f"steps: expected at least 1, got {steps}")
    lo, hi = SPACING_LIMITS
    base = [sc.group_spacing for sc in scenarios]
    # Scales (4 decimals, as printed and passed on) at which every scenario's spacing is accepted.
    lowest = math.ceil(max(lo / b for b in base) * 1e4) / 1e4
    highest = math.floor(min(hi / b for b in base) * 1e4) / 1e4
    scale, history = 1.0, []
    for _ in range(steps):
        d = simulated_member_distances(scenarios, seeds, scale, duration)
        if d.size == 0:
            raise SimcrowdError(
                "no group pair in the simulated windows: the scenarios spawn no groups"
            )
        median = float(np.median(d))
        history.append((scale, median, int(d.size)))
        if on_step is not None:
            on_step(scale, median, int(d.size))
        if abs(median - target) <= tolerance:
            break
        new = min(max(round(scale * target / median, 4), lowest), highest)
        if new == scale:
            break
        scale = new
    best = min(history, key=lambda h: abs(h[1] - target))
    return SpacingFit(target=float(target), scale=best[0], median=best[1], history=tuple(history))
