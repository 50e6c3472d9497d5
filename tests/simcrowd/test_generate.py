"""``simcrowd generate``: determinism across workers, resume, manifest, errors, scenario sensor section."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import pytest

from groupdet.datasets.jrdb import load_jrdb
from simcrowd.cli import main
from simcrowd.datasets.generate import Job, generate, load_source, parse_seeds, run_job
from simcrowd.datasets.record import simulate_and_sense
from simcrowd.errors import GenerateError
from simcrowd.scenario import load_scenario

SCENARIO = textwrap.dedent(
    """\
    # A short walkway with a robot driving along it.
    name: tiny-walkway
    duration: 3
    seed: 1
    fps: 15
    world:
      bounds: [0, 0, 20, 8]
    sinks:
      east: [18.5, 0.5, 20, 7.5]
      west: [0, 0.5, 1.5, 7.5]
    sources:
      - name: from_west
        area: [0.5, 1, 4, 7]
        rate: 0.5
        initial: 6
        route: [east]
      - name: from_east
        area: [16, 1, 19.5, 7]
        rate: 0.5
        initial: 6
        route: [west]
    robot:
      path: [[3, 4], [17, 4]]
      speed: 0.8
    sensor:
      camera: {type: panorama, mount_height: 1.2}
      noise:
        preset: jrdb-like
        detector: {fp_rate: 0.3}
    """
)


@pytest.fixture()
def scenario(tmp_path: Path) -> Path:
    p = tmp_path / "tiny.yaml"
    p.write_text(SCENARIO)
    return p


def _tree(root: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()
    }


def test_parse_seeds():
    assert parse_seeds("0-3,7,10-11") == [0, 1, 2, 3, 7, 10, 11]
    assert parse_seeds("5,5") == [5]
    for bad in ("a", "3-1", "-1", "1-"):
        with pytest.raises(GenerateError, match="--seeds"):
            parse_seeds(bad)
    assert len(parse_seeds("0-99999")) == 100_000
    # a range of 10^11 seeds is refused at once, before any list is built
    with pytest.raises(GenerateError, match="more than 100,000 sequences"):
        parse_seeds("0-99999999999")
    with pytest.raises(GenerateError, match="more than 10 sequences"):
        parse_seeds("0-5,10-14", limit=10)


def test_generate_refuses_a_huge_seed_range_with_exit_2(capsys):
    from simcrowd.cli import main

    assert (
        main(
            [
                "generate",
                "campus",
                "--seeds",
                "0-99999999999",
                "--duration",
                "2",
                "--out",
                "/nonexistent-never-made",
            ]
        )
        == 2
    )
    assert "more than 100,000 sequences" in capsys.readouterr().err


def test_sensor_section_is_part_of_the_scenario_and_noise_replaces_its_preset(scenario):
    sc = load_scenario(scenario)
    assert sc.sensor.camera.mount_height == 1.2 and sc.sensor.noise.detector.fp_rate == 0.3
    assert sc.sensor.noise.name == "jrdb-like+custom"
    src = load_source(scenario)
    assert src.sensor == sc.sensor
    harsh = load_source(scenario, noise="harsh").sensor
    assert harsh.noise.detector.fp_rate == 0.3  # the section's override is kept
    assert harsh.noise.detector.miss_base == 0.2 and harsh.camera.mount_height == 1.2
    with pytest.raises(
        GenerateError,
        match=r"--noise: unknown noise preset .nope.; expected one of .clean., .harsh., .jrdb-like.",
    ):
        load_source(scenario, noise="nope")


def test_bad_sensor_key_names_file_and_key(tmp_path, capsys):
    p = tmp_path / "bad.yaml"
    p.write_text(SCENARIO.replace("fp_rate: 0.3", "fp_rte: 0.3"))
    assert main(["generate", str(p), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert (
        err.count("\n") == 0
        and f"{p}:29: sensor.noise.detector.fp_rte: unknown key 'fp_rte'; did you mean 'fp_rate'?"
        in err
    )
    assert not (tmp_path / "o").exists()


def test_one_and_two_workers_give_identical_files_and_rerun_resumes(scenario, tmp_path):
    one, two = tmp_path / "one", tmp_path / "two"
    r1 = generate([scenario], [0, 1], one, workers=1, progress=False)
    r2 = generate([scenario], [0, 1], two, workers=2, progress=False)
    assert r1["made"] == r2["made"] == ["tiny-walkway_0000", "tiny-walkway_0001"]
    t1, t2 = _tree(one), _tree(two)
    assert t1 == t2 and len(t1) == 7  # manifest + 2 x (2 JRDB key-frame files + 1 columns file)
    manifest = json.loads((one / "manifest.json").read_text())
    assert manifest["seeds"] == [0, 1] and manifest["scenarios"][0]["sha256"]
    import pymunk

    assert manifest["software"]["pymunk"] == pymunk.version  # what made the bits
    assert manifest["scenarios"][0]["sensor"]["noise"]["detector"]["fp_rate"] == 0.3
    # Different seeds make different sequences.
    a = t1["labels/labels_2d_stitched/tiny-walkway_0000.json"]
    assert a != t1["labels/labels_2d_stitched/tiny-walkway_0001.json"]
    # The dataset reads back with the JRDB reader, both kinds of boxes.
    assert (
        len(load_jrdb(one, box_source="gt"))
        == len(load_jrdb(one, box_source="detections"))
        == 2 * 3
    )
    # An interrupted run: one sequence's label file missing and a stale temporary -> resume.
    (one / "labels/labels_2d_stitched/tiny-walkway_0001.json").unlink()
    (one / "labels/labels_2d_stitched/.x.json.abc.tmp").write_text("half")
    r3 = generate([scenario], [0, 1, 2], one, workers=1, progress=False)
    assert r3["made"] == ["tiny-walkway_0001", "tiny-walkway_0002"] and r3["skipped"] == [
        "tiny-walkway_0000"
    ]
    t3 = _tree(one)
    for k, v in t1.items():
        if k != "manifest.json":
            assert t3[k] == v
    assert not [k for k in t3 if k.endswith(".tmp")]
    assert json.loads(t3["manifest.json"])["seeds"] == [0, 1, 2]


def test_a_resumed_run_redoes_a_file_cut_short_or_changed(scenario, tmp_path):
    """A sequence is skipped only when its files have the size and SHA-256 the manifest
    recorded; a truncated columns file, or one changed in place, is made again."""
    out = tmp_path / "d"
    generate([scenario], [0, 1], out, workers=1, progress=False)
    whole = _tree(out)
    entry = json.loads(whole["manifest.json"])["sequences"][0]
    cols = "columns/tiny-walkway_0000.npz"
    assert entry["files"][cols]["bytes"] == len(whole[cols])
    (out / cols).write_bytes(whole[cols][: len(whole[cols]) // 2])  # cut short
    label = "labels/labels_2d_stitched/tiny-walkway_0001.json"
    (out / label).write_bytes(whole[label].replace(b"pedestrian", b"pedestrain"))  # same size
    r = generate([scenario], [0, 1], out, workers=1, progress=False)
    assert r["made"] == ["tiny-walkway_0000", "tiny-walkway_0001"] and r["skipped"] == []
    assert _tree(out) == whole
    r = generate([scenario], [0, 1], out, workers=1, progress=False)
    assert r["made"] == [] and len(r["skipped"]) == 2


def test_windows_without_the_windows_format_is_refused(scenario, tmp_path, capsys):
    out = tmp_path / "d"
    argv = ["generate", str(scenario), "--windows", "camera", "--out", str(out), "--no-progress"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--windows camera" in err[0] and "--formats" in err[0]
    assert not out.exists()
    argv[argv.index("camera")] = "both"
    assert main([*argv, "--formats", "windows"]) == 0
    assert sorted(p.name for p in (out / "windows").iterdir()) == ["camera", "world"]


def test_other_settings_are_refused(scenario, tmp_path):
    out = tmp_path / "d"
    generate([scenario], [0], out, progress=False, formats=("mot",))
    with pytest.raises(GenerateError, match="other settings"):
        generate([scenario], [0], out, progress=False, noise="harsh", formats=("mot",))
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("")
    with pytest.raises(GenerateError, match="not empty"):
        generate([scenario], [0], tmp_path / "full", progress=False)


def test_jobs_carry_the_parsed_scenario_and_sensor_to_the_workers(scenario, tmp_path):
    import pickle

    src = load_source(scenario, noise="harsh")
    job = Job(
        scenario=src.scenario,
        sensor=src.sensor,
        seed=2,
        sequence="tiny-walkway_0002",
        out=str(tmp_path / "o"),
        formats=("mot",),
        duration=2.0,
    )
    scenario.unlink()  # a worker neither reads nor parses the scenario file
    assert run_job(pickle.loads(pickle.dumps(job))) == "tiny-walkway_0002"
    tracks = tmp_path / "o" / "mot" / "tracks" / "tiny-walkway_0002.txt"
    rec = simulate_and_sense(src.scenario, 2, 2.0, sensor=src.sensor).recording
    assert rec.config.noise.name == "harsh+custom" and rec.config.noise.detector.fp_rate == 0.3
    assert tracks.is_file() and len(tracks.read_text().splitlines()) == len(rec.detections)
