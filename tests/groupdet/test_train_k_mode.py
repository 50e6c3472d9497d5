"""Training with a fixed way of choosing k (``TrainConfig.k_mode``, a recipe's ``selection.k``)
and a positive-pair weight: the fixed mode scores every epoch and is stored."""

import json

import numpy as np
import pytest

from groupdet.checkpoint import load_checkpoint
from groupdet.errors import ConfigError
from groupdet.losses import LossConfig
from groupdet.nn import DetectorConfig
from groupdet.nn.synthetic import random_walk_windows
from groupdet.train import TrainConfig, TrainingSet, train

TINY = DetectorConfig(dim=8, heads=2, layers=2, lstm_hidden=8)


def test_fixed_k_mode_is_stored_and_scores_the_epochs(tmp_path):
    rng = np.random.default_rng(1)
    tr, va = random_walk_windows(rng, 16, (2, 8)), random_walk_windows(rng, 6, (2, 8))
    cfg = TrainConfig(
        epochs=2,
        lr=3e-3,
        batch_size=8,
        k_mode="eigengap",
        loss=LossConfig(bce=1.0, eig=0.01, count=0.01, per_window=True),
    )
    res = train(TINY, [TrainingSet("syn", tr)], va, cfg, tmp_path / "r", progress=False)
    assert res.k_mode == "eigengap"
    ck = load_checkpoint(res.best_path)
    assert ck.k_mode == "eigengap" and ck.provenance["val_k"] == "eigengap"
    assert ck.provenance["train_config"]["loss"]["per_window"] is True
    hist = json.loads((tmp_path / "r" / "history.json").read_text())
    best = max(h["val_f1_23"]["eigengap"] for h in hist)
    assert res.best_score == pytest.approx(best)


def test_unknown_k_mode_is_a_config_error():
    with pytest.raises(ConfigError, match="k_mode"):
        TrainConfig(k_mode="largest")


def test_linkage_cut_is_the_detectors_and_validates_like_it():
    from dataclasses import replace

    from groupdet.clustering import average_linkage
    from groupdet.detector import Detector
    from groupdet.train import build_net, validate

    rng = np.random.default_rng(3)
    windows = random_walk_windows(rng, 6, (3, 9))
    net = build_net(TINY, 0).eval()
    out = validate(net, windows, cuts=(0.5, 0.2))
    assert out["linkage@0.5"] == out["linkage"]
    det = Detector(
        build_net(replace(TINY, linkage_cut=0.45), 0).eval(), k_mode="linkage", threads=None
    )
    aff = np.array([[1, 0.48, 0.1], [0.48, 1, 0.1], [0.1, 0.1, 1]], np.float32)
    assert det.groups_from(aff, 0.0).labels.tolist() == [0, 0, 1]  # 0.48 > 0.45: together
    assert average_linkage(aff, 0.5).tolist() == [0, 1, 2]  # apart at the default cut
    with pytest.raises(ConfigError, match="linkage_cut"):
        DetectorConfig(linkage_cut=1.0)
