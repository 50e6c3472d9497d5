"""JRDB-Act label/detection files: writers, reader, windows, filters, splits and errors."""

import json
from pathlib import Path

import numpy as np
import pytest

from groupdet.datasets.jrdb import (
    IMAGE_SIZE,
    TEST_SEQUENCES,
    TRAIN_SEQUENCES,
    VAL_SEQUENCES,
    JRDBDetection,
    JRDBPerson,
    detection_path,
    label_path,
    load_jrdb,
    read_jrdb_detections,
    read_jrdb_labels,
    write_jrdb_detections,
    write_jrdb_labels,
)
from groupdet.errors import DataError


def person(pid, box, cluster, no_eval=False, stat=1):
    """A label entry written by hand in the layout of jrdb-act.md."""
    return {
        "label_id": f"pedestrian:{pid}",
        "box": list(box),
        "attributes": {"occlusion": "Mostly_visible", "truncated": "false", "no_eval": no_eval},
        "social_group": {"cluster_ID": cluster, "cluster_stat": stat},
        "action_label": {"walking": 1},
        "social_activity": {"walking": 1},
    }


def write_json(path: Path, doc) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc))
    return path


def hand_sequence(n_frames=46):
    """Frames 0..n_frames-1. Person 1 and 2 walk together (cluster 5); 2 is unlabelled at
    frames 20-25; 3 alone (cluster 9) from frame 10; 4 is no_eval; 5 crosses the seam; 6 at
    the top border (y < 0); 7 has cluster_stat 3 in the group of 1 and 2."""
    labels = {}
    for f in range(n_frames):
        ppl = [person(1, (100 + f, 200, 40, 100), 5)]
        if not 20 <= f <= 25:
            ppl.append(person(2, (150 + f, 200, 40, 100), 5))
        if f >= 10:
            ppl.append(person(3, (1000, 210, 30, 90), 9))
        ppl.append(person(4, (2000, 200, 40, 100), 11, no_eval=True))
        ppl.append(person(5, (3740, 200, 40, 100), 12))
        ppl.append(person(6, (500, -5, 40, 100), 13))
        ppl.append(person(7, (60 + f, 200, 40, 100), 5, stat=3))
        labels[f"{f:06d}.jpg"] = ppl
    return {"labels": labels}


def test_writer_writes_the_documented_layout(tmp_path):
    p = tmp_path / "seq.json"
    rec = JRDBPerson(
        label_id=3, box_xywh=(1.5, 2, 30, 60), occlusion="Mostly_visible", truncated=False, no_eval=False,
        cluster_id=5, cluster_stat=1, action_label={"walking": 1}, social_activity={"walking": 1},
    )  # fmt: skip
    write_jrdb_labels(p, {7: [rec], 0: [person(4, (10, 20, 30, 40), 2, no_eval=True)]})
    doc = json.loads(p.read_text())
    assert list(doc["labels"]) == ["000000.jpg", "000007.jpg"]
    assert doc["labels"]["000007.jpg"] == [person(3, (1.5, 2, 30, 60), 5)]
    assert doc["labels"]["000000.jpg"] == [person(4, (10, 20, 30, 40), 2, no_eval=True)]
    assert read_jrdb_labels(p) == {0: [JRDBPerson(4, (10, 20, 30, 40), "Mostly_visible", False, True, 2, 1,
                                                  {"walking": 1}, {"walking": 1})], 7: [rec]}  # fmt: skip
    d = tmp_path / "det.json"
    write_jrdb_detections(d, {15: [JRDBDetection(8, (1, 2, 3, 4), 0.75)]})
    assert json.loads(d.read_text()) == {
        "detections": {"000015.jpg": [{"box": [1, 2, 3, 4], "score": 0.75, "label_id": "person:8"}]}
    }
    assert read_jrdb_detections(d) == {15: [JRDBDetection(8, (1.0, 2.0, 3.0, 4.0), 0.75)]}
    assert not list(tmp_path.glob(".*tmp"))  # atomic: no temp files left


