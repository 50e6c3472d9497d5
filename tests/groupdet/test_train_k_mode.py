"""Training with a fixed way of choosing k (``TrainConfig.k_mode``, ``groupdet train --k-mode``)
and a positive-pair weight: the fixed mode scores every epoch and is stored."""

import json

import numpy as np
import pytest

from groupdet.checkpoint import load_checkpoint
from groupdet.losses import LossConfig
from groupdet.nn import DetectorConfig
from groupdet.errors import ConfigError
from groupdet.nn.synthetic import random_walk_windows
from groupdet.train import TrainConfig, TrainingSet, train

TINY = DetectorConfig(dim=8, heads=2, layers=2, lstm_hidden=8)


def test_fixed_k_mode_is_stored_and_scores_the_epochs(tmp_path):
    rng = np.random.default_rng(1)
    tr, va = random_walk_windows(rng, 16, (2, 8)), random_walk_windows(rng, 6, (2, 8))
    cfg = TrainConfig(epochs=2, lr=3e-3, batch_size=8, k_mode="eigengap",
                      loss=LossConfig(bce=1.0, eig=0.01, count=0.01, pos_weight=3.0))
    res = train(TINY, [TrainingSet("syn", tr)], va, cfg, tmp_path / "r", progress=False)
    assert res.k_mode == "eigengap"
    ck = load_checkpoint(res.best_path)
    assert ck.k_mode == "eigengap" and ck.provenance["val_k"] == "eigengap"
    assert ck.provenance["train_config"]["loss"]["pos_weight"] == 3.0
    hist = json.loads((tmp_path / "r" / "history.json").read_text())
    best = max(h["val_f1_23"]["eigengap"] for h in hist)
    assert res.best_score == pytest.approx(best)


def test_unknown_k_mode_is_a_config_error():
    with pytest.raises(ConfigError, match="k_mode"):
        TrainConfig(k_mode="largest")
