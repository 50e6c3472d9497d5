"""Inference: deterministic groups, batched == single, confidences, k modes, specs."""

import numpy as np
import pytest
import torch

from groupdet.checkpoint import save_checkpoint
from groupdet.clustering import spectral_clustering, threshold_components
from groupdet.detector import (
    Detector,
    choose_k,
    count_components,
    load_detector,
    person_confidence,
    pretrained_path,
)
from groupdet.errors import GroupdetError
from groupdet.grouper import Grouper
from groupdet.nn import DetectorConfig, GroupDetectorNet, collate
from groupdet.nn.synthetic import random_walk_windows

TINY = DetectorConfig(dim=16, heads=4, layers=2, lstm_hidden=8)


@pytest.fixture(scope="module")
def detector():
    torch.manual_seed(0)
    return Detector(GroupDetectorNet(TINY))


def test_detector_is_a_grouper_and_batched_equals_single(detector):
    assert isinstance(detector, Grouper)
    ws = random_walk_windows(np.random.default_rng(0), 12, (1, 14))
    many = detector.predict_many(ws)
    for w, p in zip(ws, many):
        one = detector.predict(w)
        np.testing.assert_array_equal(one.labels, p.labels)
        np.testing.assert_allclose(one.affinity, p.affinity, atol=1e-5)
        assert (
            p.labels.shape == (w.n,) and p.scores.shape == (w.n,) and p.affinity.shape == (w.n, w.n)
        )
        assert np.all((p.scores >= 0) & (p.scores <= 1))
        np.testing.assert_allclose(np.diag(p.affinity), 1.0)


def test_batched_equals_single_for_windows_of_other_lengths(detector):
    """Windows of 3-16 frames in one batch (a sequence's or an episode's first windows are
    shorter): each is grouped as if alone, not as a longer window with leading gaps."""
    rng = np.random.default_rng(5)
    ws = [random_walk_windows(rng, 1, (2, 9), T=int(T))[0] for T in rng.integers(3, 17, 14)]
    assert len({w.T for w in ws}) > 3
    for w, p in zip(ws, detector.predict_many(ws)):
        one = detector.predict(w)
        np.testing.assert_allclose(one.affinity, p.affinity, atol=1e-5)
        np.testing.assert_allclose(one.scores, p.scores, atol=1e-5)
        np.testing.assert_array_equal(one.labels, p.labels)


def test_predictions_are_deterministic(detector):
    w = random_walk_windows(np.random.default_rng(1), 1, 9)[0]
    a, b = detector.predict(w), detector.predict(w)
    np.testing.assert_array_equal(a.labels, b.labels)
    np.testing.assert_array_equal(a.affinity, b.affinity)


def test_thread_setting_is_restored(detector):
    before = torch.get_num_threads()
    detector.predict(random_walk_windows(np.random.default_rng(2), 1, 5)[0])
    assert torch.get_num_threads() == before


def test_person_confidence_hand_computed():
    a = np.array([[1, 0.9, 0.7, 0.1], [0.9, 1, 0.5, 0.2], [0.7, 0.5, 1, 0.3], [0.1, 0.2, 0.3, 1]])
    labels = np.array([0, 0, 0, 1])
    got = person_confidence(a, labels)
    np.testing.assert_allclose(
        got, [(0.9 + 0.7) / 2, (0.9 + 0.5) / 2, (0.7 + 0.5) / 2, 1 - 0.3], rtol=1e-6
    )
    np.testing.assert_array_equal(person_confidence(np.ones((1, 1)), np.zeros(1, np.int64)), [1.0])


def test_choose_k_modes():
    a = np.full((4, 4), 0.05)
    a[:2, :2] = 0.95
    np.fill_diagonal(a, 1.0)
    assert choose_k(a, 2.6, "count") == 3
    assert choose_k(a, -4.0, "count") == 1
    assert choose_k(a, 99.0, "count") == 4
    assert choose_k(a, 0.0, "components") == 3  # {0, 1}, {2}, {3}
    # Normalized eigenvalues 1, 0.864, 0.826, 0.024: the largest gap is after the third.
    assert choose_k(a, 0.0, "eigengap") == 3
    assert choose_k(a, 99.0, "eigengap") == 3  # the count is not read
    assert (
        choose_k(np.eye(5), 1.0, "eigengap") == 5
        and choose_k(np.ones((5, 5)), 5.0, "eigengap") == 1
    )
    assert (
        choose_k(np.ones((1, 1)), 3.0, "eigengap") == 1
        and choose_k(np.ones((0, 0)), 3.0, "count") == 0
    )