def test_writer_rejects_bad_entries_and_keeps_the_old_file(tmp_path):
    p = tmp_path / "seq.json"
    write_jrdb_labels(p, {0: []})
    before = p.read_text()
    with pytest.raises(DataError, match="field 'box'"):
        write_jrdb_labels(p, {0: [JRDBPerson(1, (0, 0, float("nan"), 1))]})
    assert p.read_text() == before


def test_windows_filters_and_gaps(tmp_path):
    write_json(label_path(tmp_path, "hand-0"), hand_sequence())
    samples = load_jrdb(tmp_path)
    assert [s.window.key_frame for s in samples] == [15, 30, 45]
    s15, s30, s45 = samples
    w = s15.window
    assert w.frames.tolist() == list(range(-15, 16, 2)) and w.T == 16
    # Nodes: 1, 2, 3, 7 (4 no_eval, 5 across the seam, 6 above the image are not GT).
    assert w.person_ids.tolist() == [1, 2, 3, 7]
    assert w.source == "jrdb" and w.sequence == "hand-0" and w.units == "pixels"
    assert w.wrap and w.image_size == (3760.0, 480.0) and w.fps == 15.0
    # Frames before 0 absent; person 3 from frame 10.
    assert w.present[0].tolist() == [f >= 0 for f in w.frames]
    assert w.present[2].tolist() == [f >= 10 for f in w.frames]
    np.testing.assert_array_equal(w.boxes[0, -1], [115, 200, 155, 300])
    assert w.groups[0] == w.groups[1] == w.groups[3] != w.groups[2]
    # A gap: 2 unlabelled at frames 20-25 (window frames 21, 23, 25 of key frame 30).
    w30 = s30.window
    assert w30.frames.tolist() == list(range(0, 31, 2))
    assert w30.present[1].tolist() == [not 20 <= f <= 25 for f in w30.frames]
    assert s45.window.frames.tolist() == list(range(15, 46, 2))
    # gt = the key-frame boxes of the window.
    assert s15.gt.person_ids.tolist() == [1, 2, 3, 7]
    np.testing.assert_array_equal(s15.gt.boxes, w.key_boxes)
    np.testing.assert_array_equal(s15.gt.scores, 1)
    # cluster_stat threshold: the authors drop 3.
    w2 = load_jrdb(tmp_path, max_cluster_stat=2)[0].window
    assert w2.person_ids.tolist() == [1, 2, 3]
    # window parameters
    s = load_jrdb(tmp_path, window_frames=3, stride=5, key_every=20)
    assert [x.window.key_frame for x in s] == [20, 40]
    assert s[0].window.frames.tolist() == [10, 15, 20]


def test_seam_box_in_input_tracks(tmp_path):
    # Person 8 crosses the seam at frames 0-14 and is fully inside at the key frame 15.
    labels = {}
    for f in range(16):
        x = 3750 if f < 15 else 3700
        labels[f"{f:06d}.jpg"] = [person(8, (x, 100, 40, 80), 1)]
    write_json(label_path(tmp_path, "seam"), {"labels": labels})
    (s,) = load_jrdb(tmp_path)
    w = s.window
    assert w.person_ids.tolist() == [8]
    assert w.present[0].tolist() == [f >= 0 for f in w.frames]
    # Kept unclipped: x2 beyond the 3760 px width, a valid box on the wrapping panorama.
    np.testing.assert_array_equal(w.boxes[0, -2], [3750, 100, 3790, 180])
    np.testing.assert_array_equal(w.boxes[0, -1], [3700, 100, 3740, 180])


