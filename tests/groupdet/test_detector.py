"""Inference: deterministic groups, batched == single, confidences, k modes, specs."""

import numpy as np
import pytest
import torch

from groupdet.checkpoint import save_checkpoint
from groupdet.errors import GroupdetError
from groupdet.clustering import spectral_clustering, threshold_components
from groupdet.detector import Detector, choose_k, count_components, load_detector, person_confidence, pretrained_path
from groupdet.nn import DetectorConfig, GroupDetectorNet, collate
from groupdet.nn.synthetic import random_walk_windows
from groupdet.grouper import Grouper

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
        assert p.labels.shape == (w.n,) and p.scores.shape == (w.n,) and p.affinity.shape == (w.n, w.n)
        assert np.all((p.scores >= 0) & (p.scores <= 1))
        np.testing.assert_allclose(np.diag(p.affinity), 1.0)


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
    np.testing.assert_allclose(got, [(0.9 + 0.7) / 2, (0.9 + 0.5) / 2, (0.7 + 0.5) / 2, 1 - 0.3], rtol=1e-6)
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
    assert choose_k(np.eye(5), 1.0, "eigengap") == 5 and choose_k(np.ones((5, 5)), 5.0, "eigengap") == 1
    assert choose_k(np.ones((1, 1)), 3.0, "eigengap") == 1 and choose_k(np.ones((0, 0)), 3.0, "count") == 0


def test_load_detector_from_path_and_spec_suffix(tmp_path):
    torch.manual_seed(0)
    path = save_checkpoint(tmp_path / "m.pt", GroupDetectorNet(TINY), k_mode="eigengap")
    det = load_detector(str(path))
    assert det.k_mode == "eigengap"
    assert load_detector(f"{path}#components").k_mode == "components"
    with pytest.raises(GroupdetError, match="after '#'"):
        load_detector(f"{path}#median")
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
    ws = random_walk_windows(np.random.default_rng(3), 10, (2, 25)) + random_walk_windows(np.random.default_rng(4), 1, 120)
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
        (aff, count), = det.forward_windows([w])
        b = collate([w], net.config)
        with torch.no_grad():
            ref = net.forward_reference(b.x, b.dist, b.mask)
        a = ref.affinity[0].numpy()
        a = (a + a.T) * np.float32(0.5)
        np.fill_diagonal(a, 1.0)
        assert aff.dtype == np.float32
        np.testing.assert_allclose(aff, a, atol=1e-5, rtol=0)
        assert abs(count - float(ref.count[0])) < 1e-4
        np.testing.assert_array_equal(det.predict(w).labels, spectral_clustering(a, k=choose_k(a, float(ref.count[0]), "count")))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"k_mode": "spectral"}, "Detector.k_mode: expected one of 'count', 'eigengap', 'components', 'linkage', got 'spectral'"),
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
