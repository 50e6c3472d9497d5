"""Training: runs, keeps the best checkpoint, is reproducible and resumable; the loss falls
on a fixed batch and a trained net groups held-out windows far better than the untrained one;
checkpoints fail loudly."""

import json
from dataclasses import replace

import numpy as np
import pytest
import torch

from groupdet.augment import AugmentConfig
from groupdet.checkpoint import load_checkpoint, save_checkpoint
from groupdet.cli import main
from groupdet.distance import track_distance
from groupdet.errors import GroupdetError
from groupdet.losses import LossConfig, detector_loss
from groupdet.nn import DetectorConfig, GroupDetectorNet
from groupdet.nn.features import collate
from groupdet.nn.synthetic import random_walk_windows
from groupdet.train import TrainConfig, TrainingSet, build_net, train, validate

TINY = DetectorConfig(dim=8, heads=2, layers=2, lstm_hidden=8)
FAST = TrainConfig(epochs=2, lr=3e-3, batch_size=8, loss=LossConfig(bce=1.0, eig=0.01, count=0.01))


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(0)
    return random_walk_windows(rng, 24, (2, 8)), random_walk_windows(rng, 6, (2, 8))


def _weights(path):
    return load_checkpoint(path).state_dict


def test_training_writes_checkpoints_and_is_reproducible(tmp_path, data):
    tr, va = data
    r1 = train(
        TINY,
        [TrainingSet("syn", tr)],
        va,
        FAST,
        tmp_path / "a",
        progress=False,
        provenance={"note": "t"},
    )
    r2 = train(TINY, [TrainingSet("syn", tr)], va, FAST, tmp_path / "b", progress=False)
    assert r1.best_path.is_file() and r1.last_path.is_file()
    hist = json.loads((tmp_path / "a" / "history.json").read_text())
    assert [h["epoch"] for h in hist] == [1, 2]
    assert 1 <= r1.best_epoch <= 2 and 0.0 <= r1.best_score <= 1.0
    w1, w2 = _weights(r1.last_path), _weights(r2.last_path)
    assert all(torch.equal(w1[k], w2[k]) for k in w1)
    ck = load_checkpoint(r1.best_path)
    assert ck.provenance["note"] == "t" and ck.provenance["train_config"]["lr"] == FAST.lr
    assert ck.training is None and load_checkpoint(r1.last_path).training is not None


NO_AUGMENT = AugmentConfig(flip=0.0, rotate=0.0, shift=0.0, jitter=0.0, dropout=0.0)


def test_a_canonical_network_is_trained_and_validated_on_canonical_images(
    tmp_path, data, monkeypatch
):
    """``TrainConfig.symmetry="canonical"``: every training batch holds canonical images only
    (net motion at x >= y >= 0, after the random turns and mirrors of the augmentation),
    and validation reads the windows canonically; the default trains on the turned ones."""
    import groupdet.train as train_module
    from groupdet.symmetry import net_motion

    tr, va = data
    seen, readings = [], []
    real_collate, real_validate = train_module.collate, train_module.validate

    def spy_collate(windows, *args, **kwargs):
        if kwargs.get("with_labels"):
            seen.extend(net_motion(w) for w in windows)
        return real_collate(windows, *args, **kwargs)

    def spy_validate(net, windows, *args, **kwargs):
        readings.append(kwargs.get("symmetry", "none"))
        return real_validate(net, windows, *args, **kwargs)

    monkeypatch.setattr(train_module, "collate", spy_collate)
    monkeypatch.setattr(train_module, "validate", spy_validate)
    canonical = replace(FAST, symmetry="canonical", epochs=1)
    train(TINY, [TrainingSet("syn", tr)], va, canonical, tmp_path / "c", progress=False)
    assert len(seen) == len(tr) and readings == ["canonical"]
    assert all(x >= y >= 0 for x, y in seen)
    seen.clear()
    train(
        TINY, [TrainingSet("syn", tr)], va, replace(FAST, epochs=1), tmp_path / "p", progress=False
    )
    assert not all(x >= y >= 0 for x, y in seen)  # the turned windows as they are