def test_detections_as_input(tmp_path):
    write_json(label_path(tmp_path, "hand-0"), hand_sequence(16))
    dets = {}
    for f in range(16):
        dets[f"{f:06d}.jpg"] = [
            {"box": [101 + f, 201, 40, 100], "score": 0.9, "label_id": "person:40"},
            {"box": [3745, 200, 40, 100], "score": 0.3 + 0.01 * f, "label_id": "person:41"},
        ]
        if f % 2:
            dets[f"{f:06d}.jpg"].append({"box": [500, 200, 40, 100], "score": 0.5, "label_id": "person:42"})
    write_json(detection_path(tmp_path, "hand-0"), {"detections": dets})
    (s,) = load_jrdb(tmp_path, box_source="detections")
    w = s.window
    assert w.person_ids.tolist() == [40, 41, 42]
    np.testing.assert_array_equal(w.groups, -1)
    np.testing.assert_allclose(w.key_scores, [0.9, 0.45, 0.5])
    assert w.present[2].tolist() == [f >= 0 for f in w.frames]  # odd frames only: all window frames
    np.testing.assert_array_equal(w.boxes[1, -1], [3745, 200, 3785, 300])
    # gt is the filtered ground truth of the key frame.
    assert s.gt.person_ids.tolist() == [1, 2, 3, 7]
    assert s.gt.groups[0] == s.gt.groups[1] == s.gt.groups[3] != s.gt.groups[2]
    with pytest.raises(DataError, match="detection file not found"):
        write_json(label_path(tmp_path, "hand-1"), hand_sequence(16))
        load_jrdb(tmp_path, box_source="detections")


def test_both_label_layouts(tmp_path):
    old = label_path(tmp_path, "a-seq")
    new = label_path(tmp_path, "b-seq", layout="labels_2d_activity_social_stitched")
    assert new.parent.name == "labels_2d_activity_social_stitched"
    write_json(old, hand_sequence(16))
    write_json(new, hand_sequence(31))
    samples = load_jrdb(tmp_path)
    assert [(s.window.sequence, s.window.key_frame) for s in samples] == [("a-seq", 15), ("b-seq", 15), ("b-seq", 30)]
    # Both present for one sequence: the activity_social file is read.
    write_json(label_path(tmp_path, "b-seq"), hand_sequence(16))
    assert len(load_jrdb(tmp_path)) == 3


def test_official_root_and_splits(tmp_path):
    tiny = {"labels": {"000015.jpg": [person(1, (10, 10, 20, 40), 0)]}}
    train_dir = tmp_path / "train_dataset_with_activity"
    for name in TRAIN_SEQUENCES + VAL_SEQUENCES:
        write_json(label_path(train_dir, name, "labels_2d_activity_social_stitched"), tiny)
    assert (len(TRAIN_SEQUENCES), len(VAL_SEQUENCES), len(TEST_SEQUENCES)) == (20, 7, 27)
    val = load_jrdb(tmp_path, split="val")
    assert [s.window.sequence for s in val] == sorted(VAL_SEQUENCES)
    train = load_jrdb(tmp_path, split="train")
    assert [s.window.sequence for s in train] == sorted(TRAIN_SEQUENCES)
    assert len(load_jrdb(tmp_path)) == 27  # "all": every sequence found
    with pytest.raises(DataError, match="not a JRDB-Act root.*test_dataset_without_labels"):
        load_jrdb(tmp_path, split="test")
    (tmp_path / "test_dataset_without_labels").mkdir()
    with pytest.raises(DataError, match="split 'test': 27 of 27 sequences have no label file"):
        load_jrdb(tmp_path, split="test")
    # A split folder given directly works as a root with labels/.
    assert len(load_jrdb(train_dir, split="val")) == 7
    label_path(train_dir, VAL_SEQUENCES[0], "labels_2d_activity_social_stitched").unlink()
    with pytest.raises(DataError, match=f"split 'val': 1 of 7 .*{VAL_SEQUENCES[0]}.json"):
        load_jrdb(tmp_path, split="val")
    (tmp_path / "empty" / "labels").mkdir(parents=True)
    with pytest.raises(DataError, match="no label files"):
        load_jrdb(tmp_path / "empty")
    with pytest.raises(DataError, match="not a folder"):
        load_jrdb(tmp_path / "nowhere")


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda e: e.__setitem__("box", [1, 2, 3]), r"entry 1: field 'box': expected a list of 4 numbers"),
        (lambda e: e.__setitem__("box", [1, 2, "3", 4]), r"entry 1: field 'box': expected a list of 4 numbers"),
        (lambda e: e.__setitem__("box", [1, 2, float("nan"), 4]), r"entry 1: field 'box': expected 4 finite numbers"),
        (lambda e: e.__setitem__("label_id", "pedestrian:x"), r"entry 1: field 'label_id': expected .*pedestrian:<non-negative int>"),
        (lambda e: e.__setitem__("label_id", 3), r"entry 1: field 'label_id'"),
        (lambda e: e.__setitem__("label_id", "pedestrian:1"), r"entry 1: field 'label_id': expected a track id unique in the frame \(also entry 0\)"),
        (lambda e: e.pop("social_group"), r"entry 1: field 'social_group': expected present"),
        (lambda e: e["attributes"].__setitem__("no_eval", "maybe"), r"entry 1: field 'attributes.no_eval'"),
        (lambda e: e["social_group"].__setitem__("cluster_ID", 1.5), r"entry 1: field 'social_group.cluster_ID': expected an integer"),
    ],
)  # fmt: skip
def test_malformed_label_entries(tmp_path, mutate, match):
    doc = hand_sequence(16)
    mutate(doc["labels"]["000012.jpg"][1])
    p = write_json(label_path(tmp_path, "bad"), doc)
    with pytest.raises(DataError, match=match) as exc:
        load_jrdb(tmp_path)
    assert str(exc.value).startswith(f"{p}: frame 000012.jpg, entry 1: ")


