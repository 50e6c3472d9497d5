"""Windows from a recording: key frames, GT filter, labelled detections, and the same
samples as the written files read back by groupdet's JRDB reader."""

from __future__ import annotations

import numpy as np
import pytest
from sensor_crowd import walking_crowd

from groupdet.datasets.jrdb import OCCLUSION_TAGS, load_jrdb
from simcrowd.datasets.dataset import write_sequence
from simcrowd.sensors import recording_samples, sense, sensor_config_from_dict, sensor_rng


@pytest.fixture(scope="module")
def recording():
    return sense(
        walking_crowd(91, seed=0, units=8),
        sensor_config_from_dict({"noise": "jrdb-like"}),
        sensor_rng(4),
        "walk_0001",
    )


def _same_samples(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        wa, wb = x.window, y.window
        assert wa.key_frame == wb.key_frame
        np.testing.assert_array_equal(wa.person_ids, wb.person_ids)
        np.testing.assert_array_equal(wa.frames, wb.frames)
        np.testing.assert_array_equal(wa.present, wb.present)
        np.testing.assert_array_equal(wa.boxes, wb.boxes)
        np.testing.assert_array_equal(wa.scores, wb.scores)
        np.testing.assert_array_equal(wa.groups, wb.groups)
        assert wa.wrap == wb.wrap and wa.image_size == wb.image_size and wa.fps == wb.fps
        np.testing.assert_array_equal(x.gt.boxes, y.gt.boxes)
        np.testing.assert_array_equal(x.gt.groups, y.gt.groups)
        np.testing.assert_array_equal(x.gt.person_ids, y.gt.person_ids)


@pytest.mark.parametrize("boxes", ["gt", "detections"])
def test_jrdb_files_read_back_unchanged(recording, tmp_path, boxes):
    write_sequence(recording, tmp_path)
    back = load_jrdb(tmp_path, box_source=boxes)
    mine = recording_samples(recording, boxes)
    assert sum(s.window.n for s in mine) > 20
    _same_samples(mine, back)


def test_recording_samples_shapes_and_labels():
    rec = sense(
        walking_crowd(61), sensor_config_from_dict({"noise": "jrdb-like"}), sensor_rng(0), "s"
    )
    gt = recording_samples(rec, "gt")
    assert [s.window.key_frame for s in gt] == [15, 30, 45, 60]
    w = gt[-1].window
    assert w.T == 16 and w.frames.tolist() == list(range(30, 61, 2)) and w.labelled and w.wrap
    assert (
        w.source == "simcrowd"
        and w.sequence == "s"
        and w.fps == rec.fps
        and w.image_size == tuple(map(float, rec.image_size))
    )
    np.testing.assert_array_equal(w.key_boxes, gt[-1].gt.boxes)
    det = recording_samples(rec, "detections")
    assert all(not s.window.labelled for s in det)
    lab = recording_samples(rec, "detections", label_detections=True)
    assert all(s.window.labelled for s in lab)
    short = recording_samples(rec, "gt", length=4, stride=3, step=20)
    assert [s.window.frames.tolist() for s in short] == [
        [11, 14, 17, 20],
        [31, 34, 37, 40],
        [51, 54, 57, 60],
    ]


def test_gt_is_the_evaluated_people_of_the_key_frame(recording):
    """Computed here from the recording alone: visible enough (not fully occluded) and
    fully inside the panorama; a person across the seam or fully occluded is dropped."""
    gt = recording.gt
    W, H = recording.image_size
    occluded = gt.occlusion == OCCLUSION_TAGS.index("Fully_occluded")
    b = gt.boxes
    inside = (
        (b[:, 0] >= 0)
        & (b[:, 1] >= 0)
        & (b[:, 2] <= W)
        & (b[:, 3] <= H)
        & (b[:, 2] > b[:, 0])
        & (b[:, 3] > b[:, 1])
    )
    dropped = {"occluded": 0, "outside": 0}
    for s in recording_samples(recording, "gt"):
        at = gt.frame == s.gt.key_frame
        want = np.sort(gt.person_id[at & ~occluded & inside])
        assert s.gt.person_ids.tolist() == want.tolist()
        dropped["occluded"] += int((at & occluded).sum())
        dropped["outside"] += int((at & ~inside).sum())
    assert dropped["occluded"] > 0 and dropped["outside"] > 0  # both filters had work to do


def test_labelled_detections_carry_the_group_of_the_person_behind(recording):
    det, gt = recording.detections, recording.gt
    group_of = {
        (f, p): g for f, p, g in zip(gt.frame.tolist(), gt.person_id.tolist(), gt.group.tolist())
    }
    checked = 0
    for s in recording_samples(recording, "detections", label_detections=True):
        k = s.window.key_frame
        at = det.frame == k
        person = dict(zip(det.track_id[at].tolist(), det.person_id[at].tolist()))
        sim_group = [
            group_of.get((k, person[t]), -1) if person[t] >= 0 else -1
            for t in s.window.person_ids.tolist()
        ]
        labels = s.window.groups.tolist()
        for i in range(len(labels)):
            for j in range(i + 1, len(labels)):
                together = sim_group[i] >= 0 and sim_group[i] == sim_group[j]
                assert (labels[i] == labels[j]) == together, (k, i, j)
                checked += together
    assert checked > 0