def test_the_loss_falls_on_a_fixed_batch(tmp_path):
    # Eight windows, batch size 8, no augmentation: every epoch is one step on the same
    # batch, and the epoch's loss is the loss before that step.
    rng = np.random.default_rng(0)
    tr, va = random_walk_windows(rng, 8, (3, 8)), random_walk_windows(rng, 2, (3, 8))
    cfg = TrainConfig(epochs=6, lr=1e-2, batch_size=8, augment=NO_AUGMENT, loss=FAST.loss)
    res = train(TINY, [TrainingSet("syn", tr)], va, cfg, tmp_path, progress=False)
    total = [h["loss"]["total"] for h in res.history]
    bce = [h["loss"]["bce"] for h in res.history]
    assert all(b < a for a, b in zip(total, total[1:])), total
    assert all(b < a for a, b in zip(bce, bce[1:])), bce
    assert total[-1] < 0.9 * total[0], total


def _group_f1(net, windows, k_mode):
    return validate(net.eval(), windows)[k_mode]["group_match"]["2/3"]["f1"]


def test_training_learns_to_group_held_out_windows(tmp_path):
    # Separable synthetic windows (groups walk together, singletons alone): a few seconds of
    # training take held-out group F1 at T = 2/3 from near 0 (the same net untrained) to
    # above 0.8, and lower the held-out loss.
    rng = np.random.default_rng(0)
    tr, va = random_walk_windows(rng, 48, (4, 10)), random_walk_windows(rng, 8, (4, 10))
    held_out = random_walk_windows(np.random.default_rng(99), 30, (4, 10))
    cfg = TrainConfig(epochs=6, lr=1e-2, batch_size=8, loss=FAST.loss, k_mode="count")
    res = train(TINY, [TrainingSet("syn", tr)], va, cfg, tmp_path, progress=False)
    trained, untrained = load_checkpoint(res.best_path).build(), build_net(TINY, cfg.seed)
    f1_trained, f1_untrained = (
        _group_f1(trained, held_out, "count"),
        _group_f1(untrained, held_out, "count"),
    )
    assert f1_untrained < 0.2 and f1_trained > 0.8 and f1_trained > f1_untrained + 0.6, (
        f1_trained,
        f1_untrained,
    )

    def held_out_loss(net):
        batch = collate(
            held_out, net.config, with_labels=True, distances=[track_distance(w) for w in held_out]
        )
        with torch.no_grad():
            out = net.eval()(batch.x, batch.dist, batch.mask)
            return float(detector_loss(out.logits, out.count, batch.labels, cfg.loss).total)

    assert held_out_loss(trained) < 0.75 * held_out_loss(untrained)


def test_resume_continues_bit_for_bit(tmp_path, data):
    tr, va = data
    full = train(TINY, [TrainingSet("syn", tr)], va, FAST, tmp_path / "full", progress=False)
    one = TrainConfig(**{**FAST.__dict__, "epochs": 1})
    train(TINY, [TrainingSet("syn", tr)], va, one, tmp_path / "part", progress=False)
    resumed = train(
        TINY, [TrainingSet("syn", tr)], va, FAST, tmp_path / "part", resume=True, progress=False
    )
    wf, wr = _weights(full.last_path), _weights(resumed.last_path)
    assert all(torch.equal(wf[k], wr[k]) for k in wf)
    assert len(resumed.history) == 2
    with pytest.raises(GroupdetError, match="different model config"):
        train(
            DetectorConfig(dim=8, heads=2, layers=1, lstm_hidden=8),
            [TrainingSet("syn", tr)],
            va,
            FAST,
            tmp_path / "part",
            resume=True,
            progress=False,
        )


