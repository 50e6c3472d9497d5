"""Dataset files from sensed sequences: JRDB-Act label content, MOTChallenge rows, determinism."""

from __future__ import annotations

import json

import numpy as np
import pytest
from sensor_crowd import walking_crowd

from groupdet.datasets.jrdb import label_path, read_jrdb_labels
from simcrowd.datasets.dataset import mot_rows, sequence_files, write_sequence
from simcrowd.sensors import sense, sensor_config_from_dict, sensor_rng


@pytest.fixture(scope="module")
def recording():
    return sense(
        walking_crowd(91, seed=0, units=8),
        sensor_config_from_dict({"noise": "jrdb-like"}),
        sensor_rng(4),
        "walk_0001",
    )


def test_label_file_content(recording, tmp_path):
    write_sequence(recording, tmp_path, formats=("jrdb",))
    path = label_path(tmp_path, "walk_0001")
    assert path == tmp_path / "labels" / "labels_2d_stitched" / "walk_0001.json"
    doc = json.loads(path.read_text())
    assert sorted(doc["labels"]) == [f"{f:06d}.jpg" for f in range(91)]  # every frame, 15 fps
    labels = read_jrdb_labels(path)
    gt = recording.gt
    people = [p for f in sorted(labels) for p in labels[f]]
    assert len(people) == len(gt)
    occl = [p.occlusion for p in people]
    assert {"Fully_visible", "Fully_occluded"} <= set(occl)
    assert all(p.no_eval == (p.occlusion == "Fully_occluded") for p in people)
    # A box across the seam keeps x + w > 3760, as JRDB labels do.
    seam = gt.boxes[:, 2] > 3760
    assert seam.any()
    assert any(p.box_xywh[0] + p.box_xywh[2] > 3760 for p in people)
    # People of one simulated group share a cluster id; people alone have their own.
    by_cluster: dict[int, set[int]] = {}
    for p, g in zip(people, gt.group.tolist()):
        by_cluster.setdefault(p.cluster_id, set()).add(g)
    assert all(len(v) == 1 for v in by_cluster.values())
    lone = {p.cluster_id for p, g in zip(people, gt.group.tolist()) if g < 0}
    assert len(lone) == len({p.label_id for p, g in zip(people, gt.group.tolist()) if g < 0})


def test_mot_rows_hand_checked(tmp_path):
    text = mot_rows(
        np.array([0, 4]),
        np.array([3, 7]),
        np.array([[10.0, 20.0, 30.5, 60.0], [0.0, 1.0, 2.0, 3.0]]),
        np.array([1.0, 0.25]),
    )
    assert (
        text
        == "1,3,10.00,20.00,20.50,40.00,1.0000,-1,-1,-1\n5,7,0.00,1.00,2.00,2.00,0.2500,-1,-1,-1\n"
    )


def test_write_sequence_files_and_determinism(recording, tmp_path):
    a = write_sequence(recording, tmp_path / "a")
    b = write_sequence(recording, tmp_path / "b")
    assert [p.relative_to(tmp_path / "a") for p in a] == [p.relative_to(tmp_path / "b") for p in b]
    assert a == sequence_files(tmp_path / "a", "walk_0001")
    for x, y in zip(a, b):
        assert x.read_bytes() == y.read_bytes()
    tracks = (tmp_path / "a" / "mot" / "tracks" / "walk_0001.txt").read_text().splitlines()
    assert len(tracks) == len(recording.detections)
    assert not list((tmp_path / "a").rglob("*.tmp"))


def test_compact_default_gives_the_samples_of_the_json_of_every_frame(recording, tmp_path):
    """jrdb-keyframes + columns (the default of simcrowd generate) read back as the JSON of
    every frame does, and its JSON files are the key-frame lines of those files."""
    from same_samples import assert_same_samples

    from groupdet.datasets.jrdb import (
        columns_path,
        detection_path,
        file_sha256,
        load_jrdb,
        read_jrdb_columns,
    )

    full, compact, both = tmp_path / "full", tmp_path / "compact", tmp_path / "both"
    write_sequence(recording, full, formats=("jrdb",))
    paths = write_sequence(recording, compact, formats=("jrdb-keyframes", "columns"))
    write_sequence(recording, both, formats=("jrdb", "columns"))
    assert [p.relative_to(compact).as_posix() for p in paths] == [
        "detections/detections_2d_stitched/walk_0001.json",
        "columns/walk_0001.npz",
        "labels/labels_2d_stitched/walk_0001.json",
    ]
    for box_source in ("gt", "detections"):
        ref = load_jrdb(full, box_source=box_source)
        assert len(ref) == 6 and sum(s.window.n for s in ref) > 10
        assert_same_samples(load_jrdb(compact, box_source=box_source), ref)
        assert_same_samples(load_jrdb(both, box_source=box_source), ref)
    for path in (label_path, detection_path):
        full_lines = path(full, "walk_0001").read_text().splitlines()
        key_lines = path(compact, "walk_0001").read_text().splitlines()
        keys = [f"{f:06d}.jpg" for f in range(15, 91, 15)]
        assert [line[1:11] for line in key_lines[1:-1]] == keys
        assert [x.rstrip(",") for x in key_lines[1:-1]] == [
            x.rstrip(",") for x in full_lines[1:-1] if x[1:11] in keys
        ]
        assert path(both, "walk_0001").read_bytes() == path(full, "walk_0001").read_bytes()
    cols = read_jrdb_columns(columns_path(compact, "walk_0001"))
    assert cols.label_sha256 == file_sha256(label_path(compact, "walk_0001"))
    assert cols.detection_sha256 == file_sha256(detection_path(compact, "walk_0001"))
    assert len(cols.labels) == len(recording.gt) and len(cols.detections) == len(
        recording.detections
    )
    size = {
        d.name: sum(p.stat().st_size for p in d.rglob("*") if p.is_file()) for d in (full, compact)
    }
    assert size["compact"] < size["full"] / 4


@pytest.mark.parametrize("formats, match", [
    (("jrdb-keyframes",), "jrdb-keyframes needs columns"),
    (("columns", "mot"), "columns are written next to the JRDB files"),
    (("jrdb", "jrdb-keyframes", "columns"), "choose one"),
    (("json",), "expected some of"),
])  # fmt: skip
def test_formats_that_do_not_go_together(recording, tmp_path, formats, match):
    with pytest.raises(ValueError, match=match):
        write_sequence(recording, tmp_path, formats=formats)
    assert not any(tmp_path.iterdir())


def test_generate_refuses_key_frames_without_columns_before_any_work(tmp_path, capsys):
    from simcrowd.cli import main

    out = tmp_path / "o"
    assert (
        main(
            [
                "generate",
                "campus",
                "--formats",
                "jrdb-keyframes",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--formats jrdb-keyframes: jrdb-keyframes needs columns" in err
    assert not out.exists()
