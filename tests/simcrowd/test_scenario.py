from pathlib import Path

import pytest

from simcrowd.cli import main
from simcrowd.scenario import ScenarioError, load_scenario, parse_scenario

SCENARIOS = sorted((Path(__file__).parents[2] / "scenarios").glob("*.yaml"))

BASE = """name: t
duration: 5
world:
  bounds: [0, 0, 10, 10]
  walls:
    - [[5, 0], [5, 4]]
sinks:
  out: [9, 0, 10, 10]
sources:
  - name: a
    area: [0.5, 0.5, 2, 9]
    rate: 0.5
    route: [out]
"""


def test_every_shipped_scenario_validates():
    assert len(SCENARIOS) >= 8
    names = {load_scenario(p).name for p in SCENARIOS}
    assert {"corridor", "crossing", "plaza", "cafe", "bottleneck", "station", "campus", "queue"} <= names


def _err(text):
    with pytest.raises(ScenarioError) as ei:
        parse_scenario(text, "s.yaml")
    return ei.value


def test_typo_names_line_path_and_suggestion():
    e = _err(BASE.replace("    rate: 0.5", "    rtae: 0.5"))
    assert e.line == 12 and e.path == "sources[0].rtae"
    assert "did you mean 'rate'" in str(e) and str(e).startswith("s.yaml:12:")


def test_wrong_type_and_impossible_values():
    e = _err(BASE.replace("duration: 5", "duration: five"))
    assert e.line == 2 and e.path == "duration" and "number" in e.message
    e = _err(BASE + "people:\n  speed: {mean: -1.0}\n")
    assert e.path == "people.speed.mean" and e.line == 15
    e = _err(BASE.replace("area: [0.5, 0.5, 2, 9]", "area: [4, 1, 6, 3]"))
    assert "crosses the wall" in e.message and e.line == 11
    e = _err(BASE.replace("route: [out]", "route: [ot]"))
    assert "did you mean 'out'" in e.message
    e = _err(BASE.replace("fps", "x") + "fps: 12\n")
    assert e.path == "fps"


def test_cli_validate_and_run_exit_2_and_write_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(BASE.replace("    rate: 0.5", "    rtae: 0.5"))
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "bad.yaml:12" in err and "did you mean 'rate'" in err
    out = tmp_path / "run"
    assert main(["run", str(bad), "--out", str(out), "--no-progress"]) == 2
    assert not out.exists()
    assert main(["validate", str(SCENARIOS[0])]) == 0
