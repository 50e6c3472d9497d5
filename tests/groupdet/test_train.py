"""Training: runs, keeps the best checkpoint, is reproducible and resumable; checkpoints
fail loudly; augmentations keep what they must."""

import json

import numpy as np
import pytest
import torch

from groupdet.augment import AugmentConfig, augment_window, circular_shift, drop_frames, flip, rotate
from groupdet.checkpoint import load_checkpoint, save_checkpoint
from groupdet.cli import main
from groupdet.distance import track_distance
from groupdet.errors import GroupdetError
from groupdet.losses import LossConfig
from groupdet.nn import DetectorConfig, GroupDetectorNet
from groupdet.nn.synthetic import random_walk_window, random_walk_windows
from groupdet.train import TrainConfig, TrainingSet, train
from groupdet.tracks import TrackWindow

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
    r1 = train(TINY, [TrainingSet("syn", tr)], va, FAST, tmp_path / "a", progress=False, provenance={"note": "t"})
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
    # training changed the weights
    fresh = GroupDetectorNet(TINY).state_dict()
    assert any(not torch.equal(fresh[k], w1[k]) for k in ("affinity_mlp.0.weight", "encoder.lstm.weight_ih_l0"))


def test_resume_continues_bit_for_bit(tmp_path, data):
    tr, va = data
    full = train(TINY, [TrainingSet("syn", tr)], va, FAST, tmp_path / "full", progress=False)
    one = TrainConfig(**{**FAST.__dict__, "epochs": 1})
    train(TINY, [TrainingSet("syn", tr)], va, one, tmp_path / "part", progress=False)
    resumed = train(TINY, [TrainingSet("syn", tr)], va, FAST, tmp_path / "part", resume=True, progress=False)
    wf, wr = _weights(full.last_path), _weights(resumed.last_path)
    assert all(torch.equal(wf[k], wr[k]) for k in wf)
    assert len(resumed.history) == 2
    with pytest.raises(GroupdetError, match="different model config"):
        train(DetectorConfig(dim=8, heads=2, layers=1, lstm_hidden=8), [TrainingSet("syn", tr)], va, FAST, tmp_path / "part", resume=True, progress=False)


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
    assert main(["info", "--model", str(tmp_path / "nope.pt")]) == 1
    assert "error" in capsys.readouterr().err


def test_flip_twice_is_identity_and_rotation_keeps_distances():
    w = random_walk_window(np.random.default_rng(3), 6, gap_rate=0.2)
    np.testing.assert_allclose(flip(flip(w)).boxes, w.boxes, atol=1e-4)
    c0, c1 = w.centers[:, -1], rotate(w, 1.1).centers[:, -1]
    d0 = np.linalg.norm(c0[:, None] - c0[None], axis=-1)
    d1 = np.linalg.norm(c1[:, None] - c1[None], axis=-1)
    np.testing.assert_allclose(d0, d1, atol=1e-4)
    np.testing.assert_array_equal(rotate(w, 1.1).present, w.present)


def test_circular_shift_keeps_panorama_distances():
    rng = np.random.default_rng(4)
    x = rng.uniform(0, 1000, (5, 1))
    boxes = np.stack([x, np.full_like(x, 10), x + 30, np.full_like(x, 60)], -1).repeat(3, 1).astype(np.float32)
    w = TrackWindow(boxes=boxes, present=np.ones((5, 3), bool), person_ids=range(5), frames=range(3), image_size=(1000, 100), wrap=True)
    np.testing.assert_allclose(track_distance(circular_shift(w, 517.0)), track_distance(w), atol=1e-5)


def test_frame_dropout_keeps_the_key_frame_and_augment_is_seeded():
    w = random_walk_window(np.random.default_rng(5), 8, gap_rate=0.0)
    d = drop_frames(w, np.random.default_rng(0), 0.9)
    assert d.present[:, -1].all() and d.present.sum() < w.present.sum()
    a = augment_window(w, np.random.default_rng(7), AugmentConfig())
    b = augment_window(w, np.random.default_rng(7), AugmentConfig())
    np.testing.assert_array_equal(a.boxes, b.boxes)
    np.testing.assert_array_equal(a.groups, w.groups)