def test_load_detector_from_path_and_spec_suffix(tmp_path):
    torch.manual_seed(0)
    path = save_checkpoint(tmp_path / "m.pt", GroupDetectorNet(TINY), k_mode="eigengap")
    det = load_detector(str(path))
    assert det.k_mode == "eigengap"
    assert load_detector(f"{path}#components").k_mode == "components"
    with pytest.raises(GroupdetError, match="after '#'"):
        load_detector(f"{path}#median")
    # #linkage@CUT: average linkage at that cut, the network unchanged.
    cut = load_detector(f"{path}#linkage@0.7")
    assert (
        cut.k_mode == "linkage" and cut.config.linkage_cut == 0.7 and det.config.linkage_cut == 0.5
    )
    w = random_walk_windows(np.random.default_rng(6), 1, 9)[0]
    aff = det.predict(w).affinity
    np.testing.assert_array_equal(cut.predict(w).affinity, aff)
    from groupdet.clustering import average_linkage

    np.testing.assert_array_equal(cut.predict(w).labels, average_linkage(aff, 0.7))
    for bad in ("linkage@1.5", "linkage@0", "linkage@x", "linkage@0.6#count"):
        with pytest.raises(GroupdetError, match="after '#'"):
            load_detector(f"{path}#{bad}")
    with pytest.raises(GroupdetError, match="no such file"):
        load_detector(str(tmp_path / "missing.pt"))


@pytest.mark.skipif(not pretrained_path().is_file(), reason="shipped checkpoint not built yet")
def test_pretrained_groups_a_ucy_scene():
    from groupdet.datasets.spec import load_samples
    from groupdet.metrics import GroupingScores

    det = load_detector("pretrained")
    samples = load_samples("ucy:zara01")[:40]
    scores = GroupingScores()
    for s, p in zip(samples, det.predict_many([s.window for s in samples])):
        scores.add(p.labels, s.window.groups)
    # trained on UCY: clearly better than putting everyone alone on windows with groups
    assert scores.summary(labelled_groups_only=True)["group_match"]["2/3"]["f1"] > 0.5


def test_count_components_matches_scipy():
    rng = np.random.default_rng(0)
    for n in (1, 2, 7, 30):
        for p in (0.02, 0.1, 0.3):
            a = rng.random((n, n)) < p
            a = a | a.T
            want = int(threshold_components(np.where(a, 0.0, 1.0), 0.5).max()) + 1
            assert count_components(a) == want
    chain = np.eye(6, k=1, dtype=bool)  # 0-1-2-3-4-5, labels must travel the whole chain
    assert count_components(chain) == 1


@pytest.fixture
def one_thread():
    """The reference network at one torch thread, like the detector (restored afterwards)."""
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(old)


@pytest.mark.parametrize("k_mode", ["count", "components", "eigengap"])
def test_detector_matches_the_reference_network(k_mode, one_thread):
    """The inference path (blocked edge stream, fused ops) gives the reference network's
    affinities within float rounding and the same groups."""
    torch.manual_seed(1)
    net = GroupDetectorNet(DetectorConfig(dim=32, heads=4, layers=2))
    det = Detector(net, k_mode=k_mode)
    ws = random_walk_windows(np.random.default_rng(3), 10, (2, 25)) + random_walk_windows(
        np.random.default_rng(4), 1, 120
    )
    for w, p in zip(ws, det.predict_many(ws)):
        b = collate([w], net.config)
        with torch.no_grad():
            ref = net.forward_reference(b.x, b.dist, b.mask)
        a = ref.affinity[0].numpy()
        a = (a + a.T) * np.float32(0.5)
        np.fill_diagonal(a, 1.0)
        np.testing.assert_allclose(p.affinity, a, atol=1e-5, rtol=0)
        k = choose_k(a, float(ref.count[0]), k_mode)
        np.testing.assert_array_equal(p.labels, spectral_clustering(a, k=k))


def test_single_window_path_matches_the_reference_network(one_thread):
    """``predict`` of one window (no padding, no collate) gives the reference network's
    affinities and count within float rounding and the same groups."""
    torch.manual_seed(2)
    net = GroupDetectorNet(DetectorConfig(dim=32, heads=4, layers=2))
    det = Detector(net, k_mode="count")
    for w in random_walk_windows(np.random.default_rng(5), 8, (1, 30)):
        ((aff, count),) = det.forward_windows([w])
        b = collate([w], net.config)
        with torch.no_grad():
            ref = net.forward_reference(b.x, b.dist, b.mask)
        a = ref.affinity[0].numpy()
        a = (a + a.T) * np.float32(0.5)
        np.fill_diagonal(a, 1.0)
        assert aff.dtype == np.float32
        np.testing.assert_allclose(aff, a, atol=1e-5, rtol=0)
        assert abs(count - float(ref.count[0])) < 1e-4
        np.testing.assert_array_equal(
            det.predict(w).labels,
            spectral_clustering(a, k=choose_k(a, float(ref.count[0]), "count")),
        )


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (
            {"k_mode": "spectral"},
            "Detector.k_mode: expected one of 'count', 'eigengap', 'components', 'linkage', got 'spectral'",
        ),
        ({"batch_size": 0}, "Detector.batch_size: expected an integer >= 1, got 0"),
        ({"threads": 0}, "Detector.threads: expected None or an integer >= 1, got 0"),
    ],
)
def test_detector_options_are_checked(kwargs, match):
    from groupdet.errors import ConfigError

    net = GroupDetectorNet(DetectorConfig(dim=8, heads=2, layers=1, lstm_hidden=4))
    with pytest.raises(ConfigError, match=match):
        Detector(net, **kwargs)
    assert Detector(net, threads=None).threads is None


