"""Baselines: behaviour on synthetic scenes with known groups, invariances, registry."""

import numpy as np
import pytest

from groupdet.baselines import (
    BASELINES,
    CoherentBaseline,
    GIoUBaseline,
    ProximityBaseline,
    ThresholdBaseline,
    make_baseline,
    pair_distance,
    pair_stats,
    person_confidence,
)
from groupdet.errors import SpecError
from groupdet.grouper import Grouper
from groupdet.tracks import TrackWindow

BOX = 0.6  # meters, as the ETH/UCY world mode


def scene(tracks, T=15, fps=2.5, box=BOX, present=None, groups=None, **kw):
    """A meters window from centre tracks: list of (start_xy, velocity_xy) per person, one
    box per annotation step (``fps`` steps per second), frames numbered as video frames
    10 apart (as the UCY loader does), so the window's fps is 10 x ``fps``."""
    t = np.arange(T) / fps
    c = np.array(
        [[np.add(p, np.multiply(v, tt)) for tt in t] for p, v in tracks], float
    )  # [n, T, 2]
    h = box / 2
    boxes = np.concatenate([c - h, c + h], axis=-1)
    n = len(tracks)
    present = np.ones((n, T), bool) if present is None else present
    args = dict(units="meters", fps=10 * fps)
    args.update(kw)
    return TrackWindow(boxes, present, np.arange(n), np.arange(T) * 10, groups=groups, **args)


def walking_scene():
    """Pair A walking right together, triple B walking up together, a loner C walking left
    near the pair at the key frame, and a standing pair D."""
    return scene(
        [
            ((0.0, 0.0), (1.3, 0.0)),  # A
            ((0.0, 0.75), (1.3, 0.0)),  # A
            ((10.0, -8.0), (0.0, 1.2)),  # B
            ((10.7, -8.0), (0.0, 1.2)),  # B
            ((11.4, -8.0), (0.0, 1.2)),  # B
            ((30.0, 3.5), (-1.3, 0.0)),  # C: crosses A's path, 2.8 m away at most at the end
            ((-8.0, -8.0), (0.0, 0.0)),  # D
            ((-8.0, -7.3), (0.0, 0.0)),  # D
        ],
        groups=[0, 0, 1, 1, 1, 2, 3, 3],
    )


def partition(labels):
    labels = np.asarray(labels)
    return labels[:, None] == labels[None, :]


ALL = [GIoUBaseline(), ProximityBaseline(), CoherentBaseline(), ThresholdBaseline()]
IDS = [b.name for b in ALL]


@pytest.mark.parametrize("grouper", ALL, ids=IDS)
def test_recovers_clear_groups(grouper):
    w = walking_scene()
    pred = grouper.predict(w)
    np.testing.assert_array_equal(partition(pred.labels), partition(w.groups))
    assert isinstance(grouper, Grouper)


@pytest.mark.parametrize("grouper", ALL, ids=IDS)
def test_prediction_contract_and_determinism(grouper):
    w = walking_scene()
    a, b = grouper.predict(w), grouper.predict(w)
    np.testing.assert_array_equal(a.labels, b.labels)
    np.testing.assert_array_equal(a.scores, b.scores)
    assert a.labels.dtype == np.int64 and a.scores.dtype == np.float32
    assert sorted(set(a.labels.tolist())) == list(range(a.num_groups))
    assert a.labels[0] == 0  # canonical order
    assert ((a.scores >= 0) & (a.scores <= 1)).all()
    aff = a.affinity
    assert aff.shape == (w.n, w.n) and aff.dtype == np.float32
    np.testing.assert_array_equal(aff, aff.T)
    assert ((aff >= 0) & (aff <= 1)).all() and (np.diag(aff) == 1).all()
    many = grouper.predict_many([w, w.subset([0, 1])])
    np.testing.assert_array_equal(many[0].labels, a.labels)
    assert len(many[1].labels) == 2


@pytest.mark.parametrize("grouper", ALL, ids=IDS)
def test_empty_and_single_person_windows(grouper):
    w = walking_scene()
    for sub in ([], [3]):
        pred = grouper.predict(w.subset(sub))
        assert pred.labels.tolist() == [0] * len(sub)
        assert pred.scores.shape == (len(sub),)


