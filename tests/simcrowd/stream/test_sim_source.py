"""The ``sim:`` data source: windows simulated on the fly, seeded, the same for any number of
workers and either backend; training and validation seeds apart from each other and from
every shipped check suite and stress plan."""

from __future__ import annotations

import pytest

from groupdet.datasets.spec import load_samples, parse_data_spec
from groupdet.errors import SpecError
from simcrowd.datasets.stream import (
    TRAIN_SEEDS,
    VAL_SEEDS,
    scene_seeds,
)

SPEC = "sim:campus,plaza?windows=8&per_scene=4"


def window_bytes(samples) -> list[tuple]:
    """Every array of every window, as bytes (NaN included), and the scalars."""
    out = []
    for s in samples:
        w = s.window
        out.append(
            (
                w.boxes.tobytes(),
                w.present.tobytes(),
                w.person_ids.tobytes(),
                w.frames.tobytes(),
                None if w.groups is None else w.groups.tobytes(),
                None if w.scores is None else w.scores.tobytes(),
                w.units,
                w.sequence,
                w.image_size,
            )
        )
    return out


def draw(spec: str, **kw):
    return parse_data_spec(spec).source.samples("train", **kw)


def test_the_same_seed_gives_the_same_windows_bit_for_bit_and_another_epoch_new_ones():
    a = window_bytes(draw(SPEC, seed=3, epoch=1))
    assert len(a) == 8
    assert a == window_bytes(draw(SPEC, seed=3, epoch=1))
    assert a != window_bytes(draw(SPEC, seed=3, epoch=2))
    assert a != window_bytes(draw(SPEC, seed=4, epoch=1))
    assert a != window_bytes(draw(SPEC, seed=3, stream=1, epoch=1))


@pytest.mark.parametrize("view", ["world", "camera", "both"])
def test_one_and_two_workers_give_the_same_windows(view):
    spec = f"sim:campus,plaza?windows=12&per_scene=3&view={view}"
    one = draw(spec, seed=0)
    assert {s.window.units for s in one} == (
        {"meters"} if view == "world" else {"pixels"} if view == "camera" else {"meters", "pixels"}
    )
    assert window_bytes(one) == window_bytes(draw(spec + "&workers=2", seed=0))


def test_the_ray_backend_gives_the_same_windows():
    ray = pytest.importorskip("ray")
    spec = "sim:campus?windows=6&per_scene=3&view=both"
    started = not ray.is_initialized()
    try:
        on_ray = window_bytes(draw(spec + "&backend=ray&workers=2", seed=1))
    finally:
        if started:
            ray.shutdown()  # the source keeps the Ray it started for the next epochs
    assert on_ray == window_bytes(draw(spec, seed=1))


def test_validation_windows_are_fixed_whatever_the_seed_and_epoch():
    src = parse_data_spec(SPEC).source
    val = window_bytes(src.samples("val"))
    assert val == window_bytes(src.samples("val", seed=5, stream=2, epoch=7))
    assert val == window_bytes(load_samples(SPEC))  # groupdet eval --data sim:...
    assert val != window_bytes(src.samples("train"))
    # a fresh process would make the same ones (not a cache): the job list is the same
    assert [j.seed for j in src.jobs("val")] == [j.seed for j in src.jobs("val")]
    assert window_bytes(src._make(src.jobs("val"))) == val


def reserved_seeds() -> dict[str, set[int]]:
    """The world seeds of every shipped check suite and stress plan, per file."""
    from simcrowd.robustness.checks import available_suites, load_suite
    from simcrowd.robustness.plan import available_plans, load_plan

    out: dict[str, set[int]] = {}
    for name, path in available_suites().items():
        out[f"checks/{name}"] = {int(c.seed) for c in load_suite(path).checks}
    for name, path in available_plans().items():
        out[f"stress/{name}"] = {int(s) for s in load_plan(path).seeds}
    return out


def test_training_and_validation_seeds_never_meet_each_other_nor_a_check_or_a_stress_plan():
    train = {s for seed in range(3) for e in range(3) for s in scene_seeds("train", 50, seed, 0, e)}
    val = set(scene_seeds("val", 200, key="a")) | set(scene_seeds("val", 200, key="b"))
    assert all(TRAIN_SEEDS[0] <= s < TRAIN_SEEDS[1] for s in train)
    assert all(VAL_SEEDS[0] <= s < VAL_SEEDS[1] for s in val)
    assert TRAIN_SEEDS[1] <= VAL_SEEDS[0]
    reserved = reserved_seeds()
    assert "checks/default" in reserved and "stress/default" in reserved
    for name, seeds in reserved.items():
        assert seeds, name
        assert max(seeds) < TRAIN_SEEDS[0], name


def test_scenario_families_are_sources_beside_shipped_scenarios():
    from simcrowd.datasets.families import FAMILY_NAMES

    src = parse_data_spec("sim:families,scenario:crossing?windows=6&per_scene=2").source
    assert src.options.names == (*(f"family:{f}" for f in FAMILY_NAMES), "crossing")
    assert parse_data_spec("sim:passers_by").source.options.names == ("family:passers_by",)
    made = {s.window.sequence.rsplit("_", 1)[0] for s in src.samples("train", seed=2)}
    assert made and all(m.startswith("family-") or m == "crossing" for m in made)
    assert window_bytes(src.samples("train", seed=2)) == window_bytes(src.samples("train", seed=2))


def test_the_scenes_seeds_are_the_simulations_and_the_windows_name_them():
    src = parse_data_spec("sim:campus?windows=4&per_scene=4").source
    (job,) = src.jobs("train", seed=0)
    (sample, *_) = src.samples("train", seed=0)
    assert sample.window.sequence == f"campus_{job.seed:04d}"


@pytest.mark.parametrize(
    "rest, message",
    [
        ("nowhere", "unknown scenario or family 'nowhere'"),
        ("campus?view=top", "view: expected one of world, camera, both"),
        ("crossing", "'crossing' is a shipped scenario and a scenario family; write scenario:"),
        ("family:campus", "unknown scenario or family 'family:campus'"),
        ("campus?windows=0", "windows: expected a value in [1"),
        ("campus?miss=0.5-0.1", "miss: range '0.5-0.1' ends before it starts"),
        ("campus?miss=2", "miss: expected a value in [0, 1]"),
        ("campus?noise=loud", "noise: expected '+'-joined choices"),
        ("campus?widows=3", "widows: unknown option; did you mean 'windows'"),
        ("campus?windows", "expected KEY=VALUE"),
        ("campus?windows=3&windows=4", "windows: given twice"),
    ],
)
def test_a_bad_spec_is_one_line_naming_the_key(rest, message):
    with pytest.raises(SpecError) as err:
        parse_data_spec(f"sim:{rest}")
    assert message in str(err.value)
    assert f"'sim:{rest}'" in str(err.value)
    assert "\n" not in str(err.value)