def _nets(*seeds, config=TINY):
    out = []
    for s in seeds:
        torch.manual_seed(s)
        out.append(GroupDetectorNet(config))
    return out


def test_an_ensemble_averages_its_members_affinities_and_counts():
    a, b = _nets(0, 1)
    ws = random_walk_windows(np.random.default_rng(3), 10, (1, 12))
    ens, da, db = Detector([a, b], k_mode="linkage"), Detector(a), Detector(b)
    raw, ra, rb = ens.forward_windows(ws), da.forward_windows(ws), db.forward_windows(ws)
    for w, (aff, count), (aa, ca), (ab, cb) in zip(ws, raw, ra, rb):
        np.testing.assert_allclose(aff, (aa + ab) / 2, atol=1e-6)
        assert count == pytest.approx((ca + cb) / 2, abs=1e-6)
        assert w.n == 1 or not np.allclose(
            aa, ab
        )  # the members differ, so the mean says something of both
    # Batched and one-window paths agree; the members' order does not matter, bit for bit.
    for w, p in zip(ws, ens.predict_many(ws)):
        one = ens.predict(w)
        np.testing.assert_array_equal(one.labels, p.labels)
        np.testing.assert_allclose(one.affinity, p.affinity, atol=1e-5)
    swapped = Detector([b, a], k_mode="linkage")
    for (x, cx), (y, cy) in zip(raw, swapped.forward_windows(ws)):
        np.testing.assert_array_equal(x, y)
        assert cx == cy
    # An ensemble of one network is that network, bit for bit.
    for (x, cx), (y, cy) in zip(Detector([a]).forward_windows(ws), ra):
        np.testing.assert_array_equal(x, y)
        assert cx == cy


def test_an_ensemble_with_the_ground_symmetry_averages_every_member_and_image():
    a, b = _nets(0, 1)
    from groupdet.symmetry import ground_views

    w = random_walk_windows(np.random.default_rng(4), 1, 7)[0]
    w = type(w)(**{**w.__dict__, "units": "meters", "image_size": None})
    got, _ = Detector([a, b], symmetry="ground").forward_windows([w])[0]
    views = ground_views(w)
    parts = [aff for d in (Detector(a), Detector(b)) for aff, _ in d.forward_windows(views)]
    np.testing.assert_allclose(got, np.mean(parts, axis=0), atol=1e-6)


def test_ensemble_spec_loads_members_and_picks_the_majority_k_rule(tmp_path):
    from groupdet.detector import load_ensemble
    from groupdet.registry import load_grouper

    a, b, c = _nets(0, 1, 2)
    pa = save_checkpoint(tmp_path / "a.pt", a, k_mode="count")
    pb = save_checkpoint(tmp_path / "b.pt", b, k_mode="linkage", symmetry="ground")
    pc = save_checkpoint(tmp_path / "c.pt", c, k_mode="linkage")
    det = load_grouper(f"ensemble:{pa},{pb},{pc}")
    assert (
        len(det.nets) == 3 and det.k_mode == "linkage" and det.symmetry == "none"
    )  # 2 of 3 votes; the first's symmetry
    assert load_ensemble(f"ensemble:{pa},{pb}").k_mode == "count"  # a tie: the first member's
    opt = load_grouper(f"ensemble:{pb},{pa}#components#symmetry=none")
    assert opt.k_mode == "components" and opt.symmetry == "none"
    w = random_walk_windows(np.random.default_rng(5), 1, 6)[0]
    want = Detector([a, b, c], k_mode="linkage").predict(w)
    np.testing.assert_array_equal(det.predict(w).labels, want.labels)
    np.testing.assert_array_equal(det.predict(w).affinity, want.affinity)
    with pytest.raises(GroupdetError, match="two or more"):
        load_ensemble(f"ensemble:{pa}")
    with pytest.raises(GroupdetError, match="no such file"):
        load_ensemble(f"ensemble:{pa},{tmp_path / 'missing.pt'}")
    with pytest.raises(GroupdetError, match="after '#'"):
        load_ensemble(f"ensemble:{pa},{pb}#median")
    other = save_checkpoint(
        tmp_path / "wide.pt",
        _nets(3, config=DetectorConfig(dim=8, heads=2, layers=1, lstm_hidden=8))[0],
    )
    with pytest.raises(GroupdetError, match="wide.pt.*another config"):
        load_ensemble(f"ensemble:{pa},{other}")
    with pytest.raises(Exception, match="share one architecture"):
        Detector([a, _nets(3, config=DetectorConfig(dim=8, heads=2, layers=1, lstm_hidden=8))[0]])
