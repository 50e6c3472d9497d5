"""Stress plans: strict YAML validation (FILE:LINE: key.path, did-you-mean), the clean level
first rule, the knobs and the cells' set-ups."""

import pytest

from simcrowd.robustness.plan import (
    KNOBS,
    PlanError,
    StressError,
    cell_definition,
    cell_key,
    cell_setup,
    open_plan,
    parse_plan,
    world_key,
)

PLAN = """name: t
scenario: campus
duration: 4
seeds: 0-1
noise: clean
axes:
  - name: miss
    description: Missed detections
    unit: probability per box
    parameter: sensor.noise.detector.miss_base
    levels: [0, 0.5]
"""


def _err(text):
    with pytest.raises(PlanError) as ei:
        parse_plan(text, "p.yaml")
    return str(ei.value)


def test_a_valid_plan_parses():
    plan = parse_plan(PLAN, "p.yaml")
    assert plan.seeds == (0, 1) and plan.duration == 4.0 and plan.noise == "clean"
    (axis,) = plan.axes
    assert axis.levels == (0.0, 0.5) and axis.unit == "probability per box"
    assert plan.cells() == [("miss", 0, 0), ("miss", 0, 1), ("miss", 1, 0), ("miss", 1, 1)]
    assert parse_plan(PLAN.replace("seeds: 0-1", "seeds: [2, 0]"), "p.yaml").seeds == (0, 2)


def test_the_shipped_default_plan_covers_the_issue_axes():
    plan = open_plan("default")
    params = {a.parameter for a in plan.axes}
    assert len(plan.axes) == 11 and all(len(a.levels) == 5 for a in plan.axes)
    assert plan.scenario.name == "campus" and plan.duration == 60 and plan.seeds == (0, 1, 2)
    assert {
        "sensor.noise.detector.center_sigma",
        "sensor.noise.detector.miss_base",
        "sensor.noise.detector.fp_rate",
        "sensor.noise.tracker.switch_prob",
        "sensor.noise.tracker.max_gap",
        "scenario.density",
        "sensor.visibility.max_range",
        "scenario.group_spacing",
        "scenario.standing_scale",
        "scenario.join_leave_rate",
        "windows.length",
    } == params


@pytest.mark.parametrize(
    "old, new, expected",
    [
        (
            "    parameter: sensor.noise.detector.miss_base",
            "    parameter: sensor.noise.detector.mis_base",
            "p.yaml:10: axes[0].parameter: unknown parameter 'sensor.noise.detector.mis_base'; did you mean 'sensor.noise.detector.miss_base'?",
        ),
        (
            "    unit: probability per box",
            "    units: probability per box",
            "p.yaml:9: axes[0].units: unknown key 'units'; did you mean 'unit'?",
        ),
        (
            "duration: 4",
            "duraton: 4",
            "p.yaml:3: duraton: unknown key 'duraton'; did you mean 'duration'?",
        ),
        (
            "noise: clean",
            "noise: jrdb_like",
            "p.yaml:5: noise: unknown noise preset 'jrdb_like'; did you mean 'jrdb-like'?",
        ),
        (
            "scenario: campus",
            "scenario: campos",
            "p.yaml:2: scenario: campos: no such file or shipped scenario; did you mean 'campus'?",
        ),
        (
            "levels: [0, 0.5]",
            "levels: [0, 1.5]",
            "p.yaml:11: axes[0].levels[1]: sensor.noise.detector.miss_base = 1.5: expected",
        ),
        ("levels: [0, 0.5]", "levels: [0, 0]", "p.yaml:11: axes[0].levels[1]: level 0 given twice"),
        (
            "levels: [0, 0.5]",
            "levels: [0]",
            "p.yaml:11: axes[0].levels: expected at least 2 entries",
        ),
        (
            "levels: [0, 0.5]",
            "levels: [0, yes]",
            "p.yaml:11: axes[0].levels[1]: sensor.noise.detector.miss_base = True: expected a finite number",
        ),
        ("duration: 4", "duration: 1", "p.yaml:3: duration: expected a number >= 3"),
        (
            "seeds: 0-1",
            "seeds: 1-0",
            "p.yaml:4: seeds: expected a list of integers >= 0 or a range",
        ),
        (
            "  - name: miss",
            "  - name: miss rate",
            "p.yaml:7: axes[0].name: expected letters, digits",
        ),
    ],
)
def test_errors_name_file_line_key_and_what_was_expected(old, new, expected):
    assert old in PLAN
    assert _err(PLAN.replace(old, new)).startswith(expected)


