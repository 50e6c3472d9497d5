"""``DetectorConfig.top_view_blend`` (recipe ``inference.top_view_blend``, model spec
``#top_view_blend=W``): windows given in meters are grouped by the network's affinity
averaged with ``baseline:proximity``'s, as ``blend:MODEL;baseline:proximity`` groups them;
windows in pixels are read by the network alone; training's selection reads the network."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from groupdet.baselines import ProximityBaseline
from groupdet.blend import Blend, top_view_affinity
from groupdet.checkpoint import save_checkpoint
from groupdet.detector import Detector, load_detector
from groupdet.errors import SpecError
from groupdet.nn import DetectorConfig, GroupDetectorNet
from groupdet.nn.synthetic import random_walk_windows
from groupdet.train import validate

TINY = DetectorConfig(dim=8, heads=2, layers=1, lstm_hidden=8)


def _windows(units, seed=3):
    return random_walk_windows(np.random.default_rng(seed), 12, (2, 9), units=units)


def _pair(weight):
    torch.manual_seed(0)
    net = GroupDetectorNet(replace(TINY, top_view_blend=weight))
    plain = GroupDetectorNet(TINY)
    plain.load_state_dict(net.state_dict())
    return Detector(net, k_mode="linkage"), Detector(plain, k_mode="linkage")


def test_top_views_are_grouped_as_the_blend_with_proximity_groups_them():
    blending, plain = _pair(0.5)
    windows = _windows("meters")
    ours = blending.predict_many(windows)
    theirs = Blend([plain, ProximityBaseline()]).predict_many(windows)
    for a, b in zip(ours, theirs):
        assert np.array_equal(a.labels, b.labels)
        assert a.affinity.dtype == np.float32
        np.testing.assert_allclose(a.affinity, b.affinity, atol=1e-6)
    alone = plain.predict_many(windows)
    assert any(not np.array_equal(a.labels, b.labels) for a, b in zip(ours, alone))
    assert [blending.predict(w).labels.tolist() for w in windows] == [
        p.labels.tolist() for p in ours
    ]


@pytest.mark.parametrize("weight", [0.0, 0.5])
def test_pixel_windows_and_weight_zero_read_the_network_alone(weight):
    blending, plain = _pair(weight)
    windows = _windows("pixels") + (_windows("meters") if weight == 0 else [])
    for a, b in zip(blending.predict_many(windows), plain.predict_many(windows)):
        assert np.array_equal(a.labels, b.labels)
        assert np.array_equal(a.scores, b.scores)
        assert np.array_equal(a.affinity, b.affinity)


def test_the_mean_is_weighted_symmetric_and_leaves_small_windows_alone():
    w = _windows("meters")[0]
    a = np.random.default_rng(0).random((w.n, w.n)).astype(np.float32)
    p = ProximityBaseline().predict(w).affinity.astype(np.float64)
    got = top_view_affinity(w, a, 0.25)
    want = 0.75 * a.astype(np.float64) + 0.25 * p
    np.testing.assert_allclose(got, np.clip((want + want.T) / 2, 0, 1), atol=1e-12)
    assert top_view_affinity(w, a, 0.0) is a
    one = w.subset([0])
    single = a[:1, :1]
    assert top_view_affinity(one, single, 0.5) is single


def test_the_spec_sets_the_weight(tmp_path):
    torch.manual_seed(0)
    path = save_checkpoint(tmp_path / "c.pt", GroupDetectorNet(TINY), k_mode="linkage")
    assert load_detector(str(path)).config.top_view_blend == 0.0
    assert load_detector(f"{path}#top_view_blend=0.5").config.top_view_blend == 0.5
    for bad, message in [
        ("#top_view_blend=1.5", r"top_view_blend.*\[0, 1\]"),
        ("#top_view_blend=half", r"top_view_blend.*\[0, 1\]"),
        ("#top_view_blend=0.5#top_view_blend=0.2", "given twice"),
    ]:
        with pytest.raises(SpecError, match=message):
            load_detector(f"{path}{bad}")


def test_selection_in_training_reads_the_network_alone():
    torch.manual_seed(0)
    net = GroupDetectorNet(replace(TINY, top_view_blend=0.5))
    plain = GroupDetectorNet(TINY)
    plain.load_state_dict(net.state_dict())
    windows = _windows("meters", 6)
    assert validate(net, windows) == validate(plain, windows)