def test_without_validation_the_last_epoch_is_kept_at_a_fixed_k_rule(tmp_path, data):
    tr, _ = data
    with pytest.raises(GroupdetError, match="k_mode"):
        train(TINY, [TrainingSet("syn", tr)], [], FAST, tmp_path / "a", progress=False)
    cfg = TrainConfig(**{**FAST.__dict__, "k_mode": "eigengap", "lr_patience": 1})
    res = train(TINY, [TrainingSet("syn", tr)], [], cfg, tmp_path / "b", progress=False)
    assert res.best_epoch == 2 and res.k_mode == "eigengap" and np.isnan(res.best_score)
    assert _weights(res.best_path).keys() == _weights(res.last_path).keys()
    assert all(
        torch.equal(_weights(res.best_path)[k], _weights(res.last_path)[k])
        for k in _weights(res.last_path)
    )
    assert [h["lr"] for h in res.history] == [cfg.lr, cfg.lr] and res.history[0]["val_f1_23"] == {}
    assert load_checkpoint(res.best_path).k_mode == "eigengap"


def test_weights_mix_the_sets(data):
    from groupdet.train import _epoch_plan

    tr, _ = data
    sets = [TrainingSet("a", tr[:10], 0.5), TrainingSet("b", tr[10:14], 2.0)]
    plan = _epoch_plan(sets, np.random.default_rng(0))
    assert sum(s == 0 for s, _ in plan) == 5 and sum(s == 1 for s, _ in plan) == 8
    with pytest.raises(GroupdetError):
        TrainingSet("c", tr, 0.0)


def test_corrupt_and_incompatible_checkpoints_are_clear_errors(tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint at all")
    with pytest.raises(GroupdetError, match="bad.pt"):
        load_checkpoint(bad)
    torch.save({"format": "something-else"}, tmp_path / "other.pt")
    with pytest.raises(GroupdetError, match="not a groupdet detector checkpoint"):
        load_checkpoint(tmp_path / "other.pt")
    path = save_checkpoint(tmp_path / "ok.pt", GroupDetectorNet(TINY))
    payload = torch.load(path, weights_only=True)
    payload["format_version"] = 99
    torch.save(payload, tmp_path / "future.pt")
    with pytest.raises(GroupdetError, match="format_version 99"):
        load_checkpoint(tmp_path / "future.pt")
    payload["format_version"] = 1
    payload["config"]["dim"] = 16
    torch.save(payload, tmp_path / "mismatch.pt")
    with pytest.raises(GroupdetError, match="do not fit"):
        load_checkpoint(tmp_path / "mismatch.pt")


def test_info_command_prints_config_and_parameters(tmp_path, capsys):
    path = save_checkpoint(tmp_path / "m.pt", GroupDetectorNet(TINY), provenance={"command": "x"})
    assert main(["info", "--model", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"{GroupDetectorNet(TINY).num_parameters():,}" in out and "layers" in out
    assert main(["info", "--model", str(tmp_path / "nope.pt")]) == 2
    assert "error" in capsys.readouterr().err
    assert main(["info", "--model", f"ensemble:{path},{path}"]) == 2
    assert "each member in turn" in capsys.readouterr().err
    assert main(["info", "--model", f"blend:{path};baseline:proximity"]) == 2
    assert "a blend; groupdet info reads one checkpoint" in capsys.readouterr().err


def test_affinity_prior_sets_only_the_output_bias(tmp_path, data):
    """``affinity_prior`` p: the affinity MLP's output bias starts at log(p / (1 - p)); every
    other initial weight is the default one; the training run records it."""
    plain, prior = build_net(TINY, 3), build_net(TINY, 3, affinity_prior=0.05)
    a, b = plain.state_dict(), prior.state_dict()
    changed = [k for k in a if not torch.equal(a[k], b[k])]
    assert changed == ["affinity_mlp.2.bias"]
    assert b["affinity_mlp.2.bias"].item() == pytest.approx(np.log(0.05 / 0.95))
    tr, va = data
    cfg = TrainConfig(**{**FAST.__dict__, "epochs": 1, "affinity_prior": 0.05})
    r = train(TINY, [TrainingSet("syn", tr)], va, cfg, tmp_path / "p", progress=False)
    assert load_checkpoint(r.best_path).provenance["train_config"]["affinity_prior"] == 0.05
    with pytest.raises(Exception, match="affinity_prior"):
        TrainConfig(affinity_prior=1.0)