@pytest.mark.parametrize("grouper", ALL, ids=IDS)
def test_units_do_not_matter(grouper):
    """Every baseline measures in body widths (or GIoU): meters x 40 = pixels, same groups."""
    w = walking_scene()
    px = TrackWindow(
        w.boxes * 40 + 1000, w.present, w.person_ids, w.frames, image_size=(4000, 2000), fps=w.fps
    )
    np.testing.assert_array_equal(grouper.predict(px).labels, grouper.predict(w).labels)


@pytest.mark.parametrize("grouper", ALL, ids=IDS)
def test_panorama_seam(grouper):
    """Rolling a panorama so a group straddles the seam changes nothing when wrap=True."""
    w = walking_scene()
    boxes = w.boxes * 40 + np.array([1400, 1000, 1400, 1000], np.float32)  # x in [1000, 3000]
    W = 3760.0
    base = TrackWindow(
        boxes, w.present, w.person_ids, w.frames, image_size=(W, 2000), fps=w.fps, wrap=True
    )
    # Shift so pair A's two boxes (x about 1376-2100) sit left and right of the seam... move
    # everything so that x of person 0 at the key frame maps near W - 10.
    shift = W - 10 - float(boxes[0, -1, 2])
    rolled = boxes.copy()
    cx = (rolled[..., 0] + rolled[..., 2]) / 2
    new_cx = np.mod(cx + shift, W)
    rolled[..., 0] += new_cx - cx
    rolled[..., 2] += new_cx - cx
    rw = TrackWindow(
        rolled, w.present, w.person_ids, w.frames, image_size=(W, 2000), fps=w.fps, wrap=True
    )
    ref = grouper.predict(base).labels
    np.testing.assert_array_equal(partition(grouper.predict(rw).labels), partition(ref))
    np.testing.assert_array_equal(partition(ref), partition(w.groups))


def test_pair_stats_hand_computed():
    # Two people 1.2 m apart (2 body widths), both walking 1 m/s in x; a third walking
    # 1 m/s in y from 3.6 m away, absent in the first frame.
    present = np.ones((3, 4), bool)
    present[2, 0] = False
    w = scene(
        [((0, 0), (1, 0)), ((0, 1.2), (1, 0)), ((3.6, 0), (0, 1))], T=4, fps=2.0, present=present
    )
    st = pair_stats(w)
    np.testing.assert_allclose(st.distance[0, 1], 2.0, rtol=1e-5)
    assert st.co_frames[0, 2] == 3 and st.co_frames[0, 1] == 4
    np.testing.assert_allclose(st.velocity[0, 1:], [[1, 0]] * 3, rtol=1e-5, atol=1e-6)
    assert np.isnan(st.velocity[0, 0]).all() and np.isnan(st.velocity[2, :2]).all()
    np.testing.assert_allclose(st.velocity_difference[0, 1], 0.0, atol=1e-5)
    # |(1,0) - (0,1)| = sqrt(2) m/s = sqrt(2)/0.6 bw/s over the frames both are known
    np.testing.assert_allclose(st.velocity_difference[0, 2], np.sqrt(2) / 0.6, rtol=1e-5)
    d02 = np.mean([np.hypot(3.6 - t / 2, t / 2) for t in (1, 2, 3)]) / 0.6
    np.testing.assert_allclose(st.distance[0, 2], d02, rtol=1e-5)
    np.testing.assert_array_equal(st.distance, st.distance.T)


def _reference_distance(w):
    """The mean centre distance in body widths, written out plainly (every frame and pair,
    NaN-free where both are present)."""
    b = w.boxes.astype(np.float64)
    ct = np.transpose(
        np.stack([(b[..., 0] + b[..., 2]) / 2, (b[..., 1] + b[..., 3]) / 2], -1), (1, 0, 2)
    )
    dx = ct[:, :, None, 0] - ct[:, None, :, 0]
    if w.wrap:
        dx = dx - w.image_size[0] * np.round(dx / w.image_size[0])
    dy = ct[:, :, None, 1] - ct[:, None, :, 1]
    wt = (b[..., 2] - b[..., 0]).T
    scale = (wt[:, :, None] + wt[:, None, :]) / 2
    both = w.present.T[:, :, None] & w.present.T[:, None, :]
    with np.errstate(invalid="ignore", divide="ignore"):
        dist = np.where(both, np.hypot(dx, dy) / np.where(both, scale, 1.0), 0.0)
        co = both.sum(axis=0)
        mean = np.where(co > 0, dist.sum(axis=0) / np.maximum(co, 1), np.inf)
    np.fill_diagonal(mean, 0.0)
    return mean


