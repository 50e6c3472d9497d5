"""JRDB-Act writers: the documented layout, exact bytes, read-back equality and bad rows."""

import json

import numpy as np
import pytest
from jrdb_entries import label_entry as entry

from groupdet.datasets.jrdb import (
    OCCLUSION_TAGS,
    DetectionTable,
    JRDBDetection,
    JRDBPerson,
    LabelTable,
    label_path,
    load_jrdb,
    read_jrdb_detections,
    read_jrdb_labels,
    write_jrdb_detections,
    write_jrdb_labels,
)


def test_writer_writes_the_documented_layout(tmp_path):
    p = tmp_path / "seq.json"
    a = JRDBPerson(
        label_id=3, box_xywh=(1.5, 2, 30, 60), occlusion="Mostly_visible", truncated=False, no_eval=False,
        cluster_id=5, cluster_stat=1, action_label={"walking": 1}, social_activity={"walking": 1},
    )  # fmt: skip
    b = JRDBPerson(
        4, (10, 20, 30, 40), "Mostly_visible", False, True, 2, 1, {"walking": 1}, {"walking": 1}
    )
    frames = {7: [a], 0: [b], 3: []}
    write_jrdb_labels(p, LabelTable.from_people(frames))
    doc = json.loads(p.read_text())
    assert list(doc["labels"]) == ["000000.jpg", "000003.jpg", "000007.jpg"]
    assert doc["labels"]["000007.jpg"] == [entry(3, (1.5, 2, 30, 60), 5)]
    assert doc["labels"]["000000.jpg"] == [entry(4, (10, 20, 30, 40), 2, no_eval=True)]
    assert doc["labels"]["000003.jpg"] == []
    assert read_jrdb_labels(p) == frames
    d = tmp_path / "det.json"
    write_jrdb_detections(
        d, DetectionTable.from_detections({15: [JRDBDetection(8, (1, 2, 3, 4), 0.75)]})
    )
    assert json.loads(d.read_text()) == {
        "detections": {"000015.jpg": [{"box": [1, 2, 3, 4], "score": 0.75, "label_id": "person:8"}]}
    }
    assert read_jrdb_detections(d) == {15: [JRDBDetection(8, (1.0, 2.0, 3.0, 4.0), 0.75)]}
    assert not list(tmp_path.glob(".*tmp"))  # atomic: no temp files left


def test_exact_bytes_with_fixed_decimals(tmp_path):
    """The text the simulator's files have: one frame per line, fixed decimals."""
    labels = LabelTable(
        frames=[0, 1, 2],
        frame=[0, 0, 2],
        person_id=[7, 3, 7],
        box_xywh=[[3750.004, 10, 40.5, 80.25], [0, 1, 2, 3], [5.125, 6, 7, 8]],
        occlusion=[0, 3, 1],
        truncated=[True, False, False],
        no_eval=[False, True, False],
        cluster_id=[1, 1003, 1],
        cluster_stat=[0, 0, 2],
        action_label=[{"walking": 0}, {"standing": 0}, {"walking": 0}],
    )
    p = tmp_path / "l.json"
    write_jrdb_labels(p, labels, box_decimals=2)

    def line(pid, box, occ, trunc, ne, cid, stat, act):
        return (
            f'{{"label_id": "pedestrian:{pid}", "box": [{box}], "attributes": {{"occlusion": "{occ}", '
            f'"truncated": "{trunc}", "no_eval": {ne}}}, "social_group": {{"cluster_ID": {cid}, "cluster_stat": {stat}}}, '
            f'"action_label": {{"{act}": 0}}, "social_activity": {{}}}}'
        )

    assert p.read_text() == (
        '{"labels": {\n'
        '"000000.jpg": ['
        + line(7, "3750.00, 10.00, 40.50, 80.25", "Fully_visible", "true", "false", 1, 0, "walking") + ", "
        + line(3, "0.00, 1.00, 2.00, 3.00", "Fully_occluded", "false", "true", 1003, 0, "standing") + "],\n"
        '"000001.jpg": [],\n'
        '"000002.jpg": [' + line(7, "5.12, 6.00, 7.00, 8.00", "Mostly_visible", "false", "false", 1, 2, "walking") + "]\n"
        "}}\n"
    )  # fmt: skip
    d = tmp_path / "d.json"
    dets = DetectionTable(
        frames=[0, 1],
        frame=[1, 1],
        track_id=[4, 2],
        box_xywh=[[1, 2, 3, 4], [0.5, 0, 1, 1]],
        score=[0.12345, 1],
    )
    write_jrdb_detections(d, dets, box_decimals=2, score_decimals=4)
    assert d.read_text() == (
        '{"detections": {\n"000000.jpg": [],\n"000001.jpg": ['
        '{"box": [1.00, 2.00, 3.00, 4.00], "score": 0.1235, "label_id": "person:4"}, '
        '{"box": [0.50, 0.00, 1.00, 1.00], "score": 1.0000, "label_id": "person:2"}]\n}}\n'
    )
    # Read back: the written precision.
    assert [p.box_xywh for p in read_jrdb_labels(p)[2]] == [(5.12, 6.0, 7.0, 8.0)]
    assert read_jrdb_detections(d)[1][0].score == 0.1235


