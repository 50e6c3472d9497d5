"""Sensor faults on a cut window: each fault does what its model says, none when off, and
the same generator state gives the same window."""

from __future__ import annotations

import numpy as np
import pytest

from groupdet.tracks import TrackWindow
from simcrowd.sensors.window_faults import WindowFaults, apply_faults


def window(n: int = 4, T: int = 8, units: str = "meters") -> TrackWindow:
    """People walking in x, 0.6 m footprints, 1.5 m apart (0 and 1 overlap: 0.3 m apart)."""
    x0 = np.array([0.0, 0.3, 3.0, 4.5, 6.0, 7.5][:n])
    t = np.arange(T)
    cx = x0[:, None] + 0.1 * t[None, :]
    boxes = np.stack([cx - 0.3, np.full_like(cx, -0.3), cx + 0.3, np.full_like(cx, 0.3)], -1)
    pixels = units == "pixels"
    return TrackWindow(
        boxes=boxes * 100 + 400 if pixels else boxes,
        image_size=(1000, 500) if pixels else None,
        present=np.ones((n, T), bool),
        person_ids=np.arange(10, 10 + n),
        frames=2 * np.arange(T),
        groups=np.array([0, 0, 1, 2, 3, 4][:n]),
        scores=np.ones((n, T)),
        units=units,
        fps=15.0,
        sequence="s",
        key_frame=2 * (T - 1),
    )


def same(a: TrackWindow, b: TrackWindow) -> bool:
    return all(
        np.array_equal(getattr(a, k), getattr(b, k), equal_nan=True)
        for k in ("boxes", "present", "person_ids", "groups", "scores", "frames")
    )


def test_no_faults_leave_the_window_as_it_is():
    w = window()
    assert same(apply_faults(w, WindowFaults(), np.random.default_rng(0)), w)


def test_every_box_missed_leaves_nobody_and_misses_drop_about_their_share():
    w = window(6, 16)
    assert apply_faults(w, WindowFaults(miss=1.0), np.random.default_rng(0)).n == 0
    rng = np.random.default_rng(1)
    kept = [apply_faults(w, WindowFaults(miss=0.3), rng) for _ in range(200)]
    # a person missed at the key frame leaves the window: 70 % stay
    assert np.mean([k.n for k in kept]) / 6 == pytest.approx(0.7, abs=0.05)
    share = np.mean([k.present[:, :-1].mean() for k in kept if k.n])
    assert share == pytest.approx(0.7, abs=0.05)


def test_a_burst_removes_a_run_of_consecutive_frames():
    w = window(1, 16)
    for seed in range(20):
        out = apply_faults(w, WindowFaults(burst=1.0), np.random.default_rng(seed))
        if out.n:
            gone = np.flatnonzero(~out.present[0])
            assert gone.size >= 1 and np.all(np.diff(gone) == 1)


def test_fragmentation_cuts_the_history_before_a_long_gap():
    w = window(1, 8)
    present = w.present.copy()
    present[0, 2:4] = False  # frames 4 and 6 missing: a gap of 5 source frames
    boxes = np.where(present[..., None], w.boxes, np.nan)
    gapped = TrackWindow(**{**w.__dict__, "present": present, "boxes": boxes})
    kept = apply_faults(gapped, WindowFaults(gap=5), np.random.default_rng(0))
    assert np.array_equal(kept.present, present)
    cut = apply_faults(gapped, WindowFaults(gap=4), np.random.default_rng(0))
    assert cut.present[0].tolist() == [False] * 4 + [True] * 4


def test_an_identity_switch_swaps_the_histories_of_two_overlapping_tracks():
    w = window(3, 4)
    out = apply_faults(w, WindowFaults(switch=1.0), np.random.default_rng(0))
    # people 0 and 1 overlap (IoU 1/3 > 0.3) at every frame: each frame swaps their
    # histories up to it, three swaps in all; person 2 is apart
    assert np.array_equal(out.boxes[2], w.boxes[2])
    assert np.array_equal(out.boxes[:2, -1], w.boxes[:2, -1])  # the key frame stays
    assert np.array_equal(out.boxes[0, 0], w.boxes[1, 0])
    assert np.array_equal(out.groups, w.groups)


def test_false_positives_are_ghost_tracks_of_their_own_groups_with_low_scores():
    w = window(4, 8)
    out = apply_faults(w, WindowFaults(fp=6.0, fp_score_max=0.5), np.random.default_rng(3))
    ghosts = out.n - w.n
    assert ghosts > 0
    assert np.all(out.person_ids[w.n :] > w.person_ids.max())
    assert len(set(out.groups[w.n :].tolist())) == ghosts
    assert np.all(out.groups[w.n :] > w.groups.max())
    g = out.scores[w.n :][out.present[w.n :]]
    assert np.all((g >= 0.05) & (g <= 0.5))
    assert np.all(out.present[:, -1])


def test_jitter_moves_boxes_by_its_share_of_the_box_size():
    w = window(6, 16)
    out = apply_faults(w, WindowFaults(jitter=0.1), np.random.default_rng(0))
    shift = (out.boxes - w.boxes)[..., 0]
    assert np.std(shift) == pytest.approx(0.1 * 0.6, rel=0.2)
    size = out.boxes[..., 2] - out.boxes[..., 0]
    assert np.allclose(size, 0.6, atol=1e-5)


def test_the_same_generator_state_gives_the_same_window_in_pixels_too():
    w = window(5, 16, units="pixels")
    f = WindowFaults(miss=0.2, burst=0.3, jitter=0.05, fp=2, switch=0.5, gap=3, score_sigma=0.1)
    a = apply_faults(w, f, np.random.default_rng(9))
    b = apply_faults(w, f, np.random.default_rng(9))
    assert same(a, b)
    assert not same(a, apply_faults(w, f, np.random.default_rng(10)))