def test_pair_distance_and_proximity_affinity_are_the_full_readings_bit_for_bit():
    """The blend's fast path (distances only, no clustering) gives the same bits as the
    plain formula and as :meth:`ProximityBaseline.predict`, gaps and panoramas included."""
    from groupdet.nn.synthetic import random_walk_window

    rng = np.random.default_rng(3)
    windows = [random_walk_window(rng, n, gap_rate=0.3) for n in (0, 1, 2, 7, 30)]
    present = np.ones((3, 6), bool)
    present[0, 1:3] = False
    present[1, :4] = False  # 0 and 1 seen together in the last two frames only
    windows.append(
        scene([((0, 0), (1, 0)), ((0, 1), (1, 0)), ((3, 0), (0, 1))], T=6, present=present)
    )
    pano = random_walk_window(rng, 9, units="pixels", gap_rate=0.2)
    W = 3760
    pano = TrackWindow(
        pano.boxes * 40.0 + [W - 300, 0, W - 300, 0],
        pano.present,
        pano.person_ids,
        pano.frames,
        image_size=(W, 480),
        fps=pano.fps,
        wrap=True,
    )
    windows.append(pano)
    rule = ProximityBaseline(threshold=2.25)
    for w in windows:
        d = pair_distance(w)
        assert d.tobytes() == _reference_distance(w).tobytes()
        assert d.tobytes() == pair_stats(w).distance.tobytes()
        assert rule.affinity(w).tobytes() == rule.predict(w).affinity.tobytes()
    assert pair_stats(windows[5]).co_frames[0, 1] == 2


def test_velocity_across_a_gap_uses_the_previous_box():
    present = np.array([[True, False, True, True], [True] * 4])
    w = scene([((0, 0), (1, 0)), ((0, 5), (1, 0))], T=4, fps=1.0, present=present)
    np.testing.assert_allclose(pair_stats(w).velocity[0, 2], [1.0, 0.0])  # 2 m over 2 s


def test_velocity_weight_splits_people_passing_each_other():
    # Two people cross at 1 m lateral offset, walking in opposite directions.
    w = scene([((-4.0, 0.0), (1.3, 0.0)), ((4.0, 1.0), (-1.3, 0.0))], T=7, fps=2.5)
    # mean distance about 4.9 m = 8.2 bw; velocity difference 2.6 m/s = 4.3 bw/s
    near = ThresholdBaseline(threshold=10.0, velocity_weight=0.0).predict(w).labels
    split = ThresholdBaseline(threshold=10.0, velocity_weight=1.0).predict(w).labels
    assert near.tolist() == [0, 0] and split.tolist() == [0, 1]
    # coherent filtering: neighbours, but their velocities anti-correlate
    assert CoherentBaseline(k=1, max_distance=float("inf")).predict(w).labels.tolist() == [0, 1]


def test_coherent_requires_invariant_neighbours():
    # Two pairs walking the same way, 2 m apart: all velocities correlate perfectly, so
    # only the neighbourhood decides. With k = 1 each person's neighbour is its partner;
    # with k = 2 person 0's second neighbour is person 2 (2.0 m, person 3 is 2.09 m away).
    w = scene(
        [((0, 0), (1, 0)), ((0, 0.7), (1, 0)), ((2.0, 0.0), (1, 0)), ((2.0, -0.6), (1, 0))], T=6
    )
    assert CoherentBaseline(k=1, max_distance=10.0).predict(w).labels.tolist() == [0, 0, 1, 1]
    assert CoherentBaseline(k=2, max_distance=10.0).predict(w).labels.tolist() == [0, 0, 0, 0]
    # the distance gate (bw) cuts the link again
    assert CoherentBaseline(k=2, max_distance=3.0).predict(w).labels.tolist() == [0, 0, 1, 1]