def test_malformed_files(tmp_path):
    p = label_path(tmp_path, "bad")
    p.parent.mkdir(parents=True)
    p.write_text('{"labels": {\n  "000000.jpg": [,]}}')
    with pytest.raises(DataError, match=rf"{p}: invalid JSON at line 2, column 18"):
        read_jrdb_labels(p)
    write_json(p, {"frames": {}})
    with pytest.raises(DataError, match=r'expected a JSON object with a "labels" key'):
        load_jrdb(tmp_path)
    write_json(p, {"labels": {"frame12.png": []}})
    with pytest.raises(DataError, match=r"frame key 'frame12.png': expected a frame name like \"000123.jpg\""):
        read_jrdb_labels(p)
    write_json(p, {"labels": {"000001.jpg": {}}})
    with pytest.raises(DataError, match=r"frame 000001.jpg: expected a list of people"):
        read_jrdb_labels(p)
    d = write_json(tmp_path / "det.json", {"detections": {"000003.jpg": [{"box": [1, 2, 3, 4], "score": 1.5, "label_id": "person:1"}]}})
    with pytest.raises(DataError, match=r"frame 000003.jpg, entry 0: field 'score': expected a number in \[0, 1\], got 1.5"):
        read_jrdb_detections(d)
    write_json(d, {"detections": {"000003.jpg": [{"box": [1, 2, 3, 4], "score": 0.5}]}})
    with pytest.raises(DataError, match=r"field 'label_id': expected present"):
        read_jrdb_detections(d)


def test_round_trip_of_records(tmp_path):
    rng = np.random.default_rng(3)
    frames = {}
    for f in range(0, 31):
        frames[f] = [
            JRDBPerson(
                label_id=int(i), box_xywh=tuple(float(v) for v in rng.uniform(1, 400, 4)),
                occlusion=["Fully_visible", "Severely_occluded"][i % 2], truncated=bool(i % 3 == 0),
                no_eval=bool(i == 4), cluster_id=int(i // 2), cluster_stat=int(rng.integers(0, 4)),
            )
            for i in range(6)
        ]  # fmt: skip
    p = label_path(tmp_path, "rt")
    write_jrdb_labels(p, frames)
    assert read_jrdb_labels(p) == frames
    samples = load_jrdb(tmp_path)
    assert [s.window.key_frame for s in samples] == [15, 30]
    assert samples[0].window.person_ids.tolist() == [0, 1, 2, 3, 5]
    np.testing.assert_array_equal(samples[0].window.groups, [0, 0, 1, 1, 2])
    x, y, w, h = frames[15][5].box_xywh
    np.testing.assert_allclose(samples[0].window.boxes[4, -1], [x, y, x + w, y + h], rtol=1e-6)
    assert IMAGE_SIZE == (3760, 480)
