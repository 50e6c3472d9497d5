"""Several networks of one architecture read in one pass: the inference path of an ensemble.

An ensemble (a checkpoint of several networks, or ``ensemble:``) reads every window with
each of its networks. On the small graphs of a key frame (a few dozen people) a network's
forward is mostly per-operation overhead, not arithmetic, so M networks cost about M times
one. :class:`StackedNets` holds the M networks' weights stacked on a leading member axis and
runs the same math as :meth:`GroupDetectorNet.forward_inference
<groupdet.nn.model.GroupDetectorNet.forward_inference>` for all of them at once: batched
matrix products (``baddbmm``) where one network has a matrix product, the M LSTMs as one
LSTM whose weights are block-diagonal over the members (the off-diagonal blocks are exact
zeros, so each member's gates see only its own state). The outputs are each network's own
up to float rounding (summation order), not bit for bit.

It covers the graph transformer without ablations, on batches of up to :data:`STACKED_EDGES`
edges (``B * N * N``: two images of 27 people) in which every person attends to everyone;
:meth:`StackedNets.covers` says so, and the detector runs the networks one by one otherwise
(large graphs, where the arithmetic dominates and stacking gains nothing).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from operator import attrgetter

import torch
import torch.nn.functional as F

from .config import DetectorConfig
from .layers import _head_indicator
from .model import DetectorOutput, GroupDetectorNet

__all__ = ["StackedNets", "STACKED_EDGES"]

#: Up to this many edges (``B * N * N``) in a batch the stacked path runs. Measured on the
#: shipped checkpoint's three networks (one thread): two images of 10 / 20 / 25 people take
#: 1.2 / 2.7 / 3.7 ms stacked against 2.6 / 3.8 / 4.7 ms one by one; from about 30 people
#: (1,800 edges) the arithmetic dominates and the one-by-one path's cache-sized edge
#: blocks are as fast or faster.
STACKED_EDGES = 1536


def _stack(tensors: Sequence[torch.Tensor]) -> torch.Tensor:
    return torch.stack([t.detach() for t in tensors]).contiguous()


def _block_lstm(nets: Sequence[GroupDetectorNet]) -> list[torch.Tensor]:
    """The M one-layer LSTMs as one of hidden size ``M * H``: ``[W_ih, W_hh, b_ih, b_hh]``
    with each gate's rows ordered by member and ``W_hh`` block-diagonal."""
    lstms = [n.encoder.lstm for n in nets]
    M, H = len(lstms), lstms[0].hidden_size
    w_ih = torch.cat([lstm.weight_ih_l0.detach().view(4, H, -1) for lstm in lstms], dim=1)
    b_ih = torch.cat([lstm.bias_ih_l0.detach().view(4, H) for lstm in lstms], dim=1)
    b_hh = torch.cat([lstm.bias_hh_l0.detach().view(4, H) for lstm in lstms], dim=1)
    w_hh = torch.zeros(4, M * H, M * H)
    for m, lstm in enumerate(lstms):
        block = lstm.weight_hh_l0.detach().view(4, H, H)
        w_hh[:, m * H : (m + 1) * H, m * H : (m + 1) * H] = block
    return [
        w_ih.reshape(4 * M * H, -1).contiguous(),
        w_hh.reshape(4 * M * H, M * H).contiguous(),
        b_ih.reshape(-1).contiguous(),
        b_hh.reshape(-1).contiguous(),
    ]


