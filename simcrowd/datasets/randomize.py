"""Domain randomisation: per-sequence variations of a scenario for training data.

A detector trained on one scenario's crowd learns its spacing, speeds and density.
:func:`randomize_scenario` draws, from a random generator and a ``strength`` in [0, 1], a
variation of a validated :class:`~simcrowd.scenario.Scenario` (a ``dataclasses.replace`` of
its frozen records, which check themselves against the ranges a scenario file accepts,
:data:`simcrowd.scenario.limits.LIMITS`) in:

========================  ==============================================  ====================
what                      how (``u ~ U(-1, 1)``, s = strength)            range at s = 1
========================  ==============================================  ====================
group spacing             ``group_spacing`` times ``1.3 ** (s u)``        x 0.77 - 1.30
                          (clipped to [0.5, 2]): walking groups' start
                          spacing, member margin and attraction reach,
                          standing groups' circle radius
walking speed             ``people.speed`` mean, min, max times           x 0.89 - 1.12
                          ``1.12 ** (s u)``; std times ``1.5 ** (s u)``   std x 0.67 - 1.5
crowd density             every source's ``rate`` (capped at 50 /s) and   x 0.5 - 2
                          ``initial`` (rounded, at most the units its
                          spawn area fits) times ``2 ** (s u)``
group sizes               weights of sizes >= 2 times ``1.6 ** (s u)``    groups x 0.63 - 1.6,
                          (share of people in groups); weight of size     large groups
                          k >= 3 also times ``g ** (k - 2)``,             x 0.63 - 1.6 per
                          ``g = 1.6 ** (s u)``; renormalised (every       member beyond 2
                          source and the scenario default)
standing vs walking       each formation dropped with probability p,      p in [0, 0.5]
                          ``p = 0.5 s v``, ``v ~ U(0, 1)``; formation     size x 0.67 - 1.5
                          ``size`` times ``1.5 ** (s u)`` (rounded,
                          within [1, max_size])
join / leave rates        formations' ``join_rate``, ``leave_rate``       x 0.5 - 2 each
                          times ``2 ** (s u)`` each (capped at 10 /s)
noise preset              with probability ``2 s / 3`` the sensor's       s = 1: uniform over
                          preset is replaced by one of the other two      clean, jrdb-like,
                          (``clean``, ``jrdb-like``, ``harsh``; its       harsh
                          single-parameter overrides still apply)
========================  ==============================================  ====================

Strength 0 returns a scenario equal to the input (every factor is exactly 1, nothing is
dropped). The generator is consumed in a fixed order that depends only on the scenario's
number of formations, so the same scenario, generator state and strength give the same
variation bit for bit. ``simcrowd generate --randomize [STRENGTH]`` draws each sequence's
variation from :func:`randomize_rng` of its seed and scenario name (a stream of its own,
independent of the world's and the sensor's) and records :meth:`Variation.to_dict` in the manifest.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import asdict, dataclass, replace

import numpy as np

from groupdet.errors import ConfigError

from ..errors import ScenarioError
from ..scenario import Distribution, Scenario
from ..scenario.limits import LIMITS, initial_units_limit, mean_unit_size
from ..sensors.config import PRESETS

__all__ = [
    "RANGES",
    "scaled_spacing",
    "Variation",
    "randomize_rng",
    "draw_variation",
    "apply_variation",
    "randomize_scenario",
    "check_scenario",
]

#: The largest factor of each log-uniform draw at strength 1 (the factor lies in
#: ``[1 / F ** s, F ** s]``); see the module table.
RANGES: dict[str, float] = {
    "group_spacing": 1.3,
    "speed_mean": 1.12,
    "speed_std": 1.5,
    "density": 2.0,
    "group_share": 1.6,
    "group_growth": 1.6,
    "formation_size": 1.5,
    "join_rate": 2.0,
    "leave_rate": 2.0,
}
MAX_DROP = 0.5
"""Probability of dropping each formation at strength 1 is drawn in [0, MAX_DROP]."""
NOISE_SWITCH = 2.0 / 3.0
"""Probability (times the strength) of replacing the sensor's noise preset."""
SPACING_LIMITS = (LIMITS["Scenario.group_spacing"].low, LIMITS["Scenario.group_spacing"].high)
"""``Scenario.group_spacing`` stays within these (the scenario file's accepted range)."""
MAX_RATE, MAX_EVENT_RATE = LIMITS["Source.rate"].high, LIMITS["Formation.join_rate"].high
"""Caps of source rates and of formation join / leave rates (per second), as the parser's."""


