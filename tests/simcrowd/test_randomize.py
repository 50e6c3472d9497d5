"""Domain randomisation (simcrowd.datasets.randomize): reproducible, seed-dependent, valid, identity
at strength 0, values within the documented ranges; the group_spacing it varies acts."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

from groupdet.errors import ConfigError
from simcrowd.crowd.simulation import Simulation
from simcrowd.datasets.randomize import (
    MAX_DROP,
    RANGES,
    SPACING_LIMITS,
    apply_variation,
    check_scenario,
    draw_variation,
    randomize_rng,
    randomize_scenario,
)
from simcrowd.errors import ScenarioError
from simcrowd.scenario import available_scenarios, open_scenario, parse_scenario
from simcrowd.sensors.config import PRESETS

SHIPPED = sorted(available_scenarios())


@pytest.mark.parametrize("name", SHIPPED)
def test_strength_zero_is_the_identity_and_draws_validate(name):
    sc = open_scenario(name)
    assert randomize_scenario(sc, randomize_rng(5, name), 0.0) == sc
    for seed in range(30):
        for strength in (0.3, 1.0):
            r = randomize_scenario(sc, randomize_rng(seed, name), strength)
            check_scenario(r)  # what apply_variation already checked; every draw validates
            Simulation(r, seed)  # and a simulation can be built (formations placed, people spawned)


def test_reproducible_and_seeds_differ():
    sc = open_scenario("plaza")
    a = draw_variation(sc, randomize_rng(3, "plaza"), 1.0)
    b = draw_variation(sc, randomize_rng(3, "plaza"), 1.0)
    assert a == b and randomize_scenario(sc, randomize_rng(3, "plaza"), 1.0) == randomize_scenario(
        sc, randomize_rng(3, "plaza"), 1.0
    )
    c = draw_variation(sc, randomize_rng(4, "plaza"), 1.0)
    d = draw_variation(sc, randomize_rng(3, "cafe"), 1.0)
    assert a != c and a != d
    assert randomize_scenario(sc, randomize_rng(3, "plaza"), 1.0) != randomize_scenario(
        sc, randomize_rng(4, "plaza"), 1.0
    )


@pytest.mark.parametrize("strength", [0.25, 1.0])
def test_values_stay_in_the_documented_ranges(strength):
    sc = open_scenario("plaza")
    draws = [draw_variation(sc, randomize_rng(seed, "plaza"), strength) for seed in range(300)]
    for key, F in RANGES.items():
        values = np.array([getattr(v, key) for v in draws])
        lo, hi = F**-strength, F**strength
        assert values.min() >= lo - 1e-12 and values.max() <= hi + 1e-12, key
        # The draws fill the range (log-uniform): both ends are approached.
        assert values.min() < lo * (hi / lo) ** 0.1 and values.max() > hi * (lo / hi) ** 0.1, key
    p = np.array([v.drop_probability for v in draws])
    assert p.min() >= 0 and p.max() <= MAX_DROP * strength
    switched = np.mean([v.noise is not None for v in draws])
    assert abs(switched - 2 * strength / 3) < 0.1
    assert {v.noise for v in draws} - {None} <= set(PRESETS) - {sc.sensor.noise.name}
    for seed in range(60):
        r = randomize_scenario(sc, randomize_rng(seed, "plaza"), strength)
        v = draw_variation(sc, randomize_rng(seed, "plaza"), strength)
        assert SPACING_LIMITS[0] <= r.group_spacing <= SPACING_LIMITS[1]
        assert math.isclose(r.group_spacing, sc.group_spacing * v.group_spacing)
        assert math.isclose(r.people.speed.mean, sc.people.speed.mean * v.speed_mean)
        assert math.isclose(r.sources[0].rate, sc.sources[0].rate * v.density)
        assert r.sources[0].initial == round(sc.sources[0].initial * v.density)
        assert math.isclose(sum(w for _, w in r.sources[0].group_sizes), 1.0)
        assert [f.name for f in r.formations] == [
            f.name for f in sc.formations if f.name not in v.dropped
        ]
        assert r.sensor.noise.name == (v.noise or sc.sensor.noise.name)


def test_group_share_and_noise_act_on_the_records():
    sc = open_scenario("campus")  # jrdb-like noise
    v = draw_variation(sc, randomize_rng(0, "campus"), 1.0)
    from dataclasses import replace

    more = apply_variation(
        sc, replace(v, group_share=1.6, group_growth=1.0, noise="harsh", dropped=())
    )
    alone = dict(sc.group_sizes)[1]
    assert dict(more.group_sizes)[1] < alone
    assert (
        more.sensor.noise.name == "harsh"
        and more.sensor.noise.detector.miss_base == PRESETS["harsh"].detector.miss_base
    )
    with pytest.raises(
        ScenarioError, match=r"randomize.strength: expected a number in \[0, 1\], got 2"
    ):
        randomize_scenario(sc, randomize_rng(0), 2)
    # the records check themselves: a rate out of range is refused where it is set
    with pytest.raises(
        ConfigError, match=r"^Source.rate: expected a number in \[0.0, 50.0\], got -1.0$"
    ):
        replace(sc.sources[0], rate=-1.0)
    # a part changed in place (bypassing its check) is caught by check_scenario
    bad = replace(sc.sources[0])
    object.__setattr__(bad, "rate", -1.0)
    with pytest.raises(
        ScenarioError, match=r"campus.yaml: Source.rate: randomized value: expected a number"
    ):
        check_scenario(replace(sc, sources=(bad,) + sc.sources[1:]))


SCENE = textwrap.dedent(
    """\
    name: chat
    duration: 4
    group_spacing: {s}
    world:
      bounds: [0, 0, 10, 10]
    formations:
      - {{name: four, center: [5, 5], size: 4}}
    """
)


def test_group_spacing_scales_formations_and_is_a_scenario_key():
    def mean_radius(s: float) -> float:
        sim = Simulation(parse_scenario(SCENE.format(s=s)), seed=0)
        for _ in range(30):
            sim.step()
        return float(np.linalg.norm(sim.positions - [5, 5], axis=1).mean())

    r1, r15 = mean_radius(1.0), mean_radius(1.5)
    assert r15 / r1 == pytest.approx(1.5, rel=0.05)
    assert parse_scenario(SCENE.format(s=1.2)).group_spacing == 1.2
    with pytest.raises(ScenarioError, match=r"group_spacing: expected a number >= 0.5"):
        parse_scenario(SCENE.format(s=0.1))
