"""Several networks read in one stacked pass (``groupdet.nn.stacked``) give each network's
own outputs."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from groupdet.detector import Detector
from groupdet.nn import DetectorConfig, GroupDetectorNet, collate
from groupdet.nn.stacked import STACKED_EDGES, StackedNets
from groupdet.nn.synthetic import random_walk_window

SHIPPED_SIZE = DetectorConfig(dim=32, heads=4, layers=2)


def _nets(cfg=SHIPPED_SIZE, m=3):
    out = []
    for seed in range(m):
        torch.manual_seed(seed)
        out.append(GroupDetectorNet(cfg).eval())
    return out


@pytest.mark.parametrize(
    "cfg",
    [SHIPPED_SIZE, DetectorConfig(dim=16, heads=2, layers=3, lstm_hidden=16, ffn_mult=3)],
    ids=["shipped-size", "three-layers"],
)
def test_each_network_gets_its_own_outputs(cfg):
    nets = _nets(cfg)
    stacked = StackedNets(nets)
    rng = np.random.default_rng(0)
    ws = [random_walk_window(rng, n) for n in (5, 1, 12, 2)]  # padded, and one person alone
    b = collate(ws, cfg)
    assert stacked.covers(b.mask)
    real = b.mask[:, :, None] & b.mask[:, None, :]
    with torch.inference_mode():
        outs = stacked(b.x, b.dist, b.mask)
        for out, net in zip(outs, nets, strict=True):
            ref = net(b.x, b.dist, b.mask)
            assert torch.allclose(out.affinity[real], ref.affinity[real], atol=1e-5, rtol=0)
            assert torch.allclose(out.count, ref.count, atol=1e-4, rtol=0)


def test_what_it_covers_and_what_it_refuses():
    nets = _nets()
    stacked = StackedNets(nets)
    side = int(np.sqrt(STACKED_EDGES // 2))
    assert stacked.covers(torch.ones(2, side, dtype=torch.bool))
    assert not stacked.covers(torch.ones(2, side + 1, dtype=torch.bool))
    assert not StackedNets.supports(nets[:1])
    assert not StackedNets.supports(_nets(SHIPPED_SIZE.with_ablation("gat"), 2))
    torch.manual_seed(0)
    other = GroupDetectorNet(replace(SHIPPED_SIZE, dim=16)).eval()
    assert not StackedNets.supports([nets[0], other])
    with pytest.raises(ValueError, match="two or more"):
        StackedNets(nets[:1])
    with pytest.raises(RuntimeError, match="no_grad"):
        b = collate([random_walk_window(np.random.default_rng(1), 4)], SHIPPED_SIZE)
        stacked(b.x, b.dist, b.mask)


def test_the_detector_reads_stacked_as_one_by_one_and_follows_changed_weights():
    nets = _nets()
    det = Detector(nets, k_mode="linkage")
    one_by_one = Detector(nets, k_mode="linkage")
    one_by_one._outputs = lambda x, d, m: [net(x, d, m) for net in one_by_one.nets]
    rng = np.random.default_rng(2)
    small = [random_walk_window(rng, n) for n in (3, 8, 15)]  # one batch, stacked
    crowd = [random_walk_window(rng, 60, area=20.0)]  # beyond the stacked path: one by one
    calls = []
    real_call = StackedNets.__call__
    StackedNets.__call__ = lambda self, *a: calls.append(1) or real_call(self, *a)
    try:
        for windows, stacked in ((small, True), (crowd, False)):
            before = len(calls)
            for a, b in zip(det.forward_windows(windows), one_by_one.forward_windows(windows)):
                assert np.allclose(a[0], b[0], atol=1e-5) and abs(a[1] - b[1]) < 1e-4
            assert (len(calls) > before) == stacked
        # weights changed in place (as by an optimizer step): the stack is built anew
        with torch.no_grad():
            for p in nets[1].parameters():
                p.mul_(0.5)
        for a, b in zip(det.forward_windows(small), one_by_one.forward_windows(small)):
            assert np.allclose(a[0], b[0], atol=1e-5) and abs(a[1] - b[1]) < 1e-4
    finally:
        StackedNets.__call__ = real_call
