"""JRDB-Act label/detection files: reader, windows, GT filters, the in-memory builder, splits and errors."""

import json
from pathlib import Path

import numpy as np
import pytest
from jrdb_entries import label_entry as person

from groupdet.datasets.jrdb import (
    IMAGE_SIZE,
    TEST_SEQUENCES,
    TRAIN_SEQUENCES,
    VAL_SEQUENCES,
    BoxRows,
    detection_path,
    gt_mask,
    inside_image,
    label_path,
    load_jrdb,
    read_jrdb_detections,
    read_jrdb_labels,
    window_samples,
)
from groupdet.errors import DataError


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
            dets[f"{f:06d}.jpg"].append(
                {"box": [500, 200, 40, 100], "score": 0.5, "label_id": "person:42"}
            )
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
    assert [(s.window.sequence, s.window.key_frame) for s in samples] == [
        ("a-seq", 15),
        ("b-seq", 15),
        ("b-seq", 30),
    ]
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
    with pytest.raises(
        DataError, match=r"frame key 'frame12.png': expected a frame name like \"000123.jpg\""
    ):
        read_jrdb_labels(p)
    write_json(p, {"labels": {"000001.jpg": {}}})
    with pytest.raises(DataError, match=r"frame 000001.jpg: expected a list of people"):
        read_jrdb_labels(p)
    d = write_json(
        tmp_path / "det.json",
        {
            "detections": {
                "000003.jpg": [{"box": [1, 2, 3, 4], "score": 1.5, "label_id": "person:1"}]
            }
        },
    )
    with pytest.raises(
        DataError,
        match=r"frame 000003.jpg, entry 0: field 'score': expected a number in \[0, 1\], got 1.5",
    ):
        read_jrdb_detections(d)
    write_json(d, {"detections": {"000003.jpg": [{"box": [1, 2, 3, 4], "score": 0.5}]}})
    with pytest.raises(DataError, match=r"field 'label_id': expected present"):
        read_jrdb_detections(d)


# ----------------------------------------------------------------------------- in memory
def _rows_of(doc, top_key, shuffle_seed):
    """BoxRows straight from a JSON document (not through the reader), rows shuffled."""
    rows = []
    for key, entries in doc[top_key].items():
        for e in entries:
            x, y, w, h = e["box"]
            rows.append((int(key[:6]), int(e["label_id"].split(":")[1]), [x, y, x + w, y + h], e.get("score", 1.0),
                         e.get("social_group", {}).get("cluster_ID", -1), e.get("attributes", {}).get("no_eval", False),
                         e.get("social_group", {}).get("cluster_stat", 0)))  # fmt: skip
    rows = [rows[i] for i in np.random.default_rng(shuffle_seed).permutation(len(rows))]
    f, i, b, s, g, ne, cs = zip(*rows)
    return BoxRows(
        frame=f,
        ids=i,
        boxes=np.array(b, np.float64),
        scores=s,
        groups=g,
        no_eval=ne,
        cluster_stat=cs,
    )


def _same_samples(a, b):
    assert [s.window.key_frame for s in a] == [s.window.key_frame for s in b] and a
    for x, y in zip(a, b):
        for name in ("person_ids", "frames", "present", "boxes", "scores", "groups"):
            np.testing.assert_array_equal(
                getattr(x.window, name), getattr(y.window, name), err_msg=name
            )
        for name in ("boxes", "groups", "person_ids", "scores"):
            np.testing.assert_array_equal(
                getattr(x.gt, name), getattr(y.gt, name), err_msg=f"gt.{name}"
            )
        assert (x.window.image_size, x.window.wrap, x.window.fps, x.window.source, x.window.sequence) == (
            y.window.image_size, y.window.wrap, y.window.fps, y.window.source, y.window.sequence)  # fmt: skip


@pytest.mark.parametrize("box_source", ["gt", "detections"])
@pytest.mark.parametrize("max_cluster_stat", [None, 2])
def test_in_memory_builder_gives_the_file_readers_samples(tmp_path, box_source, max_cluster_stat):
    doc = hand_sequence()
    dets = {
        f"{f:06d}.jpg": [{"box": [101 + f, 201, 40, 100], "score": 0.9, "label_id": "person:40"}]
        + ([{"box": [3745, 200, 40, 100], "score": 0.5, "label_id": "person:41"}] if f % 4 else [])
        for f in range(46)
    }
    write_json(label_path(tmp_path, "hand-0"), doc)
    write_json(detection_path(tmp_path, "hand-0"), {"detections": dets})
    from_files = load_jrdb(tmp_path, box_source=box_source, max_cluster_stat=max_cluster_stat)
    in_memory = window_samples(
        "hand-0", _rows_of(doc, "labels", 0), _rows_of({"detections": dets}, "detections", 1), last_frame=45,
        box_source=box_source, max_cluster_stat=max_cluster_stat,
    )  # fmt: skip
    _same_samples(in_memory, from_files)
    assert sum(s.window.n for s in in_memory) >= 6