def test_the_clean_level_must_come_first():
    msg = _err(PLAN.replace("levels: [0, 0.5]", "levels: [0.5, 0]"))
    assert msg.startswith(
        "p.yaml:11: axes[0].levels[0]: the first level must be the clean (base) value of "
        "sensor.noise.detector.miss_base, 0 under noise preset 'clean'"
    )
    # The clean value follows the base preset, and each kind of knob has its own.
    jrdb = PLAN.replace("noise: clean", "noise: jrdb-like")
    assert "0.05 under noise preset 'jrdb-like'" in _err(jrdb)
    parse_plan(jrdb.replace("levels: [0, 0.5]", "levels: [0.05, 0.5]"), "p.yaml")
    for param, bad, good in (
        ("scenario.density", "[2, 1]", "[1, 2]"),
        ("windows.length", "[8, 16]", "[16, 8]"),
        ("sensor.visibility.max_range", "[10, 25]", "[25, 10]"),
        ("sensor.noise.tracker.max_gap", "[5, null]", "[null, 5]"),
    ):
        text = PLAN.replace("sensor.noise.detector.miss_base", param)
        assert "the first level must be the clean" in _err(text.replace("[0, 0.5]", bad))
        parse_plan(text.replace("[0, 0.5]", good), "p.yaml")


def test_duplicate_axes_and_out_of_range_scenario_factors():
    two = PLAN + PLAN[PLAN.index("  - name: miss") :]
    assert _err(two).startswith("p.yaml:12: axes[1].name: axis name 'miss' used twice")
    spacing = PLAN.replace("sensor.noise.detector.miss_base", "scenario.group_spacing").replace(
        "[0, 0.5]", "[1, 3]"
    )
    assert "lies outside [0.5, 2.0]" in _err(spacing)


def test_unknown_plan_names_suggest_the_shipped_ones():
    with pytest.raises(StressError, match="did you mean 'default'"):
        open_plan("defualt")


def test_knobs_change_only_their_own_part_of_the_cell():
    plan = open_plan("default")
    base = cell_setup(plan.scenario, plan.sensor, "windows.length", 16)
    defs = {}
    for param, value in (
        ("sensor.noise.detector.center_sigma", 0.1),
        ("scenario.density", 2.0),
        ("windows.length", 8),
        ("sensor.noise.tracker.max_gap", 3),
        ("scenario.standing_scale", 0.0),
    ):
        s = cell_setup(plan.scenario, plan.sensor, param, value)
        defs[param] = cell_definition(plan, s, 0)
    clean = cell_definition(plan, base, 0)
    # Sensor and window knobs keep the world (one simulation), scenario knobs change it.
    assert (
        world_key(defs["sensor.noise.detector.center_sigma"])
        == world_key(clean)
        == world_key(defs["windows.length"])
    )
    assert world_key(defs["scenario.density"]) != world_key(clean)
    assert len({cell_key(d) for d in [clean, *defs.values()]}) == 6
    assert (
        defs["sensor.noise.detector.center_sigma"]["sensor"]["noise"]["detector"]["center_sigma"]
        == 0.1
    )
    assert defs["windows.length"]["windows"]["length"] == 8
    standing = cell_setup(plan.scenario, plan.sensor, "scenario.standing_scale", 0.0)
    assert standing.scenario(plan.scenario).formations == ()
    assert (
        len(
            cell_setup(plan.scenario, plan.sensor, "scenario.standing_scale", 0.5)
            .scenario(plan.scenario)
            .formations
        )
        == 3
    )
    # Another seed: another world.
    assert world_key(cell_definition(plan, base, 1)) != world_key(clean)
    assert "sensor.noise.detector.center_sigma" in KNOBS and "scenario.join_leave_rate" in KNOBS
