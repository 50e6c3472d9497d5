"""Scenario files: YAML -> records, and the FILE:LINE: key.path errors."""

from pathlib import Path

import pytest

from simcrowd.cli import main
from simcrowd.scenario import ScenarioError, load_scenario, parse_scenario

SCENARIOS = sorted((Path(__file__).parents[3] / "simcrowd" / "scenarios").glob("*.yaml"))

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
    assert {
        "corridor",
        "crossing",
        "plaza",
        "cafe",
        "bottleneck",
        "station",
        "campus",
        "queue",
    } <= names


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
    e = _err(BASE.replace("route: [out]", "route: [zzz]"))
    assert e.message.endswith("no sink or queue named 'zzz'; defined: 'out'")
    e = _err(BASE.replace("name: t\n", "name: t\nzzzz: 1\n"))
    assert e.path == "zzzz" and "allowed keys: 'description', 'duration'" in e.message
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


def test_cli_validate_reports_every_file(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(BASE.replace("    rate: 0.5", "    rtae: 0.5"))
    assert main(["validate", "plaza", str(bad), "queue", "nope"]) == 2
    cap = capsys.readouterr()
    assert [line.split(":")[0] for line in cap.out.splitlines()] == ["plaza", "queue"]
    assert "1 queue;" in cap.out and "3 sources" in cap.out  # singular and plural
    err = cap.err.strip().splitlines()
    assert (
        len(err) == 3
        and "bad.yaml:12" in err[0]
        and err[1].startswith("simcrowd validate: error: nope")
    )
    assert err[2] == "simcrowd validate: 2 of 4 files invalid"


SENSOR = """sensor:
  camera:
    type: panorama
    mount_height: 1.2
  visibility: {max_range: 20}
  noise:
    preset: jrdb-like
    detector:
      miss_base: 0.1
"""


def test_sensor_section_is_validated_at_load_time():
    sc = parse_scenario(BASE + SENSOR, "s.yaml")
    assert sc.sensor.camera.mount_height == 1.2 and sc.sensor.visibility.max_range == 20.0
    assert (
        sc.sensor.noise.detector.miss_base == 0.1 and sc.sensor.noise.detector.fp_rate == 0.1
    )  # jrdb-like
    # No robot: the camera stands at the centre of the world, facing +x.
    assert (sc.sensor.camera.pose.x, sc.sensor.camera.pose.y, sc.sensor.camera.pose.yaw) == (
        5.0,
        5.0,
        0.0,
    )
    # --noise replaces the preset, the single override stays, the placed camera too.
    harsh = sc.sensor.with_noise("harsh")
    assert harsh.noise.detector.miss_base == 0.1 and harsh.noise.detector.fp_rate == 0.5
    assert harsh.camera is sc.sensor.camera and harsh.noise.name == "harsh+custom"
    # Without a section: the JRDB panorama and clean noise.
    plain = parse_scenario(BASE, "s.yaml").sensor
    assert plain.camera.width == 3760 and plain.noise.name == "clean"


def test_sensor_errors_name_file_line_key_path_and_suggest():
    text = BASE + SENSOR  # BASE has 13 lines: sensor: is line 14
    e = _err(text.replace("      miss_base: 0.1", "      miss_bse: 0.1"))
    assert (e.line, e.path) == (22, "sensor.noise.detector.miss_bse")
    assert (
        str(e)
        == "s.yaml:22: sensor.noise.detector.miss_bse: unknown key 'miss_bse'; did you mean 'miss_base'?"
    )
    e = _err(text.replace("    mount_height: 1.2", "    mount_hieght: 1.2"))
    assert (e.line, e.path) == (
        17,
        "sensor.camera.mount_hieght",
    ) and "did you mean 'mount_height'" in e.message
    e = _err(text.replace("  visibility:", "  visibilty:"))
    assert (e.line, e.path) == (18, "sensor.visibilty") and "did you mean 'visibility'" in e.message
    # Wrong values point at the value's line.
    e = _err(text.replace("miss_base: 0.1", "miss_base: 2"))
    assert (e.line, e.path) == (
        22,
        "sensor.noise.detector.miss_base",
    ) and "expected a number in [0, 1], got 2" in e.message
    e = _err(text.replace("mount_height: 1.2", "mount_height: high"))
    assert (e.line, e.path) == (
        17,
        "sensor.camera.mount_height",
    ) and "expected a finite number >= 0, got 'high'" in e.message
    e = _err(text.replace("mount_height: 1.2", "mount_height: -1"))
    assert (e.line, e.path) == (
        17,
        "sensor.camera.mount_height",
    ) and "expected a finite number >= 0, got -1" in e.message
    e = _err(text.replace("{max_range: 20}", "{max_range: 0}"))
    assert (e.line, e.path) == (
        18,
        "sensor.visibility.max_range",
    ) and "expected a number > 0, got 0" in e.message
    e = _err(text.replace("preset: jrdb-like", "preset: jrdb"))
    assert (e.line, e.path) == (
        20,
        "sensor.noise.preset",
    ) and "unknown noise preset 'jrdb'; did you mean 'jrdb-like'?" in e.message
    e = _err(text.replace("type: panorama", "type: fisheye"))
    assert (e.line, e.path) == (16, "sensor.camera.type")
    # A required entry that is missing points at its mapping.
    e = _err(
        text.replace("type: panorama", "type: overhead").replace("    mount_height: 1.2\n", "")
    )
    assert (e.line, e.path) == (16, "sensor.camera.homography") and "required" in e.message
    e = _err(BASE + "sensor: [1, 2]\n")
    assert (e.line, e.path) == (14, "sensor") and "expected a mapping" in e.message


def test_cli_rejects_a_sensor_typo_with_exit_2_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(BASE + SENSOR.replace("miss_base: 0.1", "miss_bse: 0.1"))
    for argv in (
        ["validate", str(bad)],
        ["run", str(bad), "--out", str(tmp_path / "run"), "--no-progress"],
        ["generate", str(bad), "--out", str(tmp_path / "gen"), "--no-progress"],
        ["render", str(bad), "--out", str(tmp_path / "view.png")],
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0, err
        assert (
            f"{bad}:22: sensor.noise.detector.miss_bse: unknown key 'miss_bse'; did you mean 'miss_base'?"
            in err
        )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]