def _filter_rows():
    """Key frame 15: people 1..9, each dropped by one filter or kept."""
    W, H = IMAGE_SIZE
    boxes = {
        1: [100, 100, 140, 200],  # kept
        2: [200, 100, 240, 200],  # no_eval
        3: [-1, 100, 39, 200],  # x1 < 0
        4: [3740, 100, 3780, 200],  # x2 > W (across the seam)
        5: [300, -1, 340, 99],  # y1 < 0
        6: [400, 400, 440, H + 0.5],  # y2 > H
        7: [500, 100, 600, 200],  # cluster_stat 3
        8: [0, 0, W, H],  # kept: exactly the image
        9: [700, 100, 740, 200],  # kept: cluster_stat 2
    }
    ids = list(boxes)
    return BoxRows(
        frame=[15] * len(ids),
        ids=ids,
        boxes=np.array([boxes[i] for i in ids], np.float64),
        groups=[1, 1, 2, 2, 3, 3, 1, 4, 1],
        no_eval=[i == 2 for i in ids],
        cluster_stat=[3 if i == 7 else 2 if i == 9 else 0 for i in ids],
    )


def test_gt_filters_each_drop_their_people():
    rows = _filter_rows()
    assert rows.ids[gt_mask(rows)].tolist() == [1, 7, 8, 9]
    assert rows.ids[gt_mask(rows, max_cluster_stat=2)].tolist() == [1, 8, 9]
    assert rows.ids[gt_mask(rows, max_cluster_stat=3)].tolist() == [1, 7, 8, 9]
    assert rows.ids[inside_image(rows.boxes)].tolist() == [1, 2, 7, 8, 9]
    # A smaller image: only what fits in 450 x 480 stays inside.
    assert rows.ids[inside_image(rows.boxes, (450, 480))].tolist() == [1, 2]
    # Zero width or height is never inside.
    assert not inside_image(np.array([[10, 10, 10, 20], [10, 10, 20, 10]], float)).any()
    (s,) = window_samples("f", rows, last_frame=15, max_cluster_stat=2)
    assert s.gt.person_ids.tolist() == s.window.person_ids.tolist() == [1, 8, 9]
    np.testing.assert_array_equal(s.gt.groups, [0, 1, 0])
    # With detections as input, the gt is filtered the same way.
    dets = BoxRows(
        frame=[15, 15],
        ids=[30, 31],
        boxes=np.array([[5, 5, 50, 50], [3700, 5, 3800, 50]], float),
        scores=[0.5, 0.25],
    )
    (d,) = window_samples("f", rows, dets, last_frame=15, box_source="detections")
    assert d.gt.person_ids.tolist() == [1, 7, 8, 9]
    assert d.window.person_ids.tolist() == [30, 31] and d.window.key_scores.tolist() == [0.5, 0.25]
    np.testing.assert_array_equal(d.window.groups, -1)


def test_label_detections_and_builder_errors():
    rows = _filter_rows()
    dets = BoxRows(
        frame=[14, 15, 15, 15, 15, 15], ids=[30, 30, 31, 32, 33, 34], boxes=np.array([[5, 5, 50, 50]] * 6, float),
        groups=[7, 7, -1, 4, -1, 4],
    )  # fmt: skip
    (d,) = window_samples(
        "f", rows, dets, last_frame=16, box_source="detections", label_detections=True
    )
    # Tracks 31 and 33 have no person behind them: a group each; the others keep theirs, renumbered.
    assert d.window.groups.tolist() == [0, 1, 2, 3, 2]
    (u,) = window_samples("f", rows, dets, last_frame=16, box_source="detections")
    assert u.window.groups.tolist() == [-1] * 5
    assert u.window.present[0, -2:].tolist() == [False, True]  # frame 14 is not a window frame
    with pytest.raises(ValueError, match="detections: needed"):
        window_samples("f", rows, last_frame=15, box_source="detections")
    twice = BoxRows(frame=[15, 15], ids=[1, 1], boxes=np.array([[0, 0, 1, 1]] * 2, float))
    with pytest.raises(ValueError, match="f: labels: id 1 has two boxes in frame 15"):
        window_samples("f", twice, last_frame=15)
    # Boxes without area are absent, not an error.
    flat = BoxRows(frame=[15, 15], ids=[1, 2], boxes=np.array([[0, 0, 0, 1], [0, 0, 1, 1]], float))
    assert window_samples("f", flat, last_frame=15)[0].window.person_ids.tolist() == [2]


def test_missing_sequences_of_an_interrupted_generation(tmp_path, capsys):
    from groupdet.cli import main
    from groupdet.datasets.jrdb import missing_sequences

    labels = tmp_path / "labels" / "labels_2d_stitched"
    labels.mkdir(parents=True)
    frames = {
        f"{f:06d}.jpg": [person(1, [10, 10, 20, 40], 1), person(2, [30, 10, 20, 40], 1)]
        for f in range(0, 31)
    }
    for name in ("a", "c"):
        (labels / f"{name}.json").write_text(json.dumps({"labels": frames}))
    assert missing_sequences(tmp_path) == ([], 0)  # no manifest: nothing to compare with
    (tmp_path / "manifest.json").write_text(
        json.dumps({"sequences": [{"name": n} for n in ("a", "b", "c", "d")]})
    )
    assert missing_sequences(tmp_path) == (["b", "d"], 4)
    assert (
        main(["eval", "--data", f"jrdb:{tmp_path}", "--model", "baseline:giou", "--no-progress"])
        == 0
    )
    err = capsys.readouterr().err
    assert "holds 2 of the 4 sequences its manifest.json lists (missing: b, d)" in err
    (tmp_path / "manifest.json").write_text(json.dumps({"sequences": "a"}))
    with pytest.raises(DataError, match="manifest.json: sequences: expected a list"):
        missing_sequences(tmp_path)
