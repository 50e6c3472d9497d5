"""Filling a track's missed boxes before the detector reads a window (``fill_gaps``)."""

import numpy as np
import pytest
import torch

from groupdet.checkpoint import load_checkpoint, save_checkpoint
from groupdet.detector import Detector, load_detector
from groupdet.distance import track_distance
from groupdet.errors import GroupdetError
from groupdet.nn import DetectorConfig, GroupDetectorNet
from groupdet.tracks import TrackWindow, WindowError, fill_gaps


def _pair(present_a, fps=10.0, apart=1.0):
    """Two people walking side by side, ``apart`` m apart, at 1 m/s along x, over len(present_a)
    frames; person 0's boxes are missing where ``present_a`` is False."""
    T = len(present_a)
    x = np.arange(T, dtype=np.float32) * 0.1  # 0.1 m a frame at 10 fps
    boxes = np.zeros((2, T, 4), np.float32)
    for i, y in enumerate((0.0, apart)):
        boxes[i, :, 0], boxes[i, :, 2] = x - 0.2, x + 0.2
        boxes[i, :, 1], boxes[i, :, 3] = y - 0.2, y + 0.2
    present = np.ones((2, T), bool)
    present[0] = present_a
    return TrackWindow(
        boxes=boxes,
        present=present,
        person_ids=[1, 2],
        frames=np.arange(T) * 3,
        fps=fps,
        units="meters",
        groups=[0, 0],
    )


def test_a_gap_between_sightings_is_filled_linearly_and_the_head_is_not():
    seen = np.ones(10, bool)
    seen[[0, 1, 4, 5, 6]] = False  # absent before frame 2 (may not have been there), gap 4-6
    w = _pair(seen)
    f = fill_gaps(w)
    np.testing.assert_array_equal(f.present[0], [0, 0, 1, 1, 1, 1, 1, 1, 1, 1])
    truth = _pair(np.ones(10, bool)).boxes[0]
    np.testing.assert_allclose(f.boxes[0, 2:], truth[2:], atol=1e-6)  # straight walk: exact
    assert np.isnan(f.boxes[0, :2]).all()
    np.testing.assert_array_equal(f.present[1], w.present[1])
    assert fill_gaps(_pair(np.ones(10, bool))).present.all()


def test_only_gaps_up_to_max_seconds_are_filled():
    seen = np.ones(12, bool)
    seen[[2]] = False  # sightings at frames 1 and 3: 6 source frames, 0.6 s apart at 10 fps
    seen[[6, 7, 8]] = False  # sightings at 5 and 9: 1.2 s apart
    w = _pair(seen)
    assert fill_gaps(w, 0).present[0].sum() == 8
    np.testing.assert_array_equal(fill_gaps(w, 0.6).present[0, [2, 6]], [True, False])
    assert fill_gaps(w, 1.2).present[0].all()
    assert fill_gaps(w, np.inf).present[0].all()


def test_scores_are_interpolated_and_the_result_is_a_valid_window():
    seen = np.array([1, 0, 0, 1], bool)
    w = _pair(seen)
    scores = np.array([[0.9, np.nan, np.nan, 0.6], [1, 1, 1, 1]], np.float32)
    w = TrackWindow(
        boxes=w.boxes,
        present=w.present,
        person_ids=w.person_ids,
        frames=w.frames,
        scores=scores,
        fps=w.fps,
        units="meters",
    )
    np.testing.assert_allclose(fill_gaps(w).scores[0], [0.9, 0.8, 0.7, 0.6], atol=1e-6)


def test_a_panorama_track_is_interpolated_the_short_way_round_the_seam():
    W = 100.0
    boxes = np.full((1, 3, 4), np.nan, np.float32)
    boxes[0, 0] = [96, 10, 98, 20]  # just left of the seam
    boxes[0, 2] = [2, 10, 4, 20]  # just right of it, two frames later
    w = TrackWindow(
        boxes=boxes,
        present=[[True, False, True]],
        person_ids=[7],
        frames=[0, 1, 2],
        image_size=(W, 50),
        wrap=True,
        fps=15.0,
    )
    mid = fill_gaps(w).boxes[0, 1]
    assert abs((mid[0] + mid[2]) / 2 - 100.0) < 1e-4  # on the seam, not across the image


def test_bad_max_seconds_and_a_window_without_fps_are_refused():
    w = _pair(np.array([1, 0, 1], bool))
    for bad in (-1.0, float("nan")):
        with pytest.raises(WindowError, match="max_seconds"):
            fill_gaps(w, bad)
    no_fps = _pair(np.array([1, 0, 1], bool), fps=None)
    with pytest.raises(WindowError, match="no fps"):
        fill_gaps(no_fps, 1.0)
    assert fill_gaps(no_fps).present.all()  # every gap needs no clock


def test_a_missed_box_no_longer_reads_as_the_person_being_away():
    """The track distance counts a frame where one of two people has no box as the cut-off
    (1); filled, a pair walking together with 30 % of one track missed reads as close as
    with no box missed."""
    seen = np.ones(15, bool)
    seen[[1, 3, 4, 8, 10, 12]] = False
    w = _pair(seen, apart=0.5)
    full = track_distance(_pair(np.ones(15, bool), apart=0.5))[0, 1]
    assert track_distance(w)[0, 1] > full + 0.15
    assert track_distance(fill_gaps(w))[0, 1] == pytest.approx(full, abs=1e-6)


@pytest.fixture()
def tiny_checkpoint(tmp_path):
    torch.manual_seed(0)
    net = GroupDetectorNet(DetectorConfig(dim=16, heads=4, layers=2, lstm_hidden=8))
    return save_checkpoint(tmp_path / "tiny.pt", net, k_mode="linkage")


def test_the_detector_reads_a_window_as_its_filled_copy(tiny_checkpoint):
    seen = np.ones(15, bool)
    seen[[2, 5, 6, 9]] = False
    w = _pair(seen)
    plain = load_detector(str(tiny_checkpoint))
    filled = load_detector(f"{tiny_checkpoint}#fill_gaps=inf")
    assert plain.config.fill_gaps == 0 and filled.config.fill_gaps == np.inf
    np.testing.assert_allclose(
        filled.predict(w).affinity, plain.predict(fill_gaps(w)).affinity, atol=1e-6
    )
    assert not np.allclose(plain.predict(w).affinity, filled.predict(w).affinity, atol=1e-4)
    short = load_detector(f"{tiny_checkpoint}#fill_gaps=0.1")  # gaps here are 0.6-0.9 s
    np.testing.assert_allclose(short.predict(w).affinity, plain.predict(w).affinity, atol=1e-6)
    with pytest.raises(GroupdetError, match="fill_gaps"):
        load_detector(f"{tiny_checkpoint}#fill_gaps=soon")


def test_the_setting_is_kept_in_a_checkpoint(tiny_checkpoint, tmp_path):
    ckpt = load_checkpoint(tiny_checkpoint)
    assert ckpt.config.fill_gaps == 0.0
    from dataclasses import replace

    net = replace(ckpt, config=replace(ckpt.config, fill_gaps=1.5)).build()
    again = load_checkpoint(save_checkpoint(tmp_path / "filled.pt", net, k_mode="linkage"))
    assert again.config.fill_gaps == 1.5
    assert Detector.from_checkpoint(again).config.fill_gaps == 1.5
