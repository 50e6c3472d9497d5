"""What a scenario may hold: the one table of limits, records that check themselves, what a
spawn area fits, what a run may write, numbers written as text, and how scenario names and
references resolve (shipped name or path)."""

from __future__ import annotations

import textwrap
from dataclasses import replace
from pathlib import Path

import pytest

from groupdet.errors import ConfigError
from simcrowd.cli import main
from simcrowd.crowd.simulation import Simulation
from simcrowd.datasets import randomize
from simcrowd.datasets.io import scaled_scenario_text
from simcrowd.errors import ScenarioNotFoundError
from simcrowd.robustness.checks import CheckSuiteError, parse_suite
from simcrowd.robustness.plan import PlanError, parse_plan
from simcrowd.scenario import SCENARIOS_DIR, ScenarioError, limits, open_scenario, parse_scenario
from simcrowd.scenario.catalog import resolve_reference

CORRIDOR = (SCENARIOS_DIR / "corridor.yaml").read_text(encoding="utf-8")


def _err(text: str) -> ScenarioError:
    with pytest.raises(ScenarioError) as ei:
        parse_scenario(text, "s.yaml")
    return ei.value


def test_one_table_of_limits_read_by_parser_records_and_randomize():
    assert randomize.SPACING_LIMITS == (0.5, 2.0)
    assert randomize.MAX_RATE == limits.LIMITS["Source.rate"].high == 50.0
    e = _err(CORRIDOR.replace("rate: 0.5", "rate: 51", 1))
    assert (e.line, e.path, e.message) == (20, "sources[0].rate", "expected a number <= 50, got 51")
    sc = open_scenario("corridor")
    with pytest.raises(
        ConfigError, match=r"^Source.rate: expected a number in \[0.0, 50.0\], got 51"
    ):
        replace(sc.sources[0], rate=51)


def test_a_scenario_built_in_python_is_checked_as_a_parsed_one():
    sc = open_scenario("corridor")
    with pytest.raises(
        ScenarioError,
        match=r"corridor.yaml: duration: expected a number in \(0.0, 86400.0\], got -1",
    ):
        replace(sc, duration=-1.0)
    lost = replace(sc.sources[0], route=("nowhere",))
    with pytest.raises(
        ScenarioError, match=r"sources\[0\].route\[0\]: a route must end with a sink or a queue"
    ):
        replace(sc, sources=(lost,) + sc.sources[1:])
    crowded = replace(sc.sources[0], initial=2000)
    with pytest.raises(ScenarioError, match=r"sources\[0\].initial: 2000 units .* do not fit"):
        replace(sc, sources=(crowded,) + sc.sources[1:])
    with pytest.raises(ConfigError, match=r"^Distribution: expected min <= mean <= max"):
        replace(sc.people.speed, mean=5.0)


def test_numbers_written_as_text_are_numbers():
    # YAML 1.1 reads 1.0e3 and 1e3 as text; a number field takes them
    for text in ("1.0e3", "1e3", '"1000"'):
        assert (
            parse_scenario(CORRIDOR.replace("duration: 60", f"duration: {text}")).duration == 1000.0
        )
    e = _err(CORRIDOR.replace("duration: 60", "duration: 1.0e12"))
    assert (e.line, e.path) == (
        4,
        "duration",
    ) and "expected a number <= 86400, got 1e+12" in e.message
    e = _err(CORRIDOR.replace("duration: 60", "duration: sixty"))
    assert e.message == "expected a finite number, got 'sixty'"


def test_more_people_than_a_spawn_area_fits_are_refused_with_the_line(tmp_path, capsys):
    for n in (2000, 100000):
        path = tmp_path / f"c{n}.yaml"
        path.write_text(CORRIDOR.replace("initial: 6", f"initial: {n}", 1), encoding="utf-8")
        assert main(["validate", str(path)]) == 2
        err = capsys.readouterr().err
        assert f"c{n}.yaml:21: sources[0].initial: {n} units" in err and "do not fit" in err
        assert len(err.strip().splitlines()) == 1
    # what fits is placed: the capacity is no more than a random placement reaches at once
    sc = open_scenario("corridor")
    src = sc.sources[0]
    units = int(limits.area_capacity(src.area, sc.people.radius.mean))
    alone = replace(src, initial=units, group_sizes=((1, 1.0),))
    sim = Simulation(replace(sc, sources=(alone, replace(sc.sources[1], initial=0))), seed=0)
    placed = sim.behaviour.people.n
    pending = sum(len(v) for v in sim.behaviour._pending.values())
    assert placed + pending == units and placed >= 0.8 * units
    # the most a source may ask for: placed at once or waiting, none lost
    most = limits.initial_units_limit(src.area, sc.people.radius.mean, 1.0)
    assert most == units + limits.MAX_WAITING_UNITS
    full = replace(src, initial=most, group_sizes=((1, 1.0),))
    sim = Simulation(replace(sc, sources=(full, replace(sc.sources[1], initial=0))), seed=0)
    pending = sum(len(v) for v in sim.behaviour._pending.values())
    assert sim.behaviour.people.n + pending == most
    with pytest.raises(ScenarioError, match="do not fit"):
        replace(sc, sources=(replace(full, initial=most + 1), sc.sources[1]))