def scaled_spacing(scenario: Scenario, factor: float) -> float:
    """``scenario.group_spacing x factor``, checked against :data:`SPACING_LIMITS`.

    Raises:
        ValueError: ``"group_spacing G x F = S lies outside [0.5, 2.0]"``.
    """
    lo, hi = SPACING_LIMITS
    spacing = scenario.group_spacing * factor
    if not lo <= spacing <= hi:
        raise ValueError(
            f"group_spacing {scenario.group_spacing:g} x {factor:g} = {spacing:g} lies outside [{lo}, {hi}]"
        )
    return spacing


def randomize_rng(seed: int, scenario_name: str = "") -> np.random.Generator:
    """The randomisation's stream for a sequence: its seed and its scenario's name (so that
    two scenarios run with one seed vary independently), independent of the world's
    ``default_rng(seed)`` and the sensor's :func:`~simcrowd.sensors.pipeline.sensor_rng`."""
    return np.random.default_rng(
        np.random.SeedSequence([int(seed), 0x4A2D07, zlib.crc32(scenario_name.encode("utf-8"))])
    )


@dataclass(frozen=True)
class Variation:
    """The drawn values of one variation (factors are multiplicative, 1 = unchanged).

    Attributes:
        strength: the strength it was drawn with, in [0, 1].
        group_spacing, speed_mean, speed_std, density, group_share, group_growth,
            formation_size, join_rate, leave_rate: factors (see the module table).
        drop_probability: probability each formation was dropped with.
        dropped: names of the formations dropped.
        noise: the noise preset drawn in place of the sensor's, or None (kept).
    """

    strength: float
    group_spacing: float
    speed_mean: float
    speed_std: float
    density: float
    group_share: float
    group_growth: float
    formation_size: float
    join_rate: float
    leave_rate: float
    drop_probability: float
    dropped: tuple[str, ...]
    noise: str | None

    def to_dict(self) -> dict:
        """A JSON-ready mapping (the manifest's ``randomize`` entry of a sequence)."""
        out = asdict(self)
        out["dropped"] = list(self.dropped)
        return out


def _check_strength(strength: float) -> float:
    if (
        isinstance(strength, bool)
        or not isinstance(strength, (int, float))
        or not 0.0 <= strength <= 1.0
    ):
        raise ScenarioError(
            "<randomize>",
            None,
            "randomize.strength",
            f"expected a number in [0, 1], got {strength!r}",
        )
    return float(strength)


def draw_variation(scenario: Scenario, rng: np.random.Generator, strength: float) -> Variation:
    """Draw a variation of ``scenario`` (see the module table for what and how much).

    Draw order (fixed): nine ``U(-1, 1)`` for the factors in :data:`RANGES` order, one
    ``U(0, 1)`` for the drop probability, one ``U(0, 1)`` per formation (drop or keep), one
    ``U(0, 1)`` and one integer for the noise preset.
    """
    s = _check_strength(strength)
    u = rng.uniform(-1.0, 1.0, len(RANGES))
    factors = {k: float(np.exp(s * math.log(F) * u[i])) for i, (k, F) in enumerate(RANGES.items())}
    drop_p = MAX_DROP * s * float(rng.uniform(0.0, 1.0))
    keep = rng.uniform(0.0, 1.0, len(scenario.formations)) >= drop_p
    switch = float(rng.uniform(0.0, 1.0)) < NOISE_SWITCH * s
    current = scenario.sensor.noise.name.removesuffix("+custom")
    others = [p for p in PRESETS if p != current]
    pick = int(rng.integers(len(others)))
    return Variation(
        strength=s,
        drop_probability=drop_p,
        dropped=tuple(f.name for f, k in zip(scenario.formations, keep.tolist()) if not k),
        noise=others[pick] if switch else None,
        **factors,
    )


def _sizes(
    sizes: tuple[tuple[int, float], ...], share: float, growth: float
) -> tuple[tuple[int, float], ...]:
    if share == 1.0 and growth == 1.0:
        return sizes
    w = [wt * (share * growth ** (k - 2) if k >= 2 else 1.0) for k, wt in sizes]
    total = sum(w)
    return tuple((k, wt / total) for (k, _), wt in zip(sizes, w))


def _scaled(d: Distribution, mean: float, std: float) -> Distribution:
    return Distribution(d.mean * mean, d.std * std, d.min * mean, d.max * mean)


