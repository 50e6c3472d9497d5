"""The OSPA(2)-GIoU track distance: hand-computed cases and properties against a
plain-Python per-pair, per-frame reference (including the panorama seam)."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from groupdet.distance import (
    box_track_distance,
    giou,
    pairwise_giou,
    recency_weights,
    shared_track_distance,
    track_distance,
)
from groupdet.errors import ConfigError
from groupdet.nn import DetectorConfig
from groupdet.nn.features import edge_distance
from groupdet.tracks import TrackWindow, WindowError


# ----------------------------------------------------------------- reference
def giou_py(a, b):
    """GIoU of two xyxy boxes, plain Python floats."""
    iw = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    ih = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = iw * ih
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    hull = (max(a[2], b[2]) - min(a[0], b[0])) * (max(a[3], b[3]) - min(a[1], b[1]))
    return inter / union - (hull - union) / hull


def distance_py(window, halflife=0.0):
    """The OSPA(2)-GIoU formula of docs/detector.md, one pair and one frame at a time (frame
    t weighted by 2 ** (-(T - 1 - t) / halflife) for halflife > 0)."""
    n, T = window.n, window.T
    weight = [2.0 ** (-(T - 1 - t) / halflife) if halflife else 1.0 for t in range(T)]
    W = window.image_size[0] if window.wrap else None
    boxes = window.boxes.astype(float).tolist()
    present = window.present.tolist()
    d = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            total, frames = 0.0, 0
            for t in range(T):
                pi, pj = present[i][t], present[j][t]
                if not (pi or pj):
                    continue
                frames += weight[t]
                if pi and pj:
                    a, b = boxes[i][t], boxes[j][t]
                    g = giou_py(a, b)
                    if W is not None:
                        for s in (-W, W):
                            g = max(g, giou_py(a, [b[0] + s, b[1], b[2] + s, b[3]]))
                    total += weight[t] * (1.0 - g) / 2.0
                else:
                    total += weight[t]
            d[i][j] = total / frames if frames else 1.0
    return np.array(d).reshape(n, n)


# ----------------------------------------------------------------- strategies
@st.composite
def raw_tracks(draw, max_n=7, max_T=6, key_frame=True):
    """Boxes float32[n, T, 4] (NaN where absent) and presence bool[n, T] on a 64 x 64 image."""
    n = draw(st.integers(0, max_n))
    T = draw(st.integers(1, max_T))
    # Coordinates on a 1/8 grid are exact in float32, so the comparison with the float64
    # reference only sees rounding of products and quotients.
    q = st.integers(0, 8 * 64).map(lambda v: v / 8.0)
    size = st.integers(1, 8 * 24).map(lambda v: v / 8.0)
    boxes = np.zeros((n, T, 4), np.float32)
    for i in range(n):
        for t in range(T):
            x, y, w, h = draw(q), draw(q), draw(size), draw(size)
            boxes[i, t] = [x, y, x + w, y + h]
    present = np.array(
        draw(st.lists(st.lists(st.booleans(), min_size=T, max_size=T), min_size=n, max_size=n)),
        bool,
    ).reshape(n, T)
    if n and key_frame:
        present[:, -1] = True
    boxes[~present] = np.nan
    return boxes, present


@st.composite
def windows(draw, wrap=None):
    boxes, present = draw(raw_tracks())
    wrap = draw(st.booleans()) if wrap is None else wrap
    n, T = present.shape
    return TrackWindow(
        boxes, present, np.arange(n), np.arange(T), image_size=(64.0, 64.0), wrap=wrap
    )


SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(windows())
def test_matches_plain_python_reference(window):
    d = track_distance(window)
    assert d.shape == (window.n, window.n) and d.dtype == np.float32
    np.testing.assert_allclose(d, distance_py(window), atol=2e-6, rtol=0)


@SETTINGS
@given(windows())
def test_symmetric_zero_diagonal_in_unit_interval(window):
    d = track_distance(window)
    np.testing.assert_array_equal(d, d.T)
    np.testing.assert_array_equal(np.diag(d), 0)
    assert ((d >= 0) & (d <= 1)).all()


@SETTINGS
@given(windows(wrap=False))
def test_wrap_never_increases_the_distance(window):
    wrapped = TrackWindow(
        window.boxes,
        window.present,
        window.person_ids,
        window.frames,
        image_size=window.image_size,
        wrap=True,
    )
    assert (track_distance(wrapped) <= track_distance(window) + 1e-6).all()


@SETTINGS
@given(st.integers(1, 4), st.integers(1, 4), st.integers(0, 3), st.booleans(), st.data())
def test_tracks_that_never_coexist_are_exactly_one_apart(ta, tb, gap, wrap, data):
    # In a TrackWindow everyone shares the key frame, so test the raw-array function.
    T = ta + gap + tb
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    xy = rng.uniform(0, 30, (3, T, 2))
    boxes = np.concatenate([xy, xy + rng.uniform(1, 10, (3, T, 2))], -1).astype(np.float32)
    present = np.zeros((3, T), bool)
    present[0, :ta] = True
    present[1, ta + gap :] = True  # person 2 has no box at all
    boxes[~present] = np.nan
    d = box_track_distance(boxes, present, 64.0 if wrap else None)
    assert d[0, 1] == 1.0 and d[1, 0] == 1.0
    assert d[0, 2] == 1.0 and d[1, 2] == 1.0
    assert (np.diag(d) == 0).all()


@SETTINGS
@given(raw_tracks(key_frame=False), st.booleans())
def test_raw_function_with_arbitrary_presence_matches_reference(tracks, wrap):
    boxes, present = tracks
    n = present.shape[0]
    d = box_track_distance(boxes, present, 64.0 if wrap else None)
    for i in range(n):
        for j in range(n):
            if i == j:
                assert d[i, j] == 0
                continue
            either = present[i] | present[j]
            if not either.any():
                assert d[i, j] == 1.0
                continue
            costs = []
            for t in np.flatnonzero(either):
                if present[i, t] and present[j, t]:
                    a, b = boxes[i, t].tolist(), boxes[j, t].tolist()
                    g = giou_py(a, b)
                    if wrap:
                        g = max(
                            [g]
                            + [giou_py(a, [b[0] + s, b[1], b[2] + s, b[3]]) for s in (-64.0, 64.0)]
                        )
                    costs.append((1 - g) / 2)
                else:
                    costs.append(1.0)
            assert abs(d[i, j] - np.mean(costs)) < 2e-6


def test_hand_computed_half_overlap_with_a_gap():
    boxes = np.array([[[0, 0, 1, 1], [0, 0, 1, 1]], [[0, 0, 1, 1], [0.5, 0, 1.5, 1]]], np.float32)
    present = np.array([[True, True], [False, True]])
    w = TrackWindow(boxes, present, [7, 8], [10, 12], units="meters")
    # frame 12: IoU = 0.5 / 1.5, hull = union = 1.5 -> GIoU = 1/3, cost = 1/3; frame 10: 1.
    np.testing.assert_allclose(track_distance(w), [[0, 2 / 3], [2 / 3, 0]], atol=1e-6)


def test_hand_computed_seam():
    a = [1, 0, 11, 10]
    b = [91, 0, 99, 10]  # shifted by -100: [-9, 0, -1, 10], a gap of 2 to a
    boxes = np.array([[a], [b]], np.float32)
    kw = dict(present=np.ones((2, 1), bool), person_ids=[0, 1], frames=[0], image_size=(100, 50))
    # wrapped: inter 0, union 180, hull 20 x 10 = 200 -> GIoU -0.1 -> d = 0.55
    np.testing.assert_allclose(
        track_distance(TrackWindow(boxes, wrap=True, **kw))[0, 1], 0.55, atol=1e-6
    )
    # unwrapped: hull 98 x 10 = 980 -> GIoU = -800/980 -> d = (1 + 800/980) / 2
    np.testing.assert_allclose(
        track_distance(TrackWindow(boxes, wrap=False, **kw))[0, 1], (1 + 800 / 980) / 2, atol=1e-6
    )


def test_identical_tracks_zero_and_small_windows():
    boxes = np.tile(np.array([2, 3, 4, 8], np.float32), (2, 3, 1))
    w = TrackWindow(boxes, np.ones((2, 3), bool), [0, 1], range(3), units="meters")
    np.testing.assert_array_equal(track_distance(w), np.zeros((2, 2)))
    w1 = w.subset([0])
    assert track_distance(w1).shape == (1, 1) and track_distance(w1)[0, 0] == 0
    assert track_distance(w.subset([])).shape == (0, 0)


@pytest.mark.parametrize("wrap", [False, True])
def test_large_window_matches_reference_across_blocks(wrap):
    # n large enough that the computation runs in several row blocks.
    rng = np.random.default_rng(3)
    n, T, W = 60, 16, 3760.0
    xy = rng.uniform(0, W, (n, T, 2)).astype(np.float32)
    xy[..., 1] /= 8
    boxes = np.concatenate([xy, xy + rng.uniform(20, 600, (n, T, 2)).astype(np.float32)], -1)
    present = rng.random((n, T)) < 0.7
    present[:, -1] = True
    w = TrackWindow(boxes, present, np.arange(n), np.arange(T), image_size=(W, 480), wrap=wrap)
    np.testing.assert_allclose(track_distance(w), distance_py(w), atol=2e-5)


def test_giou_and_pairwise_giou():
    a = np.array([0, 0, 2, 2], np.float32)
    np.testing.assert_allclose(giou(a, a), 1.0)
    np.testing.assert_allclose(giou(a, np.array([3, 0, 5, 2])), -1 / 5)  # hull 10, union 8
    boxes = np.array([[[0, 0, 2, 2]], [[3, 0, 5, 2]], [[9, 0, 10, 2]]], np.float32)
    g = pairwise_giou(boxes, wrap_width=10.0)
    assert g.shape == (1, 3, 3)
    # Box 2 shifted by -10 is [-1, 0, 0, 2]: hull [-1, 2] x 2 = 6, union 6 -> GIoU 0.
    np.testing.assert_allclose(g[0, 0, 2], 0.0, atol=1e-6)


# ----------------------------------------------------------------- recency weighting
@SETTINGS
@given(windows(), st.sampled_from([0.5, 1.0, 2.0, 7.5]))
def test_recency_weighted_matches_plain_python_reference(window, halflife):
    d = track_distance(window, recency_halflife=halflife)
    assert d.dtype == np.float32
    np.testing.assert_allclose(d, distance_py(window, halflife), atol=3e-6, rtol=0)
    assert np.array_equal(d, d.T) and (np.diag(d) == 0).all()


def _walkers(T=15, split=10):
    """Six people in meters over T frames, walking along x at 1 m per frame, 0.5 m boxes:
    0 and 1 side by side all along (0.7 m apart), 2 and 3 side by side until frame ``split``
    and then 3 walking off sideways at 1.5 m per frame, 4 and 5 ten meters apart all along."""
    t = np.arange(T, dtype=np.float32)
    y = np.zeros((6, T), np.float32)
    y[1], y[2], y[3] = 0.7, 20.0, 20.7
    y[3] += np.float32(1.5) * np.clip(t - split + 1, 0, None)
    y[4], y[5] = 40.0, 50.0
    cx = np.broadcast_to(t, (6, T))
    boxes = np.stack([cx - 0.25, y - 0.25, cx + 0.25, y + 0.25], axis=-1).astype(np.float32)
    return TrackWindow(
        boxes, np.ones((6, T), bool), np.arange(6), np.arange(T), units="meters", fps=2.5
    )


def test_recency_weighting_sees_a_leaver_apart_where_the_uniform_mean_does_not():
    """Together for 10 frames, then apart for the last 5: the uniform mean (the paper's)
    puts the pair nearer to a pair that stayed together than to one that was always apart;
    weighted towards the key frame it puts them nearer to the one always apart."""
    w = _walkers()

    def verdict(d):
        together, apart, leaver = d[0, 1], d[4, 5], d[2, 3]
        return "apart" if leaver > (together + apart) / 2 else "together"

    assert verdict(track_distance(w)) == "together"
    assert verdict(track_distance(w, recency_halflife=2.0)) == "apart"
    # what the network reads follows the config
    d = edge_distance(w, DetectorConfig(recency_halflife=2.0))
    assert np.array_equal(d, track_distance(w, recency_halflife=2.0))
    assert np.array_equal(edge_distance(w, DetectorConfig()), track_distance(w))


def test_recency_weights_and_their_checks():
    assert recency_weights(4, 0.0) is None
    np.testing.assert_array_equal(recency_weights(4, 1.0), np.float32([0.125, 0.25, 0.5, 1.0]))
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="halflife"):
            recency_weights(4, bad)
    w = _walkers()
    with pytest.raises(WindowError, match="weights"):
        box_track_distance(w.boxes, w.present, weights=np.ones(3, np.float32))
    with pytest.raises(WindowError, match="weights"):
        box_track_distance(w.boxes, w.present, weights=np.zeros(w.T, np.float32))
    with pytest.raises(ConfigError, match="recency_halflife"):
        DetectorConfig(recency_halflife=-1.0)


# ------------------------------------------------------------ shared frames
def test_shared_frames_read_a_late_track_by_where_it_is():
    """``frames="shared"``: the hand case above, the late person read over frame 12 only."""
    boxes = np.array([[[0, 0, 1, 1], [0, 0, 1, 1]], [[0, 0, 1, 1], [0.5, 0, 1.5, 1]]], np.float32)
    present = np.array([[True, True], [False, True]])
    w = TrackWindow(boxes, present, [7, 8], [10, 12], units="meters")
    np.testing.assert_allclose(
        track_distance(w, frames="shared"), [[0, 1 / 3], [1 / 3, 0]], atol=1e-6
    )
    # Recency weights do not matter with one shared frame; tracks sharing none stay 1 apart.
    np.testing.assert_allclose(track_distance(w, 2.0, "shared")[0, 1], 1 / 3, atol=1e-6)
    # Tracks that share no frame stay 1 apart.
    apart = track_distance(w.subset([0]), frames="shared")
    assert apart.shape == (1, 1)
    no_overlap = shared_track_distance(boxes, np.array([[True, False], [False, True]]))
    assert no_overlap[0, 1] == no_overlap[1, 0] == 1.0
    with pytest.raises(ValueError, match="'union' or 'shared'"):
        track_distance(w, frames="both")


@pytest.mark.parametrize("wrap", [False, True])
@pytest.mark.parametrize("halflife", [0.0, 3.0])
def test_shared_frames_equal_the_union_where_everyone_is_seen_throughout(wrap, halflife):
    rng = np.random.default_rng(5)
    n, T = 7, 9
    xy = rng.uniform(0, 90, (n, T, 2)).astype(np.float32)
    boxes = np.concatenate([xy, xy + rng.uniform(5, 20, (n, T, 2)).astype(np.float32)], -1)
    w = TrackWindow(
        boxes, np.ones((n, T), bool), range(n), range(T), image_size=(100, 100), wrap=wrap
    )
    np.testing.assert_allclose(
        track_distance(w, halflife, "shared"), track_distance(w, halflife), atol=2e-6
    )
    # With a late start the shared reading is the union reading of the frames both are seen.
    present = np.ones((n, T), bool)
    present[0, :4] = False
    late = TrackWindow(boxes, present, range(n), range(T), image_size=(100, 100), wrap=wrap)
    got = track_distance(late, halflife, "shared")
    tail = TrackWindow(
        boxes[:, 4:], present[:, 4:], range(n), range(4, T), image_size=(100, 100), wrap=wrap
    )
    ref = track_distance(tail, halflife)  # same weights: the last frames' weights are the same
    np.testing.assert_allclose(got[0], ref[0], atol=2e-6)
    assert (got[0, 1:] <= track_distance(late, halflife)[0, 1:] + 1e-6).all()


def test_the_network_reads_shared_frames_for_pixel_windows_only():
    boxes = np.array([[[0, 0, 1, 1], [0, 0, 1, 1]], [[0, 0, 1, 1], [0.5, 0, 1.5, 1]]], np.float32)
    present = np.array([[True, True], [False, True]])
    config = DetectorConfig(pixel_distance_frames="shared")
    pix = TrackWindow(boxes, present, [7, 8], [10, 12], image_size=(10, 10))
    met = TrackWindow(boxes, present, [7, 8], [10, 12], units="meters")
    np.testing.assert_allclose(edge_distance(pix, config)[0, 1], 1 / 3, atol=1e-6)
    np.testing.assert_allclose(edge_distance(met, config)[0, 1], 2 / 3, atol=1e-6)
    np.testing.assert_allclose(edge_distance(pix, DetectorConfig())[0, 1], 2 / 3, atol=1e-6)
    with pytest.raises(ConfigError):
        DetectorConfig(pixel_distance_frames="both")