def test_a_run_that_would_write_too_much_is_refused_before_work(tmp_path, capsys, monkeypatch):
    big = tmp_path / "big.yaml"
    big.write_text(
        CORRIDOR.replace("duration: 60", "duration: 80000").replace("rate: 0.5", "rate: 50")
    )
    assert main(["validate", str(big)]) == 2
    assert "big.yaml:4: duration: a run would write up to" in capsys.readouterr().err
    out = tmp_path / "run"
    assert main(["run", "corridor", "--duration", "1e9", "--out", str(out)]) == 2
    assert "--duration: expected at most 86400 seconds" in capsys.readouterr().err
    assert main(["run", "corridor", "--duration", "80000", "--out", str(out)]) == 2
    assert "--duration: a run would write up to" in capsys.readouterr().err

    class Full:
        free = 1000

    monkeypatch.setattr(limits.shutil, "disk_usage", lambda path: Full)
    assert main(["run", "corridor", "--out", str(out), "--no-progress"]) == 2
    assert "--out: a run would write up to" in capsys.readouterr().err
    assert not out.exists()


def test_a_yaml_name_is_a_path_never_a_shipped_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["validate", "corridor.yaml"]) == 2
    err = capsys.readouterr().err
    assert "corridor.yaml: no such file" in err and "ok" not in err
    assert main(["validate", "corridor"]) == 0
    with pytest.raises(ScenarioNotFoundError, match="no such file"):
        open_scenario("corridor.yml")


def test_errors_show_one_line_of_a_file_that_is_no_scenario(tmp_path, capsys):
    text = "root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1:daemon:/usr/sbin\nsecret line\n"
    (tmp_path / "passwd").write_text(text)
    assert main(["validate", str(tmp_path / "passwd")]) == 2
    err = capsys.readouterr().err
    assert "root:x:0:0:root:/root:/bin/bash" in err
    assert "daemon" not in err and "secret" not in err and len(err.strip().splitlines()) == 1


PLAN = """name: t
scenario: {ref}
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


def test_plans_and_suites_reference_shipped_names_or_paths_inside_their_folder(tmp_path):
    folder = tmp_path / "plans"
    folder.mkdir()
    (folder / "mine.yaml").write_text(CORRIDOR)
    plan = str(folder / "p.yaml")
    outside = tmp_path / "outside.yaml"
    outside.write_text(CORRIDOR)
    assert resolve_reference("campus", plan) == SCENARIOS_DIR / "campus.yaml"
    assert resolve_reference("mine.yaml", plan) == folder / "mine.yaml"
    assert parse_plan(PLAN.format(ref="mine.yaml"), plan).scenario.name == "corridor"
    for ref in (str(outside), "../outside.yaml", "sub/../../outside.yaml"):
        with pytest.raises(PlanError) as ei:
            parse_plan(PLAN.format(ref=ref), plan)
        msg = str(ei.value)
        assert msg.startswith(f"{plan}:2: scenario: {ref}: expected a shipped scenario's name")
        assert "absolute path" in msg or "out of that folder" in msg
    suite = textwrap.dedent(f"""\
        checks:
          - name: far
            scenario: {outside}
            criterion: {{kind: together, people: grouped, min_share: 0.5}}
        """)
    with pytest.raises(
        CheckSuiteError, match=r"suite.yaml:3: checks\[0\].scenario: .*absolute path"
    ):
        parse_suite(suite, str(folder / "suite.yaml"))


def test_scaled_scenario_text_edits_the_value_node(tmp_path):
    flow = "{name: f, duration: 4, world: {bounds: [0, 0, 10, 10]}, group_spacing: 1.0}\n"
    path = tmp_path / "flow.yaml"
    path.write_text(flow)
    sc = replace(parse_scenario(flow, str(path)), group_spacing=1.5)
    text = scaled_scenario_text(sc)
    assert text == flow.replace("group_spacing: 1.0", "group_spacing: 1.5")
    assert parse_scenario(text).group_spacing == 1.5
    block = CORRIDOR + "group_spacing: 1.0  # the default\n"
    path.write_text(block)
    sc = replace(parse_scenario(block, str(path)), group_spacing=0.8)
    assert scaled_scenario_text(sc).endswith("group_spacing: 0.8  # the default\n")


def test_shipped_files_are_package_data():
    assert SCENARIOS_DIR == Path(__file__).parents[3] / "simcrowd" / "scenarios"
    for sub in ("nav", "stress", "checks"):
        assert list((SCENARIOS_DIR / sub).glob("*.yaml"))
