"""The sensor pipeline: clean and noisy recordings, false positives."""

from __future__ import annotations

import numpy as np
from sensor_crowd import walking_crowd

from simcrowd.crowd.state import FrameState, RobotPose
from simcrowd.sensors import sense, sensor_config_from_dict, sensor_rng


def test_clean_sensor_reports_true_boxes_of_visible_people():
    rec = sense(walking_crowd(31), sensor_config_from_dict({}), sensor_rng(0), "s")
    gt, d = rec.gt, rec.detections
    seen = gt.occlusion < 3
    assert len(d) == int(seen.sum()) and np.all(d.score == 1.0) and np.all(d.person_id >= 0)
    order = np.lexsort((d.person_id, d.frame))
    np.testing.assert_array_equal(d.boxes[order], gt.boxes[seen])
    np.testing.assert_array_equal(d.person_id[order], gt.person_id[seen])
    # One track per person, no switches.
    pairs = set(zip(d.track_id.tolist(), d.person_id.tolist()))
    assert len(pairs) == len(set(d.person_id.tolist())) == len(set(d.track_id.tolist()))
    assert rec.fps == 15.0 and rec.image_size == (3760, 480) and rec.wrap


def test_noise_is_reproducible_from_the_seed_and_harsher_loses_more():
    states = walking_crowd(61, seed=3)
    cfg = sensor_config_from_dict({"noise": "jrdb-like"})
    a, b, c = (sense(states, cfg, sensor_rng(s)) for s in (5, 5, 6))
    np.testing.assert_array_equal(a.detections.boxes, b.detections.boxes)
    np.testing.assert_array_equal(a.detections.track_id, b.detections.track_id)
    assert not np.array_equal(a.detections.score, c.detections.score)
    harsh = sense(states, sensor_config_from_dict({"noise": "harsh"}), sensor_rng(5))
    real = lambda r: int((r.detections.person_id >= 0).sum())
    assert real(harsh) < real(a) < len(a.gt)
    fp = lambda r: float(np.mean(r.detections.person_id < 0))
    assert fp(harsh) > fp(a)
    # Scores track quality: false positives score lower than true detections on average.
    d = harsh.detections
    assert d.score[d.person_id < 0].mean() < d.score[d.person_id >= 0].mean()


def test_false_positives_without_people():
    ids = np.zeros(0, np.int64)
    z2, z1 = np.zeros((0, 2)), np.zeros(0)
    states = [
        FrameState(f, f / 15, ids, z2, z2, z1, z1, z1, ids, RobotPose(0, 0, 0)) for f in range(200)
    ]
    cfg = sensor_config_from_dict(
        {
            "noise": {
                "preset": "clean",
                "detector": {"fp_rate": 0.2, "fp_length": 5.0, "fp_score_max": 0.4},
            }
        }
    )
    rec = sense(states, cfg, sensor_rng(0))
    d = rec.detections
    assert len(rec.gt) == 0 and len(d) > 50
    assert np.all(d.person_id == -1) and np.all(d.score <= 0.4)
    assert np.all(d.boxes[:, 3] <= 480) and np.all(d.boxes[:, 0] < 3760)
