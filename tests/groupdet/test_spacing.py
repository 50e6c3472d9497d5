"""Scene spacing and its test-time adaptation (groupdet.spacing)."""

import numpy as np
import pytest

from groupdet.baselines import make_baseline
from groupdet.errors import DataError
from groupdet.spacing import (
    adapt_spacing,
    co_moving_distances,
    median_spacing,
    nearest_distances,
    scale_sample,
    scale_window,
)
from groupdet.tracks import Sample, TrackWindow, key_frame_boxes

NAN4 = [np.nan] * 4


def _box(x, y, half=0.3):
    return [x - half, y - half, x + half, y + half]


def _window(centres, groups, key_frame=1, absent_first=()):
    """People at ``centres`` (meters) at the key frame, 0.5 m to the left one frame before
    (absent there for the indices in ``absent_first``); 0.6 m footprints."""
    boxes, present = [], []
    for i, (x, y) in enumerate(centres):
        first = NAN4 if i in absent_first else _box(x - 0.5, y)
        boxes.append([first, _box(x, y)])
        present.append([i not in absent_first, True])
    return TrackWindow(
        boxes=np.array(boxes, np.float32),
        present=np.array(present),
        person_ids=range(len(centres)),
        frames=[key_frame - 1, key_frame],
        groups=groups,
        units="meters",
        fps=2.5,
        sequence="toy",
    )


def test_nearest_distances_by_hand():
    # Key frame: (0, 0), (0.8, 0), (5, 0) and, alone, a one-person window that adds nothing.
    w = _window([(0, 0), (0.8, 0), (5, 0)], [0, 0, -1])
    solo = _window([(9, 9)], [0])
    d = nearest_distances([w, solo])
    np.testing.assert_allclose(d, [0.8, 0.8, 4.2], rtol=1e-6)
    assert median_spacing([w, solo]) == pytest.approx(0.8, rel=1e-6)


def test_scaling_moves_centres_and_keeps_box_sizes_and_gaps():
    w = _window([(1, 2), (3, -1)], [0, 1], absent_first=(1,))
    s = scale_window(w, 1.5)
    c0 = (w.boxes[..., :2] + w.boxes[..., 2:]) / 2
    c1 = (s.boxes[..., :2] + s.boxes[..., 2:]) / 2
    np.testing.assert_allclose(c1[w.present], 1.5 * c0[w.present], rtol=1e-6)
    np.testing.assert_allclose(
        (s.boxes[..., 2:] - s.boxes[..., :2])[w.present],
        (w.boxes[..., 2:] - w.boxes[..., :2])[w.present],
        rtol=1e-5,
    )
    assert np.isnan(s.boxes[1, 0]).all() and s.present.tolist() == w.present.tolist()
    assert s.groups.tolist() == w.groups.tolist()
    assert median_spacing([s]) == pytest.approx(1.5 * median_spacing([w]), rel=1e-6)


def test_adapt_reaches_the_target_and_moves_the_ground_truth_too():
    samples = []
    for k, gap in enumerate([0.9, 1.0, 1.1]):
        w = _window([(0, 0), (gap, 0)], [0, 0], key_frame=2 * k + 1)
        samples.append(Sample(window=w, gt=key_frame_boxes(w)))
    out = adapt_spacing(samples, 0.75)
    assert out.measured == pytest.approx(1.0, rel=1e-6)
    assert out.factor == pytest.approx(0.75, rel=1e-6)
    assert median_spacing(s.window for s in out.samples) == pytest.approx(0.75, rel=1e-5)
    for s in out.samples:
        np.testing.assert_array_equal(s.gt.boxes, s.window.key_boxes)
    assert out.as_dict() == {"measured_m": out.measured, "target_m": 0.75, "factor": out.factor}


def test_adaptation_changes_what_a_distance_rule_groups():
    # Two people 1.0 m apart; a proximity rule with a 1.2 m reach (2 body widths of 0.6 m)
    # joins them, and no longer does once the scene is stretched to 1.5 m.
    w = _window([(0, 0), (1.0, 0), (6, 0)], [0, 0, 1])
    rule = make_baseline("proximity", {"threshold": "2.0"})
    assert rule.predict(w).labels[0] == rule.predict(w).labels[1]
    far = scale_sample(Sample(window=w, gt=key_frame_boxes(w)), 1.5).window
    labels = rule.predict(far).labels
    assert labels[0] != labels[1]


def test_bad_input_is_refused_with_what_was_expected():
    pixels = TrackWindow(
        boxes=np.array([[_box(10, 10, 5)], [_box(40, 10, 5)]], np.float32),
        present=np.ones((2, 1), bool),
        person_ids=[0, 1],
        frames=[3],
        groups=[0, 0],
        image_size=(100, 100),
        sequence="cam",
    )
    with pytest.raises(
        DataError, match=r"'cam', key frame 3: spacing needs windows in meters, got 'pixels'"
    ):
        median_spacing([pixels])
    with pytest.raises(DataError, match="no key frame with two people"):
        median_spacing([_window([(0, 0)], [0])])
    w = _window([(0, 0), (1, 0)], [0, 0])
    with pytest.raises(ValueError, match="positive number of meters"):
        adapt_spacing([Sample(window=w, gt=key_frame_boxes(w))], 0.0)
    with pytest.raises(ValueError, match="positive finite"):
        scale_window(w, float("nan"))


def test_co_moving_distances_skip_a_nearer_person_walking_the_other_way():
    # Two people walk together 1.0 m apart (both +0.5 m per 0.4 s frame); a third, 0.6 m from
    # the first at the key frame, walks the other way; a fourth is seen once (no velocity).
    def person(x, y, dx):
        return [_box(x - dx, y), _box(x, y)]

    boxes = [person(0, 0, 0.5), person(1.0, 0, 0.5), person(0, 0.6, -0.5), [NAN4, _box(20, 20)]]
    present = np.array([[True, True], [True, True], [True, True], [False, True]])
    w = TrackWindow(
        boxes=np.array(boxes, np.float32),
        present=present,
        person_ids=range(4),
        frames=[0, 1],
        groups=[0, 0, 1, 2],
        units="meters",
        fps=2.5,
    )
    np.testing.assert_allclose(
        co_moving_distances([w], 0.3), [1.0, 1.0], rtol=1e-6
    )  # the third has no partner
    np.testing.assert_allclose(nearest_distances([w]), [0.6, 1.0, 0.6, np.hypot(19, 20)], rtol=1e-6)
    np.testing.assert_allclose(sorted(co_moving_distances([w], 5.0)), [0.6, 0.6, 1.0], rtol=1e-6)
