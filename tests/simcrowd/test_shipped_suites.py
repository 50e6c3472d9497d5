"""The second shipped check suite (``extended``) and stress plan (``jrdb-like``): they load,
they hold what docs/checks.md and docs/robustness.md say, every check judges enough windows
and each criterion is one the two obviously broken answers fail."""

from __future__ import annotations

from toy_groupers import EveryoneAlone, EveryoneTogether

from groupdet.registry import load_grouper
from simcrowd.robustness.checks import available_suites, load_suite, run_check
from simcrowd.robustness.plan import available_plans, open_plan

EXTENDED = load_suite("extended")
DEFAULT = load_suite("default")

#: The new situations the extended suite adds to the variations of the default five.
NEW_SITUATIONS = {
    "crossing-at-an-angle",
    "overtaking-group",
    "group-walks-past-standing-group",
    "five-split-by-two-occluders",
}


def test_extended_suite_loads_with_at_least_twenty_checks_and_says_it_is_held_out():
    assert "extended" in available_suites()
    assert len(EXTENDED.checks) >= 20
    names = [c.name for c in EXTENDED.checks]
    assert len(set(names)) == len(names)
    assert not set(names) & {c.name for c in DEFAULT.checks}
    assert NEW_SITUATIONS <= set(names)
    head = open(EXTENDED.path, encoding="utf-8").read().split("description:")[0]
    assert "HELD OUT" in head and "never train" in head


def test_extended_suite_varies_sizes_seeds_noise_drops_and_cameras():
    checks = EXTENDED.checks
    assert {c.noise for c in checks} == {"clean", "jrdb-like", "harsh"}
    assert {c.criterion.kind for c in checks} == {"together", "apart", "relabel"}
    assert len({c.seed for c in checks}) >= 5
    assert {c.drop.fraction for c in checks if c.drop} >= {0.2, 0.3, 0.5}
    cameras = {
        (type(c.scenario.sensor.camera).__name__, c.scenario.robot is not None) for c in checks
    }
    assert ("PinholeCamera", False) in cameras and ("PanoramaCamera", True) in cameras
    sizes = {f.size for c in checks for f in c.scenario.formations} | {
        k for c in checks for s in c.scenario.sources for k in (s.group_sizes or {})
    }
    assert {2, 3, 4, 5} <= sizes
    five = EXTENDED.select(["five-split-by-two-occluders"])[0]
    assert sorted(f.size for f in five.scenario.formations) == [1, 1, 5]


def test_every_extended_check_judges_windows_and_breaks_the_broken_answers():
    threshold = load_grouper("baseline:threshold")
    alone, together = EveryoneAlone(), EveryoneTogether()
    for check in EXTENDED.checks:
        r = run_check(check, threshold)
        assert r.windows >= 5, (check.name, r.message)
        kind = check.criterion.kind
        if kind == "together":
            assert not run_check(check, alone).passed, check.name
            assert run_check(check, together).passed, check.name
        else:
            assert not run_check(check, together).passed, check.name


def test_jrdb_like_plan_is_the_default_axes_on_the_jrdb_like_base():
    assert {"default", "jrdb-like"} <= set(available_plans())
    base, plan = open_plan("default"), open_plan("jrdb-like")
    assert base.noise == "clean" and plan.noise == "jrdb-like"
    assert plan.scenario.name == base.scenario.name
    assert (plan.duration, plan.seeds) == (base.duration, base.seeds)
    assert [(a.name, a.parameter) for a in plan.axes] == [(a.name, a.parameter) for a in base.axes]
    for a, b in zip(plan.axes, base.axes):
        assert a.levels[-1] == b.levels[-1], a.name  # the same harshest level
        assert len(a.levels) == len(b.levels)
    assert len(plan.cells()) == len(base.cells())
