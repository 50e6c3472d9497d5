"""Columns files: the JSON's exact numbers, the same samples as the JSON, stale files refused."""

import json
import zipfile

import numpy as np
import pytest
from same_samples import assert_same_samples

from groupdet.datasets.jrdb import (
    OCCLUSION_TAGS,
    DetectionTable,
    JRDBDetection,
    JRDBPerson,
    LabelTable,
    columns_path,
    detection_path,
    file_sha256,
    jrdb_detections_text,
    jrdb_labels_text,
    label_path,
    load_jrdb,
    read_jrdb_columns,
    read_jrdb_detections,
    read_jrdb_labels,
    text_sha256,
    write_jrdb_columns,
    write_jrdb_detections,
    write_jrdb_labels,
)
from groupdet.datasets.windows import write_npz
from groupdet.errors import DataError

#: Numbers whose 2-decimal text is a rounding tie or close to one, negative zeros, large ones.
AWKWARD = [
    0.125,
    0.375,
    1.005,
    2.675,
    1.115,
    -0.001,
    -0.0,
    0.0,
    1234.565,
    3759.995,
    5e7 + 0.005,
    123456.785,
    0.004999999,
]


def _people(seed=3, n_frames=61, n=12):
    rng = np.random.default_rng(seed)
    frames = {}
    for f in range(n_frames):
        people = []
        for i in rng.permutation(n)[
            : int(rng.integers(0, n + 1))
        ].tolist():  # any order within a frame
            box = rng.uniform(
                [-20, 0, -2, -2], [3740, 250, 120, 220]
            )  # a few sizes <= 0: read, then absent
            if rng.uniform() < 0.3:
                box[int(rng.integers(0, 4))] = AWKWARD[int(rng.integers(0, len(AWKWARD)))]
            people.append(JRDBPerson(
                label_id=int(i), box_xywh=tuple(float(v) for v in box), occlusion=OCCLUSION_TAGS[i % 4],
                truncated=bool(i % 3 == 0), no_eval=bool(rng.uniform() < 0.1), cluster_id=int(i // 2 + 10 * (f > 30)),
                cluster_stat=int(rng.integers(0, 4)), action_label={"walking": int(i % 2), "talking": 2} if i % 2 else {},
                social_activity={"chatting": int(f % 3)} if i % 3 else {},
            ))  # fmt: skip
        frames[f] = people
    return frames


def _detections(seed=5, n_frames=61, n=6):
    rng = np.random.default_rng(seed)
    dets = {}
    for f in range(n_frames):
        dets[f] = [
            JRDBDetection(int(i), tuple(float(v) for v in rng.uniform(-5, 3700, 2)) + tuple(float(v) for v in rng.uniform(1, 200, 2)),
                          float(AWKWARD[0] if i == 0 else rng.uniform()))
            for i in range(n) if rng.uniform() < 0.8
        ]  # fmt: skip
    return dets


@pytest.mark.parametrize("box_decimals, score_decimals", [(2, 4), (1, 3), (None, None)])
def test_columns_hold_exactly_the_numbers_of_the_json(tmp_path, box_decimals, score_decimals):
    labels = LabelTable.from_people(_people())
    dets = DetectionTable.from_detections(_detections())
    lp, dp, cp = tmp_path / "l.json", tmp_path / "d.json", tmp_path / "c.npz"
    write_jrdb_labels(lp, labels, box_decimals)
    write_jrdb_detections(dp, dets, box_decimals, score_decimals)
    write_jrdb_columns(
        cp,
        labels,
        dets,
        box_decimals=box_decimals,
        score_decimals=score_decimals,
        label_sha256=file_sha256(lp),
        detection_sha256=file_sha256(dp),
    )
    cols = read_jrdb_columns(cp)
    from_json = LabelTable.from_people(read_jrdb_labels(lp))
    det_json = DetectionTable.from_detections(read_jrdb_detections(dp))
    for a, b in (
        (cols.labels.box_xywh, from_json.box_xywh),
        (cols.detections.box_xywh, det_json.box_xywh),
        (cols.detections.score, det_json.score),
    ):
        assert (
            a.dtype == b.dtype == np.float64 and a.tobytes() == b.tobytes()
        )  # bit for bit, -0.0 included
    for name in (
        "frames",
        "frame",
        "person_id",
        "occlusion",
        "truncated",
        "no_eval",
        "cluster_id",
        "cluster_stat",
    ):
        np.testing.assert_array_equal(
            getattr(cols.labels, name), getattr(from_json, name), err_msg=name
        )
    assert list(cols.labels.action_label) == list(from_json.action_label)
    assert list(cols.labels.social_activity) == list(from_json.social_activity)
    # The JSON written from the columns is the JSON the columns were written next to.
    assert jrdb_labels_text(cols.labels, box_decimals) == lp.read_text()
    assert jrdb_detections_text(cols.detections, box_decimals, score_decimals) == dp.read_text()
    assert (cols.label_sha256, cols.detection_sha256) == (file_sha256(lp), file_sha256(dp))
    assert text_sha256(lp.read_text()) == file_sha256(lp)


def test_columns_files_are_deterministic_and_small(tmp_path):
    labels = LabelTable.from_people(_people())
    write_jrdb_columns(tmp_path / "a.npz", labels, box_decimals=2)
    write_jrdb_columns(tmp_path / "b.npz", labels, box_decimals=2)
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    write_jrdb_labels(tmp_path / "l.json", labels, 2)
    assert (tmp_path / "a.npz").stat().st_size < (tmp_path / "l.json").stat().st_size / 4
    assert read_jrdb_columns(tmp_path / "a.npz").detections is None


def _root(tmp_path, name="root", box_decimals=2, score_decimals=4, columns=True, json_frames=None):
    """A root with one sequence: JSON files (of ``json_frames``; None every frame) and a
    columns file of every frame."""
    root = tmp_path / name
    labels = LabelTable.from_people(_people())
    dets = DetectionTable.from_detections(_detections())
    lt = jrdb_labels_text(labels, box_decimals, json_frames)
    dt = jrdb_detections_text(dets, box_decimals, score_decimals, json_frames)
    lp, dp = label_path(root, "seq"), detection_path(root, "seq")
    for p, t in ((lp, lt), (dp, dt)):
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(t)
    if columns:
        write_jrdb_columns(
            columns_path(root, "seq"),
            labels,
            dets,
            box_decimals=box_decimals,
            score_decimals=score_decimals,
            label_sha256=text_sha256(lt),
            detection_sha256=text_sha256(dt),
        )
    return root


@pytest.mark.parametrize("box_decimals", [2, None])
def test_columns_and_json_give_the_same_samples(tmp_path, box_decimals):
    with_cols = _root(tmp_path, "c", box_decimals)
    json_only = _root(tmp_path, "j", box_decimals, columns=False)
    for kw in (
        {"box_source": "gt"},
        {"box_source": "detections"},
        {"box_source": "gt", "max_cluster_stat": 2},
        {"box_source": "gt", "window_frames": 5, "stride": 3, "key_every": 7},
    ):
        a, b = load_jrdb(with_cols, **kw), load_jrdb(json_only, **kw)
        assert len(a) > 3 and sum(s.window.n for s in a) > 6
        assert_same_samples(a, b)


def test_columns_are_preferred_even_next_to_key_frame_json(tmp_path):
    """With the JSON of the key frames only, the columns' every frame makes the windows."""
    full = load_jrdb(_root(tmp_path, "full", columns=False), box_source="detections")
    keyed = _root(tmp_path, "key", json_frames=[15, 30, 45, 60])
    assert sorted(read_jrdb_labels(label_path(keyed, "seq"))) == [15, 30, 45, 60]
    assert_same_samples(load_jrdb(keyed, box_source="detections"), full)
    # Each key frame's line is the line of the file of every frame.
    full_lines = set(label_path(tmp_path / "full", "seq").read_text().splitlines()[1:-1])
    key_lines = label_path(keyed, "seq").read_text().splitlines()[1:-1]
    assert len(key_lines) == 4 and all(
        line.rstrip(",") in {x.rstrip(",") for x in full_lines} for line in key_lines
    )


def test_key_frame_json_reads_as_the_toolkit_reads_it(tmp_path):
    """The fields the JRDB toolkit's label loaders read (label_id, box, attributes.truncated
    as a string, occlusion tags, social_group.cluster_ID, no_eval), with plain json."""
    root = _root(tmp_path, json_frames=[15, 30])
    doc = json.loads(label_path(root, "seq").read_text())
    assert list(doc) == ["labels"] and list(doc["labels"]) == ["000015.jpg", "000030.jpg"]
    people = read_jrdb_labels(label_path(root, "seq"))
    for key, entries in doc["labels"].items():
        for raw, rec in zip(entries, people[int(key[:6])]):
            assert raw["label_id"] == f"pedestrian:{rec.label_id}" and raw["label_id"].startswith(
                "pedestrian:"
            )
            x, y, w, h = raw["box"]
            assert (x, y, w, h) == rec.box_xywh
            assert int(raw["attributes"]["truncated"].lower() == "true") == rec.truncated
            assert OCCLUSION_TAGS.index(raw["attributes"]["occlusion"]) == OCCLUSION_TAGS.index(
                rec.occlusion
            )
            assert raw["attributes"]["no_eval"] is rec.no_eval
            assert raw["social_group"]["cluster_ID"] == rec.cluster_id


def _rewrite_one_box(path):
    text = path.read_text()
    i = text.index('"box": [') + len('"box": [')
    path.write_text(text[:i] + "1" + text[i:])  # still valid JSON, one number changed


def test_a_changed_label_file_is_detected_not_read_from_stale_columns(tmp_path):
    root = _root(tmp_path)
    load_jrdb(root)
    _rewrite_one_box(label_path(root, "seq"))
    with pytest.raises(
        DataError,
        match=r"columns/seq\.npz: does not match .*labels_2d_stitched/seq\.json .*SHA-256",
    ):
        load_jrdb(root)
    columns_path(root, "seq").unlink()  # the JSON of every frame is read instead
    assert len(load_jrdb(root)) == 4


def test_a_changed_detection_file_is_detected_when_detections_are_read(tmp_path):
    root = _root(tmp_path)
    _rewrite_one_box(detection_path(root, "seq"))
    assert len(load_jrdb(root, box_source="gt")) == 4  # not read: not checked
    with pytest.raises(DataError, match=r"does not match .*detections_2d_stitched/seq\.json"):
        load_jrdb(root, box_source="detections")


def test_columns_written_without_a_hash_are_not_trusted(tmp_path):
    root = _root(tmp_path)
    labels = LabelTable.from_people(_people())
    write_jrdb_columns(columns_path(root, "seq"), labels, box_decimals=2)
    with pytest.raises(DataError, match=r"does not match .*\(none\)"):
        load_jrdb(root)


def test_missing_columns_of_a_key_frame_dataset_is_an_error(tmp_path):
    root = _root(tmp_path, json_frames=[15, 30], columns=False)
    assert len(load_jrdb(root)) == 2  # a hand-made root of key frames is read as it is
    (root / "manifest.json").write_text(json.dumps({"formats": ["jrdb-keyframes", "columns"]}))
    with pytest.raises(
        DataError, match=r"columns/seq\.npz: columns file not found: .*key frames only"
    ):
        load_jrdb(root)


def _arrays(path):
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


@pytest.mark.parametrize("change, match", [
    (lambda a: a.pop("person_id"), r"key 'person_id' missing"),
    (lambda a: a.update(format=np.array("groupdet-windows")), r"key 'format': expected 'groupdet-jrdb-columns'"),
    (lambda a: a.update(version=np.array(9)), r"version 1, got 9"),
    (lambda a: a.update(person_id=a["person_id"][:-1]), r"key 'person_id': expected int\[\d+\]"),
    (lambda a: a.update(box=a["box"].astype(np.float32)), r"key 'box': expected int\[\d+, 4\], got float32"),
    (lambda a: a.update(action_index=a["action_index"] + 50), r"key 'action_index': expected indices"),
    (lambda a: a.update(count=a["count"][::-1].copy()), r"LabelTable"),  # rows no longer fit their frames
])  # fmt: skip
def test_malformed_columns_files_name_the_file_and_key(tmp_path, change, match):
    root = _root(tmp_path)
    path = columns_path(root, "seq")
    arrays = _arrays(path)
    change(arrays)
    write_npz(path, arrays)
    with pytest.raises(DataError, match=rf"{path}: .*{match}"):
        read_jrdb_columns(path)


def test_not_a_columns_file(tmp_path):
    p = tmp_path / "x.npz"
    p.write_bytes(b"not a zip")
    with pytest.raises(DataError, match=r"x\.npz: not a readable JRDB columns file"):
        read_jrdb_columns(p)
    with zipfile.ZipFile(p, "w"):
        pass
    with pytest.raises(DataError, match=r"key 'format'"):
        read_jrdb_columns(p)


def test_load_names_the_columns_file_of_a_duplicated_id(tmp_path):
    root = _root(tmp_path)
    path = columns_path(root, "seq")
    arrays = _arrays(path)
    first = int(np.flatnonzero(arrays["count"] >= 2)[0])
    start = int(arrays["count"][:first].sum())
    arrays["person_id"][start + 1] = arrays["person_id"][start]
    write_npz(path, arrays)
    with pytest.raises(
        DataError,
        match=rf"{path}: seq: labels: id \d+ has two boxes in frame {int(arrays['frames'][first])}",
    ):
        load_jrdb(root)
