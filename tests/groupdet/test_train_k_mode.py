"""Training with a fixed way of choosing k (``TrainConfig.k_mode``, a recipe's ``selection.k``)
and a positive-pair weight: the fixed mode scores every epoch and is stored."""

import json

import numpy as np
import pytest

from groupdet.checkpoint import K_MODES, load_checkpoint
from groupdet.errors import ConfigError
from groupdet.losses import LossConfig
from groupdet.nn import DetectorConfig
from groupdet.nn.synthetic import random_walk_windows
from groupdet.train import LINKAGE_CUTS, TrainConfig, TrainingSet, train

TINY = DetectorConfig(dim=8, heads=2, layers=2, lstm_hidden=8)


def test_fixed_k_mode_is_stored_and_scores_the_epochs(tmp_path):
    rng = np.random.default_rng(1)
    tr, va = random_walk_windows(rng, 16, (2, 8)), random_walk_windows(rng, 6, (2, 8))
    cfg = TrainConfig(
        epochs=2,
        lr=3e-3,
        batch_size=8,
        k_mode="eigengap",
        loss=LossConfig(bce=1.0, eig=0.01, count=0.01, pos_weight=3.0),
    )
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


def test_monitor_sets_are_scored_per_epoch_and_leave_training_unchanged(tmp_path):
    import torch

    rng = np.random.default_rng(2)
    tr, va, mon = (random_walk_windows(rng, n, (2, 8)) for n in (16, 6, 5))
    cfg = TrainConfig(epochs=2, lr=3e-3, batch_size=8, k_mode="components")
    plain = train(TINY, [TrainingSet("syn", tr)], [], cfg, tmp_path / "a", progress=False)
    seen = train(
        TINY,
        [TrainingSet("syn", tr)],
        [],
        cfg,
        tmp_path / "b",
        progress=False,
        monitor={"m": mon, "v": va, "none": []},
    )
    for h in seen.history:
        assert set(h["monitor"]) == {"m", "v"} and set(h["monitor"]["m"]) == set(K_MODES) | {
            f"linkage@{c:g}" for c in LINKAGE_CUTS
        }
    assert "monitor" not in plain.history[0]
    # Monitoring reads the model only: same weights, bit for bit.
    a, b = load_checkpoint(plain.last_path).build(), load_checkpoint(seen.last_path).build()
    for (name, pa), pb in zip(a.state_dict().items(), b.state_dict().values()):
        assert torch.equal(pa, pb), name
    # The recorded score is the validation score of that epoch's model.
    from groupdet.train import validate

    final = validate(load_checkpoint(seen.last_path).build().eval(), mon)
    assert seen.history[-1]["monitor"]["m"]["count"] == pytest.approx(
        final["count"]["group_match"]["2/3"]["f1"] or float("nan"), nan_ok=True
    )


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