def _random_frames(seed=3, n_frames=31, n=6):
    rng = np.random.default_rng(seed)
    frames = {}
    for f in range(n_frames):
        frames[f] = [
            JRDBPerson(
                label_id=int(i), box_xywh=tuple(float(v) for v in rng.uniform(1, 400, 4)),
                occlusion=OCCLUSION_TAGS[i % 4], truncated=bool(i % 3 == 0),
                no_eval=bool(i == 4), cluster_id=int(i // 2), cluster_stat=int(rng.integers(0, 4)),
                action_label={"walking": int(i % 2), "talking": 2} if i % 2 else {},
                social_activity={"chatting": int(f % 3)},
            )
            for i in range(n)
        ]  # fmt: skip
    return frames


def test_round_trip_of_records(tmp_path):
    """Full-precision floats read back bit for bit; the windows read them back too."""
    frames = _random_frames()
    p = label_path(tmp_path, "rt")
    write_jrdb_labels(p, LabelTable.from_people(frames))
    assert read_jrdb_labels(p) == frames
    samples = load_jrdb(tmp_path)
    assert [s.window.key_frame for s in samples] == [15, 30]
    assert samples[0].window.person_ids.tolist() == [0, 1, 2, 3, 5]
    np.testing.assert_array_equal(samples[0].window.groups, [0, 0, 1, 1, 2])
    x, y, w, h = frames[15][5].box_xywh
    np.testing.assert_allclose(samples[0].window.boxes[4, -1], [x, y, x + w, y + h], rtol=1e-6)
    rng = np.random.default_rng(5)
    dets = {
        f: [
            JRDBDetection(
                int(i), tuple(float(v) for v in rng.uniform(0, 300, 4)), float(rng.uniform())
            )
            for i in range(4)
        ]
        for f in range(20)
    }
    d = tmp_path / "det.json"
    write_jrdb_detections(d, DetectionTable.from_detections(dets))
    assert read_jrdb_detections(d) == dets


def _table(**change):
    base = dict(
        frames=[0, 1], frame=[0, 1], person_id=[1, 1], box_xywh=[[0, 0, 10, 10], [1, 1, 10, 10]], occlusion=[0, 0],
        truncated=[False, False], no_eval=[False, False], cluster_id=[1, 1], cluster_stat=[0, 0],
    )  # fmt: skip
    return LabelTable(**{**base, **change})


@pytest.mark.parametrize(
    "change, match",
    [
        (dict(box_xywh=[[0, 0, float("nan"), 10], [1, 1, 10, 10]]), r"box_xywh: row 0 \(frame 000000.jpg\): non-finite"),
        (dict(box_xywh=[[0, 0, 10], [1, 1, 10]]), r"box_xywh: expected shape \[2, 4\]"),
        (dict(frame=[1, 0]), "rows must be sorted by frame"),
        (dict(frame=[0, 5]), "row 1 has frame 5, not in frames"),
        (dict(frame=[1, 1]), "frame 000001.jpg: track id 1 appears twice"),
        (dict(frames=[1, 0], frame=[1, 1], person_id=[1, 2]), "strictly increasing"),
        (dict(person_id=[1, -2]), "track id -2 < 0"),
        (dict(occlusion=[0, 4]), "occlusion: row 1"),
        (dict(cluster_stat=[0]), r"cluster_stat: expected shape \[2\]"),
        (dict(action_label=[{}]), "action_label: expected 2 mappings"),
    ],
)  # fmt: skip
def test_label_table_rejects_bad_rows(change, match):
    _table()  # the base table is fine
    with pytest.raises(ValueError, match=match):
        _table(**change)


def test_bad_records_and_scores_are_rejected_and_the_old_file_kept(tmp_path):
    p = tmp_path / "seq.json"
    write_jrdb_labels(p, LabelTable.from_people({0: []}))
    before = p.read_text()
    with pytest.raises(ValueError, match="non-finite box"):
        write_jrdb_labels(p, LabelTable.from_people({0: [JRDBPerson(1, (0, 0, float("nan"), 1))]}))
    with pytest.raises(ValueError, match="occlusion 'Hidden'"):
        write_jrdb_labels(
            p, LabelTable.from_people({0: [JRDBPerson(1, (0, 0, 1, 1), occlusion="Hidden")]})
        )
    assert p.read_text() == before
    with pytest.raises(ValueError, match=r"score: row 0: 1.5 is not in \[0, 1\]"):
        DetectionTable.from_detections({0: [JRDBDetection(1, (0, 0, 1, 1), 1.5)]})
    with pytest.raises(ValueError, match="decimals"):
        write_jrdb_labels(p, LabelTable.from_people({0: []}), box_decimals=-1)
