"""Losses: the eig loss prefers the true block structure, padding is ignored, every
parameter learns."""

import numpy as np
import pytest
import torch

from groupdet.errors import ConfigError
from groupdet.losses import (
    LossConfig,
    adjacency_bce,
    count_mse,
    detector_loss,
    eig_loss,
    indicator_basis,
)
from groupdet.nn import ABLATIONS, DetectorConfig, GroupDetectorNet, collate
from groupdet.nn.synthetic import random_walk_windows


def _block(labels, hi=0.95, lo=0.05):
    lab = torch.tensor(labels)
    same = lab[:, None] == lab[None, :]
    return torch.where(same, torch.tensor(hi), torch.tensor(lo))[None]


def test_eig_loss_is_lower_for_the_true_blocks_than_for_wrong_ones():
    truth = torch.tensor([[0, 0, 0, 1, 1, 2]])
    right = eig_loss(_block([0, 0, 0, 1, 1, 2]), truth)
    wrong = eig_loss(_block([0, 1, 2, 0, 1, 2]), truth)
    merged = eig_loss(_block([0, 0, 0, 0, 0, 0]), truth)
    assert right < wrong and right < merged


def test_eig_loss_hand_computed_two_people():
    # Y' = [[., a], [a, .]], L' = [[a, -a], [-a, a]]; true: one group e = (1, 1)/sqrt(2)
    a = 0.3
    y = torch.tensor([[[0.0, a], [a, 0.0]]])
    # L' e = 0 -> first term 0; ||L'||_F^2 = 4 a^2 -> second term exp(-4 a^2)
    got = eig_loss(y, torch.tensor([[0, 0]]))
    assert got.item() == pytest.approx(np.exp(-4 * a * a), rel=1e-6)
    # two singletons: e_1 = (1, 0): ||L' e_1||^2 = 2 a^2, ||L'||^2 - 2 a^2 = 2 a^2
    got = eig_loss(y, torch.tensor([[0, 1]]))
    assert got.item() == pytest.approx(2 * a * a + np.exp(-2 * a * a), rel=1e-6)


def test_zero_affinity_is_penalized():
    truth = torch.tensor([[0, 0, 1, 1]])
    assert eig_loss(torch.zeros(1, 4, 4), truth) > eig_loss(_block([0, 0, 1, 1]), truth)


def test_padding_does_not_enter_the_losses():
    y = _block([0, 0, 1])
    labels = torch.tensor([[0, 0, 1]])
    padded = torch.full((1, 5, 5), 0.77)
    padded[:, :3, :3] = y
    plabels = torch.tensor([[0, 0, 1, -1, -1]])
    assert eig_loss(padded, plabels).item() == pytest.approx(eig_loss(y, labels).item(), rel=1e-6)
    logits = torch.logit(padded)
    assert adjacency_bce(logits, plabels).item() == pytest.approx(
        adjacency_bce(torch.logit(y), labels).item(), rel=1e-5
    )
    e = indicator_basis(plabels)
    np.testing.assert_allclose(e[0, :, 0].numpy(), [2**-0.5, 2**-0.5, 0, 0, 0], rtol=1e-6)


def test_count_mse_counts_groups():
    labels = torch.tensor([[0, 0, 1, 2, -1], [0, 1, -1, -1, -1]])
    assert count_mse(torch.tensor([3.0, 2.0]), labels).item() == 0.0
    assert count_mse(torch.tensor([4.0, 2.0]), labels).item() == pytest.approx(0.5)


def test_loss_config_validation():
    with pytest.raises(ConfigError, match="eig"):
        LossConfig(eig=-1.0)


@pytest.mark.parametrize("ablation", ["none", *ABLATIONS])
def test_one_step_gives_every_parameter_a_gradient(ablation):
    cfg = DetectorConfig(dim=16, heads=4, layers=2, lstm_hidden=8).with_ablation(ablation)
    torch.manual_seed(0)
    net = GroupDetectorNet(cfg)
    ws = random_walk_windows(np.random.default_rng(0), 4, (3, 8))
    b = collate(ws, cfg, with_labels=True)
    out = net(b.x, b.dist, b.mask)
    detector_loss(out.logits, out.count, b.labels, LossConfig()).total.backward()
    dead = [
        name for name, p in net.named_parameters() if p.grad is None or not torch.any(p.grad != 0)
    ]
    # With the key frame only the LSTM runs one step from a zero state: its recurrent
    # weights are unused by construction, not detached.
    expected = ["encoder.lstm.weight_hh_l0"] if cfg.no_motion else []
    assert dead == expected


def test_adjacency_bce_hand_computed():
    # people 0, 1 together, 2 alone: 2 positive and 4 negative ordered pairs
    labels = torch.tensor([[0, 0, 1]])
    z = torch.tensor([[[0.0, 0.4, -1.0], [0.2, 0.0, 0.5], [-0.3, 1.5, 0.0]]])
    sp = torch.nn.functional.softplus
    pos = sp(-z[0, 0, 1]) + sp(-z[0, 1, 0])
    neg = sp(z[0, 0, 2]) + sp(z[0, 2, 0]) + sp(z[0, 1, 2]) + sp(z[0, 2, 1])
    assert adjacency_bce(z, labels).item() == pytest.approx(((pos + neg) / 6).item(), rel=1e-6)
    count = torch.tensor([2.0])
    got = detector_loss(z, count, labels, LossConfig(bce=1.0, eig=0.0, count=0.0))
    assert got.bce.item() == pytest.approx(((pos + neg) / 6).item(), rel=1e-6)


def test_per_window_bce_weighs_every_window_the_same():
    from groupdet.losses import adjacency_bce

    # window 0: 2 people (1 pair, wrong); window 1: 5 people (10 pairs, right), padded to 5
    labels = torch.tensor([[0, 1, -1, -1, -1], [0, 0, 1, 1, 2]])
    logits = torch.full((2, 5, 5), -4.0)
    logits[0] = 4.0  # the pair of window 0 is predicted together although apart
    same = (labels[1][:, None] == labels[1][None, :]).float()
    logits[1] = torch.where(same > 0, 4.0, -4.0)
    bad, good = (
        torch.nn.functional.softplus(torch.tensor(4.0)),
        torch.nn.functional.softplus(torch.tensor(-4.0)),
    )
    pooled = adjacency_bce(logits, labels)
    per_window = adjacency_bce(logits, labels, per_window=True)
    # 2 ordered pairs of window 0 (wrong) and 20 of window 1 (right)
    assert torch.allclose(pooled, (2 * bad + 20 * good) / 22, atol=1e-6)
    assert torch.allclose(per_window, (bad + good) / 2, atol=1e-6)
    # one-person windows have no pair and do not count
    labels3 = torch.cat([labels, torch.tensor([[0, -1, -1, -1, -1]])])
    logits3 = torch.cat([logits, torch.zeros(1, 5, 5)])
    assert torch.allclose(adjacency_bce(logits3, labels3, per_window=True), per_window, atol=1e-6)