def _vary_source(src, v: Variation, mean_radius: float):
    """``src`` with ``v``'s density and group sizes; ``initial`` at most the units of the new
    sizes its spawn area can hold (:func:`simcrowd.scenario.limits.initial_units_limit`:
    those placed at once and those that wait to enter; more would be lost)."""
    sizes = _sizes(src.group_sizes, v.group_share, v.group_growth)
    initial = int(round(src.initial * v.density))
    if initial != src.initial or sizes != src.group_sizes:
        initial = min(initial, initial_units_limit(src.area, mean_radius, mean_unit_size(sizes)))
    return replace(
        src, rate=min(src.rate * v.density, MAX_RATE), initial=initial, group_sizes=sizes
    )


def apply_variation(scenario: Scenario, v: Variation) -> Scenario:
    """``scenario`` with the variation ``v`` applied; the records check themselves.

    Raises:
        ScenarioError: a varied value outside what a scenario file may hold, naming the
            scenario's file and the key.
    """
    try:
        return _apply(scenario, v)
    except ConfigError as exc:
        raise _fail(scenario, exc.key, exc.message) from None
    except ScenarioError as exc:
        raise _fail(scenario, exc.path, exc.message) from None


def _apply(scenario: Scenario, v: Variation) -> Scenario:
    lo, hi = SPACING_LIMITS
    spacing = (
        min(max(scenario.group_spacing * v.group_spacing, lo), hi)
        if v.group_spacing != 1.0
        else scenario.group_spacing
    )
    people = replace(
        scenario.people, speed=_scaled(scenario.people.speed, v.speed_mean, v.speed_std)
    )
    sources = tuple(_vary_source(src, v, scenario.people.radius.mean) for src in scenario.sources)
    dropped = set(v.dropped)
    formations = tuple(
        replace(
            f,
            size=min(max(int(round(f.size * v.formation_size)), 1), f.max_size),
            join_rate=min(f.join_rate * v.join_rate, MAX_EVENT_RATE),
            leave_rate=min(f.leave_rate * v.leave_rate, MAX_EVENT_RATE),
        )
        for f in scenario.formations
        if f.name not in dropped
    )
    sensor = scenario.sensor if v.noise is None else scenario.sensor.with_noise(v.noise)
    return replace(
        scenario,
        people=people,
        group_sizes=_sizes(scenario.group_sizes, v.group_share, v.group_growth),
        sources=sources,
        formations=formations,
        sensor=sensor,
        group_spacing=spacing,
    )


def randomize_scenario(scenario: Scenario, rng: np.random.Generator, strength: float) -> Scenario:
    """A random variation of ``scenario``: :func:`apply_variation` of :func:`draw_variation`.

    Args:
        scenario: a validated scenario.
        rng: the generator to draw from (``simcrowd generate``: :func:`randomize_rng` of the
            sequence's seed).
        strength: 0 (the scenario itself, equal field by field) to 1 (the full ranges of
            the module table).

    Raises:
        ScenarioError: ``strength`` outside [0, 1], or (a bug) a drawn value outside what a
            scenario file may hold, naming the key.
    """
    return apply_variation(scenario, draw_variation(scenario, rng, strength))


def _fail(scenario: Scenario, key: str, msg: str) -> ScenarioError:
    return ScenarioError(scenario.path, None, key, f"randomized value: {msg}")


def check_scenario(scenario: Scenario) -> None:
    """Check ``scenario`` against the ranges a scenario file accepts
    (:meth:`simcrowd.scenario.Scenario.check`, the table
    :data:`simcrowd.scenario.limits.LIMITS`); the records check themselves when built, so
    this repeats that check for a scenario whose parts were changed in place.

    Raises:
        ScenarioError: naming the scenario's file and the key path, e.g.
            ``sources[1].rate``, and what was expected.
    """
    try:
        scenario.check()
        for part in (*scenario.sources, *scenario.formations, scenario.people):
            part.check()
    except ConfigError as exc:
        raise _fail(scenario, exc.key, exc.message) from None
    except ScenarioError as exc:
        raise _fail(scenario, exc.path, exc.message) from None
    if scenario.sensor.noise.name.removesuffix("+custom") not in PRESETS:
        raise _fail(
            scenario,
            "sensor.noise",
            f"{scenario.sensor.noise.name!r}: expected one of {sorted(PRESETS)}",
        )
