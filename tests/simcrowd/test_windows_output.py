"""Windows files from the simulator: world windows identical to reading the ``simcrowd run``
export; camera windows identical to the in-process recording windows; ``simcrowd generate
--formats windows`` across workers, resume and manifest."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from same_samples import assert_same_samples

from groupdet.datasets.biwi import load_biwi
from groupdet.datasets.spec import load_samples
from groupdet.datasets.windows import load_windows
from simcrowd.cli import main
from simcrowd.crowd.simulation import Simulation
from simcrowd.datasets.generate import generate
from simcrowd.datasets.io import world_samples, write_run
from simcrowd.datasets.record import simulate_and_sense
from simcrowd.errors import GenerateError
from simcrowd.scenario import open_scenario
from simcrowd.sensors.windows import recording_samples


def _tree(root: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()
    }


@pytest.mark.parametrize("name, seed", [("plaza", 3), ("cafe", 11)])
def test_world_windows_are_what_load_biwi_reads_from_the_run_export(tmp_path, name, seed):
    sc = open_scenario(name)
    folder = tmp_path / f"{name}_{seed:04d}"
    write_run(folder, sc, seed=seed, duration=36)
    from_files = load_biwi(folder, mode="world")
    in_memory = world_samples(Simulation(sc, seed).frames(36), sc.fps, folder.name)
    assert len(from_files) > 5
    assert_same_samples(from_files, in_memory)


def test_generate_writes_world_and_camera_windows(tmp_path):
    out = tmp_path / "d"
    r = generate(
        ["campus"],
        [4],
        out,
        formats=("windows", "jrdb"),
        windows="both",
        duration=20,
        progress=False,
    )
    assert r["made"] == ["campus_0004"]
    world = load_windows(out / "windows" / "world" / "campus_0004.npz")
    camera = load_windows(out / "windows" / "camera" / "campus_0004.npz")
    sc = open_scenario("campus")
    run = simulate_and_sense(sc, 4, 20)
    assert_same_samples(world, world_samples(run.states, sc.fps, "campus_0004"))
    assert_same_samples(
        camera, recording_samples(run.recording, box_source="detections", label_detections=True)
    )
    assert world[0].window.units == "meters" and camera[0].window.units == "pixels"
    assert camera[0].window.labelled  # training data: every track carries a group label
    # The same camera windows read from the JRDB files have the ground truth, not the labels.
    assert [s.gt.key for s in load_samples(f"jrdb:{out}", box_source="detections")] == [
        s.gt.key for s in camera
    ]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["windows"] == ["world", "camera"] and "windows" in manifest["layout"]
    assert "randomize" not in manifest
    # The folder of one kind is a data spec.
    assert_same_samples(load_samples(f"windows:{out / 'windows' / 'world'}"), world)


def test_windows_one_and_two_workers_identical_resume_and_settings(tmp_path):
    args = dict(formats=("windows",), duration=16, progress=False, randomize=0.8)
    one, two = tmp_path / "one", tmp_path / "two"
    generate(["plaza", "queue"], [0, 1], one, workers=1, **args)
    generate(["plaza", "queue"], [0, 1], two, workers=2, **args)
    t1 = _tree(one)
    assert t1 == _tree(two) and len(t1) == 5  # manifest + 4 world windows files
    assert not (one / "labels").exists()  # world windows only: nothing sensed, nothing else written
    manifest = json.loads(t1["manifest.json"])
    assert manifest["randomize"] == 0.8 and manifest["windows"] == ["world"]
    drawn = {s["name"]: s["randomize"] for s in manifest["sequences"]}
    assert set(drawn) == {"plaza_0000", "plaza_0001", "queue_0000", "queue_0001"}
    assert drawn["plaza_0000"] != drawn["plaza_0001"] and drawn["plaza_0000"]["strength"] == 0.8
    # Resume: a missing windows file is made again, byte-identical; the rest is skipped.
    (one / "windows/world/queue_0001.npz").unlink()
    r = generate(["plaza", "queue"], [0, 1], one, workers=1, **args)
    assert r["made"] == ["queue_0001"] and len(r["skipped"]) == 3
    assert _tree(one) == t1
    # Another windows kind or strength is another dataset.
    with pytest.raises(GenerateError, match="other settings"):
        generate(["plaza", "queue"], [0, 1], one, **{**args, "randomize": 0.5})
    with pytest.raises(GenerateError, match="other settings"):
        generate(["plaza", "queue"], [0, 1], one, windows="both", **args)


def test_randomized_sequences_differ_from_plain_ones(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    generate(["plaza"], [2], a, formats=("windows",), duration=12, progress=False)
    generate(["plaza"], [2], b, formats=("windows",), duration=12, progress=False, randomize=1.0)
    assert (a / "windows/world/plaza_0002.npz").read_bytes() != (
        b / "windows/world/plaza_0002.npz"
    ).read_bytes()
    # Strength 0 is the scenario itself: the same bytes as no randomisation.
    c = tmp_path / "c"
    generate(["plaza"], [2], c, formats=("windows",), duration=12, progress=False, randomize=0.0)
    assert (a / "windows/world/plaza_0002.npz").read_bytes() == (
        c / "windows/world/plaza_0002.npz"
    ).read_bytes()


def test_command_line_options_and_errors(tmp_path, capsys):
    out = tmp_path / "cli"
    assert (
        main(
            [
                "generate",
                "queue",
                "--seeds",
                "1",
                "--duration",
                "8",
                "--formats",
                "windows",
                "--randomize",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["randomize"] == 1.0 and (out / "windows/world/queue_0001.npz").is_file()
    assert (
        main(
            [
                "generate",
                "queue",
                "--formats",
                "windows,json",
                "--out",
                str(tmp_path / "x"),
                "--no-progress",
            ]
        )
        == 2
    )
    assert (
        "--formats: expected some of ('jrdb', 'jrdb-keyframes', 'columns', 'mot', 'windows')"
        in capsys.readouterr().err
    )
    assert (
        main(
            [
                "generate",
                "queue",
                "--formats",
                "windows",
                "--randomize",
                "1.5",
                "--out",
                str(tmp_path / "y"),
                "--no-progress",
            ]
        )
        == 2
    )
    assert "--randomize: expected a strength in [0, 1], got 1.5" in capsys.readouterr().err
    shutil.rmtree(out)


def test_the_windows_hint_for_a_dataset_root_names_a_spec_that_loads(tmp_path):
    """``--data windows:ROOT`` of a generated dataset fails with a hint; the spec it prints
    loads (the dataset's columns/*.npz files are not windows files and are not suggested)."""
    import re

    from groupdet.errors import DataError

    out = tmp_path / "d"
    generate(
        ["campus"],
        [0],
        out,
        formats=("jrdb-keyframes", "columns", "windows"),
        windows="both",
        duration=6.0,
        progress=False,
    )
    for spec in (f"windows:{out}", f"windows:{out / 'windows'}"):
        with pytest.raises(DataError) as err:
            load_samples(spec)
        hint = re.search(r"\((windows:[^)]*)\)$", str(err.value))
        assert hint, str(err.value)
        assert "columns" not in str(err.value)
        assert len(load_samples(hint.group(1))) > 0, hint.group(1)
