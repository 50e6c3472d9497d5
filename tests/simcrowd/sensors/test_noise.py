"""Detector and tracker models: box jitter, misses, birth delay, fragmentation, switches."""

from __future__ import annotations

import numpy as np
import pytest

from simcrowd.sensors.config import DetectorNoise, TrackerNoise, preset
from simcrowd.sensors.noise import jitter_boxes, miss_probability, track_rows


def test_jitter_is_proportional_to_box_size():
    det = DetectorNoise(center_sigma=0.05)
    rng = np.random.default_rng(1)
    for w in (10.0, 100.0):
        boxes = np.tile([0.0, 0.0, w, 2 * w], (4000, 1))
        noisy = jitter_boxes(boxes, det, rng)
        dx = (noisy[:, 0] + noisy[:, 2]) / 2 - w / 2
        assert np.std(dx) / w == pytest.approx(0.05, rel=0.08)
        np.testing.assert_allclose(noisy[:, 2] - noisy[:, 0], w)  # no scale noise asked


def test_miss_probability_rises_with_occlusion_and_distance():
    det = preset("jrdb-like").detector
    p_occ = miss_probability(np.array([1.0, 0.7, 0.3, 0.05]), np.ones(4), np.full(4, 5.0), det)
    assert np.all(np.diff(p_occ) > 0) and p_occ[-1] == 1.0  # below min_visible: always missed
    p_far = miss_probability(np.ones(3), np.ones(3), np.array([5.0, 15.0, 25.0]), det)
    assert np.all(np.diff(p_far) > 0)


def test_tracker_birth_delay_fragmentation_and_switches():
    rng = np.random.default_rng(0)
    box = np.array([0, 0, 10, 10.0])
    frames = np.array([0, 1, 2, 3, 7, 12])  # gap of 3 frames (kept), then of 4 (> max_gap)
    rep, ids = track_rows(
        frames,
        np.zeros(6, np.int64),
        np.tile(box, (6, 1)),
        TrackerNoise(birth_delay=2, max_gap=3),
        rng,
    )
    assert rep.tolist() == [False, False, True, True, True, False]
    assert ids.tolist() == [1, 1, 1, 1, 1, 2]
    # Two people side by side (keys 0, 2) and one far away (4); switches certain for the pair.
    f = np.repeat(np.arange(3), 3)
    keys = np.tile([0, 2, 4], 3)
    boxes = np.tile([[0, 0, 10, 10.0], [1, 0, 11, 10.0], [50, 0, 60, 10.0]], (3, 1))
    rep, ids = track_rows(f, keys, boxes, TrackerNoise(switch_prob=1.0, switch_iou=0.3), rng)
    assert rep.all()
    assert ids.reshape(3, 3).tolist() == [[2, 1, 3], [1, 2, 3], [2, 1, 3]]  # swapped at every frame
    _, plain = track_rows(f, keys, boxes, TrackerNoise(), rng)
    assert plain.reshape(3, 3).tolist() == [[1, 2, 3]] * 3
