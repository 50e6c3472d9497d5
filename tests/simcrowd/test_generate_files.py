"""Dataset files from sensed sequences: JRDB-Act label content, MOTChallenge rows, determinism."""

from __future__ import annotations

import json

import numpy as np
import pytest
from sensor_crowd import walking_crowd

from groupdet.datasets.jrdb import label_path, read_jrdb_labels
from simcrowd.dataset import mot_rows, sequence_files, write_sequence
from simcrowd.sensors import sense, sensor_config_from_dict, sensor_rng


@pytest.fixture(scope="module")
def recording():
    return sense(walking_crowd(91, seed=0, units=8), sensor_config_from_dict({"noise": "jrdb-like"}), sensor_rng(4), "walk_0001")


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
    text = mot_rows(np.array([0, 4]), np.array([3, 7]), np.array([[10.0, 20.0, 30.5, 60.0], [0.0, 1.0, 2.0, 3.0]]), np.array([1.0, 0.25]))
    assert text == "1,3,10.00,20.00,20.50,40.00,1.0000,-1,-1,-1\n5,7,0.00,1.00,2.00,2.00,0.2500,-1,-1,-1\n"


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
