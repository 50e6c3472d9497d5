"""Attention over each person's nearest people (``DetectorConfig.attention_neighbours``)."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from groupdet.detector import load_detector
from groupdet.errors import ConfigError, SpecError
from groupdet.modelspec import parse_inference_options
from groupdet.nn import DetectorConfig, GroupDetectorNet, collate
from groupdet.nn.layers import nearest_people, neighbour_mask
from groupdet.nn.synthetic import random_walk_window

SHIPPED_SIZE = DetectorConfig(dim=32, heads=4, layers=2)


def _pair(cfg: DetectorConfig, k: int, seed: int = 3):
    """The same weights with everyone attending to everyone and with ``k`` nearest."""
    torch.manual_seed(seed)
    dense = GroupDetectorNet(cfg).eval()
    sparse = GroupDetectorNet(replace(cfg, attention_neighbours=k)).eval()
    sparse.load_state_dict(dense.state_dict())
    return dense, sparse


def _brute_force_nearest(dist: np.ndarray, n: int, k: int) -> list[set[int]]:
    """Per real person, themselves and the k real people of smallest distance."""
    out = []
    for i in range(n):
        others = sorted((j for j in range(n) if j != i), key=lambda j: (dist[i, j], j))
        out.append({i, *others[:k]})
    return out


def test_nearest_people_are_the_k_nearest_real_people_and_oneself():
    rng = np.random.default_rng(0)
    B, N, k = 2, 9, 3
    d = rng.random((B, N, N)).astype(np.float32)
    d = (d + d.transpose(0, 2, 1)) / 2
    mask = np.ones((B, N), bool)
    mask[1, 6:] = False  # padding
    idx = nearest_people(torch.from_numpy(d), torch.from_numpy(mask), k)
    assert idx.shape == (B, N, k + 1)
    assert (idx[..., 0] == torch.arange(N)).all()  # oneself first
    for b in range(B):
        n = int(mask[b].sum())
        for i, want in enumerate(_brute_force_nearest(d[b], n, k)):
            assert set(idx[b, i].tolist()) == want
    adj = neighbour_mask(idx, N)
    assert adj.shape == (B, N, N) and (adj.sum(-1) == k + 1).all()
    # small windows and k = 0: everyone attends to everyone, the dense path itself
    assert nearest_people(torch.from_numpy(d), torch.from_numpy(mask), N - 1) is None
    assert nearest_people(torch.from_numpy(d), torch.from_numpy(mask), 0) is None


@pytest.mark.parametrize("gat", [False, True], ids=["transformer", "gat"])
def test_inference_path_equals_the_masked_reference(gat):
    cfg = replace(SHIPPED_SIZE, gat=gat)
    _, net = _pair(cfg, k=6)
    rng = np.random.default_rng(4)
    # small padded graphs beside crowded ones, and one large enough for several row blocks
    batches = [
        [random_walk_window(rng, n) for n in (5, 1, 23, 12, 2, 30)],
        [random_walk_window(rng, 700, area=40.0)],
    ]
    for ws in batches:
        b = collate(ws, cfg)
        with torch.no_grad():
            ref = net.forward_reference(b.x, b.dist, b.mask)
        with torch.inference_mode():
            fast = net(b.x, b.dist, b.mask)
        real = b.mask[:, :, None] & b.mask[:, None, :]
        assert torch.allclose(fast.affinity[real], ref.affinity[real], atol=1e-5, rtol=0)
        assert torch.allclose(fast.count, ref.count, atol=1e-4, rtol=0)


def test_a_person_reads_only_the_people_they_attend_to():
    """Changing the boxes of a person who is in nobody's k nearest leaves every pair of the
    others as it was (they never attend to them); the dense reading changes them all."""
    k = 4
    dense, net = _pair(SHIPPED_SIZE, k=k)
    w = random_walk_window(np.random.default_rng(7), 12, area=30.0)
    b = collate([w], SHIPPED_SIZE)
    far = 5
    dist = b.dist.clone()
    dist[0, far, :] = dist[0, :, far] = 1.0  # the farthest a track distance can be
    dist[0, far, far] = 0.0
    idx = nearest_people(dist, b.mask, k)[0]
    assert not any(far in idx[i, 1:].tolist() for i in range(w.n) if i != far)
    x2 = b.x.clone()
    x2[0, far, :, :4] += 0.05  # the far person's boxes move a little; D is kept as it was
    others = [i for i in range(w.n) if i != far]
    with torch.inference_mode():
        for model, unchanged in ((net, True), (dense, False)):
            a = model(b.x, dist, b.mask).affinity[0]
            c = model(x2, dist, b.mask).affinity[0]
            assert torch.equal(a[others][:, others], c[others][:, others]) == unchanged
            assert not torch.equal(a[far], c[far])


def test_windows_of_k_plus_one_people_or_fewer_read_exactly_as_dense():
    dense, sparse = _pair(SHIPPED_SIZE, k=8)
    rng = np.random.default_rng(1)
    for n in (1, 5, 9):
        b = collate([random_walk_window(rng, n)], SHIPPED_SIZE)
        with torch.inference_mode():
            assert torch.equal(
                dense(b.x, b.dist, b.mask).logits, sparse(b.x, b.dist, b.mask).logits
            )
    b = collate([random_walk_window(rng, 30, area=20.0)], SHIPPED_SIZE)
    with torch.inference_mode():
        assert not torch.equal(
            dense(b.x, b.dist, b.mask).logits, sparse(b.x, b.dist, b.mask).logits
        )


def test_the_spec_option_and_the_config_check_their_value():
    assert parse_inference_options("m", ["attention_neighbours=32"]).attention_neighbours == 32
    for bad in ("-1", "2.5", "many"):
        with pytest.raises(SpecError, match="attention_neighbours"):
            parse_inference_options("m", [f"attention_neighbours={bad}"])
    with pytest.raises(ConfigError, match="attention_neighbours"):
        DetectorConfig(attention_neighbours=-2)
    det = load_detector("pretrained#attention_neighbours=5")
    assert all(net.config.attention_neighbours == 5 for net in det.nets)