def test_proximity_linkage_and_threshold():
    # A chain 0-1-2 with 1 m steps (1.67 bw): single linkage chains, average linkage of
    # the cluster {0, 1} to 2 is (2 + 1) m / 2 = 1.5 m = 2.5 bw.
    w = scene([((0, 0), (0, 0)), ((1, 0), (0, 0)), ((2, 0), (0, 0))], T=3)
    assert ProximityBaseline(threshold=2.0, linkage="single").predict(w).labels.tolist() == [
        0,
        0,
        0,
    ]
    assert ProximityBaseline(threshold=2.0, linkage="average").predict(w).labels.tolist() == [
        0,
        0,
        1,
    ]
    assert ProximityBaseline(threshold=1.5).predict(w).labels.tolist() == [0, 1, 2]


def test_giou_affinity_is_the_logistic_of_the_track_distance():
    w = walking_scene()
    g = GIoUBaseline(threshold=0.7, slope=0.05)
    from groupdet.distance import track_distance

    d = track_distance(w).astype(float)
    np.testing.assert_allclose(g.affinity(w), 1 / (1 + np.exp((d - 0.7) / 0.05)), rtol=1e-6)


def test_scores_follow_the_documented_confidence():
    a = np.array([[1, 0.8, 0.1], [0.8, 1, 0.3], [0.1, 0.3, 1.0]])
    np.testing.assert_allclose(
        person_confidence(a, np.array([0, 0, 1])), [0.8, 0.8, 0.7], rtol=1e-6
    )
    # key-frame box scores multiply in
    w = walking_scene()
    scores = np.ones((w.n, w.T), np.float32)
    scores[:, -1] = 0.5
    w2 = TrackWindow(
        w.boxes, w.present, w.person_ids, w.frames, scores=scores, units="meters", fps=w.fps
    )
    g = ThresholdBaseline()
    np.testing.assert_allclose(g.predict(w2).scores, 0.5 * g.predict(w).scores, rtol=1e-6)


def test_make_baseline_parses_parameters_and_rejects_bad_ones():
    b = make_baseline("proximity", {"threshold": "1.5", "linkage": "single"})
    assert b == ProximityBaseline(threshold=1.5, linkage="single")
    assert make_baseline("coherent", {"k": "3", "max_distance": "inf"}).k == 3
    assert make_baseline("giou", {"max_k": "4"}).max_k == 4
    assert set(BASELINES) == {"giou", "proximity", "coherent", "threshold"}
    with pytest.raises(
        SpecError,
        match="unknown baseline 'nope'; valid baselines: 'coherent', 'giou', 'proximity', 'threshold'",
    ):
        make_baseline("nope")
    with pytest.raises(SpecError, match="unknown baseline 'proximty'; did you mean 'proximity'"):
        make_baseline("proximty")
    with pytest.raises(
        SpecError,
        match="baseline:proximity.radius: unknown key 'radius'; expected one of 'linkage', 'threshold'",
    ):
        make_baseline("proximity", {"radius": "2"})
    with pytest.raises(
        SpecError,
        match="baseline:proximity.treshold: unknown key 'treshold'; did you mean 'threshold'",
    ):
        make_baseline("proximity", {"treshold": "2"})
    with pytest.raises(
        SpecError, match=r"baseline:coherent.k: expected an integer >= 1, got '2.5'"
    ):
        make_baseline("coherent", {"k": "2.5"})
    with pytest.raises(SpecError, match=r"baseline:coherent.k: expected an integer >= 1, got 0"):
        make_baseline("coherent", {"k": "0"})
    with pytest.raises(
        SpecError, match=r"baseline:threshold.threshold: expected a number in \(0, inf\), got -1.0"
    ):
        make_baseline("threshold", {"threshold": "-1"})
    with pytest.raises(
        SpecError, match=r"baseline:threshold.threshold: expected a number in \(0, inf\), got inf"
    ):
        make_baseline("threshold", {"threshold": "inf"})
    with pytest.raises(
        SpecError, match=r"baseline:giou.max_k: expected None or an integer >= 1, got 0"
    ):
        make_baseline("giou", {"max_k": "0"})
    assert make_baseline("giou", {"max_k": "none"}).max_k is None
    assert make_baseline("threshold", {"threshold": "2"}).threshold == 2.0
    assert isinstance(make_baseline("threshold", {"threshold": "2"}).threshold, float)
    with pytest.raises(
        SpecError,
        match="baseline:proximity.linkage: expected one of 'average', 'single', 'complete', got 'ward'",
    ):
        make_baseline("proximity", {"linkage": "ward"})