class _Layer:
    """One graph-transformer layer's weights for M members, as the inference path uses them
    (``[M, in, out]`` matrices, ``[M, 1, out]`` biases, the edge FFN's biases folded as in
    :meth:`GraphTransformerLayer._edge_weights <groupdet.nn.layers.GraphTransformerLayer>`)."""

    def __init__(self, layers, first: bool, edge_in: Sequence[torch.nn.Linear] | None) -> None:
        ref = layers[0]
        self.heads, self.dim, self.update_edges = ref.heads, ref.dim, ref.update_edges

        def t(path: str) -> torch.Tensor:  # [M, in, out]: the members' matrices, transposed
            return _stack([attrgetter(path)(layer).t() for layer in layers])

        def b(path: str) -> torch.Tensor:  # [M, 1, out]: the members' vectors
            return _stack([attrgetter(path)(layer) for layer in layers])[:, None, :]

        self.w_qkv, self.b_qkv = t("qkv.weight"), b("qkv.bias")
        self.w_e, self.b_e = t("edge_proj.weight"), b("edge_proj.bias")
        self.w_oh, self.b_oh = t("out_h.weight"), b("out_h.bias")
        self.w_h1, self.b_h1 = t("ffn_h.0.weight"), b("ffn_h.0.bias")
        self.w_h2, self.b_h2 = t("ffn_h.3.weight"), b("ffn_h.3.bias")
        self.n_h1 = (b("norm_h1.weight"), b("norm_h1.bias"))
        self.n_h2 = (b("norm_h2.weight"), b("norm_h2.bias"))
        self.eps = ref.norm_h1.eps
        if first:
            # e_ij = dist_ij * a + c (the first layer's edges, edge_in of D):
            # E e = d (E a) + (E c + b_E)
            a = _stack([lin.weight[:, 0] for lin in edge_in])  # [M, D]
            c = _stack([lin.bias for lin in edge_in])
            self.a, self.c = a[:, None, :], c[:, None, :]
            w_e = self.w_e.transpose(1, 2)  # [M, out, in]
            self.ea = torch.bmm(w_e, a[..., None])[..., 0][:, None, :]
            self.ec = torch.bmm(w_e, c[..., None])[..., 0][:, None, :] + self.b_e
        if self.update_edges:
            self.w_oe, self.b_oe = t("out_e.weight"), b("out_e.bias")
            if first:
                self.b_oe = self.b_oe + self.c
            self.w_f1, self.w_f2 = t("ffn_e.0.weight"), t("ffn_e.3.weight")
            b_f2 = b("ffn_e.3.bias")
            self.b_f1 = b("ffn_e.0.bias") - torch.bmm(b_f2, self.w_f1)
            self.n_e1 = (b("norm_e1.weight"), b("norm_e1.bias") + b_f2)
            self.n_e2 = (b("norm_e2.weight"), b("norm_e2.bias"))

    def _norm(self, x: torch.Tensor, affine: tuple[torch.Tensor, torch.Tensor]) -> torch.Tensor:
        """LayerNorm over the last axis of ``x [M, rows, D]`` with each member's own affine."""
        return F.layer_norm(x, (self.dim,), eps=self.eps).mul_(affine[0]).add_(affine[1])

    def __call__(
        self,
        h: torch.Tensor,
        maskf: torch.Tensor,
        e: torch.Tensor | None,
        dist: torch.Tensor | None,
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """``h [M, B, N, D]``, ``maskf [B, N]``; edges ``e [M, B*N*N, D]`` or, for the
        first layer, ``dist [B, N, N]``. Returns ``(h', e')``."""
        M, B, N, D = h.shape
        H, dk = self.heads, D // self.heads
        E = B * N * N
        qkv = torch.baddbmm(self.b_qkv, h.reshape(M, B * N, D), self.w_qkv)
        q, k, v = qkv.view(M, B, N, 3 * D).split(D, dim=-1)
        q = (q * (1.0 / math.sqrt(dk))).unsqueeze(3)  # [M, B, N, 1, D]
        k = k.unsqueeze(2)  # [M, B, 1, N, D]
        va = (
            F.pad(v.reshape(M, B, N, H, dk), (0, 1), value=1.0)
            .mul_(maskf[None, :, :, None, None])
            .permute(0, 1, 3, 2, 4)
        )  # [M, B, H, N, dk + 1]
        if dist is not None:
            d = dist.reshape(1, E, 1)
            score = torch.addcmul(self.ec, d, self.ea)  # [M, E, D]
        else:
            score = torch.baddbmm(self.b_e, e, self.w_e)
        score.view(M, B, N, N, D).mul_(q).mul_(k)
        heads = _head_indicator(H, dk, h.dtype)
        w = torch.matmul(score, heads).clamp_(-5.0, 5.0).exp_()  # [M, E, H]
        num = torch.matmul(w.view(M, B, N, N, H).permute(0, 1, 4, 2, 3), va).transpose(2, 3)
        h_att = (num[..., :dk] / num[..., dk:].clamp_min(1e-6)).reshape(M, B * N, D)
        h2 = self._norm(
            torch.baddbmm(self.b_oh, h_att, self.w_oh).add_(h.reshape(M, B * N, D)), self.n_h1
        )
        f = torch.baddbmm(self.b_h1, h2, self.w_h1).relu_()
        h2 = self._norm(torch.baddbmm(self.b_h2, f, self.w_h2).add_(h2), self.n_h2)
        if not self.update_edges:
            return h2.view(M, B, N, D), None
        if dist is not None:
            t = torch.addcmul(self.b_oe, d, self.a)
        else:
            t = torch.add(e, self.b_oe)
        t.baddbmm_(score, self.w_oe)
        e1 = self._norm(t, self.n_e1)
        f = torch.baddbmm(self.b_f1, e1, self.w_f1).relu_()
        e2 = self._norm(e1.baddbmm_(f, self.w_f2), self.n_e2)
        return h2.view(M, B, N, D), e2


class StackedNets:
    """M networks of one :class:`~groupdet.nn.DetectorConfig` read in one pass (module
    docstring). Built from the networks' weights as they are; :meth:`is_current` tells
    whether they have changed since."""

    def __init__(self, nets: Sequence[GroupDetectorNet]) -> None:
        if len(nets) < 2:
            raise ValueError("StackedNets: expected two or more networks")
        self.config: DetectorConfig = nets[0].config
        if not self.supports(nets):
            raise ValueError("StackedNets: the networks are not of one stackable architecture")
        self.nets = list(nets)
        self._params = [p for n in self.nets for p in n.parameters()]
        self._versions = self._version_key()
        with torch.inference_mode(False), torch.no_grad():
            self._build()

    @staticmethod
    def supports(nets: Sequence[GroupDetectorNet]) -> bool:
        """Whether the networks can be stacked: two or more of one config, the graph
        transformer without ablations, the LSTM as wide as the layers."""
        c = nets[0].config
        return (
            len(nets) >= 2
            and all(n.config == c for n in nets)
            and not (c.gat or c.no_euclidean or c.no_residual)
            and c.lstm_hidden == c.dim
            and all(n.encoder.lstm.num_layers == 1 for n in nets)
        )

    def _version_key(self) -> list[int]:
        return [p._version for p in self._params]

    def is_current(self) -> bool:
        """False once any network's weights have been changed in place since building (an
        optimizer step, ``load_state_dict``: each bumps the tensors' version counters).
        Parameters replaced by new tensors are not seen; build anew after that."""
        return self._version_key() == self._versions

    def _build(self) -> None:
        nets = self.nets
        self.lstm = _block_lstm(nets)
        self.hidden = nets[0].encoder.hidden
        self.layers = [
            _Layer([n.layers[i] for n in nets], i == 0, [n.edge_in for n in nets])
            for i in range(len(nets[0].layers))
        ]
        first = [n.affinity_mlp[0] for n in nets]
        second = [n.affinity_mlp[2] for n in nets]
        self.w_a1 = _stack([f.weight.t() for f in first])
        self.b_a1 = _stack([f.bias for f in first])[:, None, :]
        self.w_a2 = _stack([s.weight.t() for s in second])
        self.b_a2 = _stack([s.bias for s in second])[:, None, :]
        cn = [n.count_nodes[0] for n in nets]
        cd = [n.count_dist[0] for n in nets]
        co = [n.count_out for n in nets]
        self.w_cn, self.b_cn = _stack([x.weight.t() for x in cn]), _stack([x.bias for x in cn])
        self.w_cd, self.b_cd = _stack([x.weight[:, 0] for x in cd]), _stack([x.bias for x in cd])
        self.w_co, self.b_co = _stack([x.weight[0] for x in co]), _stack([x.bias for x in co])

    def covers(self, mask: torch.Tensor) -> bool:
        """Whether a batch with node mask ``bool[B, N]`` runs stacked (module docstring)."""
        B, N = mask.shape
        k = self.config.attention_neighbours
        return B * N * N <= STACKED_EDGES and (k <= 0 or N <= k + 1)

    def __call__(
        self, x: torch.Tensor, dist: torch.Tensor, mask: torch.Tensor
    ) -> list[DetectorOutput]:
        """Every network's :class:`~groupdet.nn.model.DetectorOutput` of one batch (``x
        float32[B, N, T, C]``, ``dist float32[B, N, N]``, ``mask bool[B, N]``), in order;
        the same as each network's ``forward`` up to float rounding. Call it under
        ``torch.inference_mode`` or ``torch.no_grad``."""
        if torch.is_grad_enabled():
            raise RuntimeError("StackedNets: call it under torch.no_grad or torch.inference_mode")
        c = self.config
        B, N, T, C = x.shape
        M, Hd, D = len(self.nets), self.hidden, c.dim
        maskf = mask.to(x.dtype)
        h0 = x.new_zeros(1, B * N, M * Hd)
        _, hT, _ = torch.lstm(
            x.reshape(B * N, T, C), (h0, h0), self.lstm, True, 1, 0.0, False, False, True
        )
        h = hT[0].view(B, N, M, Hd).permute(2, 0, 1, 3).mul(maskf[None, :, :, None])
        hn, e = h, None
        for i, layer in enumerate(self.layers):
            hn, e = layer(hn, maskf, e, dist if i == 0 else None)
        hn = (h + hn).mul_(maskf[None, :, :, None])  # [M, B, N, D]
        dn = torch.cdist(
            hn.reshape(M * B, N, D),
            hn.reshape(M * B, N, D),
            compute_mode="donot_use_mm_for_euclid_dist",
        )
        de = dn.square_().add_(1e-8).sqrt_().mul_(-1.0 / math.sqrt(D)).exp_().neg_().add_(1.0)
        pairs = torch.stack(
            [de.view(M, B * N * N), dist.reshape(1, B * N * N).expand(M, -1)], dim=-1
        )
        pre = torch.baddbmm(self.b_a1, pairs, self.w_a1).relu_()
        logits = torch.baddbmm(self.b_a2, pre, self.w_a2).view(M, B, N, N)
        pair_mask = maskf.unsqueeze(2) * maskf.unsqueeze(1)
        pair_mask.diagonal(dim1=1, dim2=2).zero_()
        mean_d = (dist * pair_mask).sum((1, 2)) / pair_mask.sum((1, 2)).clamp_min(1.0)  # [B]
        nodes = torch.baddbmm(self.b_cn[:, None, :], hn.sum(2), self.w_cn).relu_()  # [M, B, ch]
        dists = (mean_d[None, :, None] * self.w_cd[:, None, :]).add_(self.b_cd[:, None, :]).relu_()
        pooled = torch.cat([nodes, dists], dim=-1)
        count = (pooled * self.w_co[:, None, :]).sum(-1).add_(self.b_co)  # [M, B]
        return [DetectorOutput(logits=logits[m], count=count[m]) for m in range(M)]
