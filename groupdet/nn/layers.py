"""Layers of the detector, dense and batched over padded graphs (no graph library).

Every layer takes a node mask ``bool[B, N]`` (True for real people); padded nodes never
contribute to a real node's update, so a graph's output does not depend on the padding.
"""

from __future__ import annotations

import functools
import math
import threading
from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import nn

__all__ = [
    "TrackEncoder",
    "GraphTransformerLayer",
    "GATLayer",
    "EdgeBlock",
    "edge_blocks",
    "nearest_people",
    "neighbour_mask",
]

#: One block of the edge stream: graphs ``b0:b1``, rows (people i) ``i0:i1``, all columns j.
EdgeBlock = tuple[int, int, int, int]

#: Edges per block in the inference path: a block's widest intermediate (the edge FFN's
#: hidden layer, ``ffn_mult * dim`` channels) then stays within a core's cache.
EDGE_BLOCK = 16384


def edge_blocks(B: int, N: int, edges: int = EDGE_BLOCK) -> list[EdgeBlock]:
    """Split the ``B * N * N`` edges of a padded batch into blocks of about ``edges`` edges:
    several whole graphs per block for small graphs, row ranges of one graph for large ones
    (each block is a contiguous slice of a ``[B, N, N, ...]`` tensor)."""
    if B == 0 or N == 0:
        return []
    if N * N <= edges:
        g = max(1, edges // (N * N))
        return [(b0, min(b0 + g, B), 0, N) for b0 in range(0, B, g)]
    rows = max(1, edges // N)
    return [(b, b + 1, i0, min(i0 + rows, N)) for b in range(B) for i0 in range(0, N, rows)]


def nearest_people(dist: torch.Tensor, mask: torch.Tensor, k: int) -> torch.Tensor | None:
    """Whom each person attends to when attention is restricted to the ``k`` nearest.

    Args:
        dist: the track distance D, ``float32[B, N, N]``.
        mask: ``bool[B, N]``, True for real people.
        k: people per person besides themselves (``DetectorConfig.attention_neighbours``);
            0 for everyone.

    Returns:
        ``int64[B, N, k + 1]``: per person i, i first, then the ``k`` real people with the
        smallest D to i, nearest first (padded people only where a window has fewer than
        ``k + 1``, and they are masked wherever they are read; ties at the k-th distance
        are settled by ``torch.topk``, the same way on every run). None when ``k`` is 0
        or ``N <= k + 1`` (everyone attends to everyone, exactly as without it).
    """
    B, N = mask.shape
    if k <= 0 or N <= k + 1:
        return None
    key = dist.masked_fill(~mask[:, None, :], float("inf"))
    key = key.masked_fill(torch.eye(N, dtype=torch.bool, device=dist.device), -1.0)
    return torch.topk(key, k + 1, dim=-1, largest=False, sorted=True).indices


def neighbour_mask(nearest: torch.Tensor | None, N: int) -> torch.Tensor | None:
    """``bool[B, N, N]``: True where person i attends to person j (:func:`nearest_people`'s
    ``int64[B, N, K]``); None (everyone) for None."""
    if nearest is None:
        return None
    B = nearest.shape[0]
    adj = torch.zeros(B, N, N, dtype=torch.bool, device=nearest.device)
    return adj.scatter_(2, nearest, True)


def _dropout(x: torch.Tensor, p: float, training: bool) -> torch.Tensor:
    """``F.dropout`` that costs nothing when it does nothing (inference, p = 0)."""
    return F.dropout(x, p, True) if training and p > 0 else x


@functools.lru_cache(maxsize=16)
def _head_indicator(heads: int, dk: int, dtype: torch.dtype) -> torch.Tensor:
    """``[heads * dk, heads]``: 1 where channel c belongs to head h (c // dk == h)."""
    with torch.inference_mode(False), torch.no_grad():
        return torch.repeat_interleave(torch.eye(heads, dtype=dtype), dk, dim=0)


_SCRATCH = threading.local()


def _scratch(name: str, rows: int, cols: int, dtype: torch.dtype) -> torch.Tensor:
    """A ``[rows, cols]`` scratch tensor of the inference path, kept between calls (one set
    per thread, so concurrent calls never share one; it only grows, to the largest block
    seen: a few MiB with the default :data:`EDGE_BLOCK`). Its contents are garbage and
    nothing returned to a caller aliases it."""
    buffers = _SCRATCH.__dict__.setdefault("buffers", {})
    key = (name, cols, dtype)
    buf = buffers.get(key)
    if buf is None or buf.shape[0] < rows:
        # A normal tensor (not an inference tensor), so in-place use works under
        # torch.no_grad as well as torch.inference_mode.
        with torch.inference_mode(False), torch.no_grad():
            buf = torch.empty(rows, cols, dtype=dtype)
        buffers[key] = buf
    return buf[:rows]


def _head(buf: torch.Tensor | None, m: int) -> torch.Tensor | None:
    """The first m rows of a scratch buffer (None: let the op allocate)."""
    return None if buf is None else buf[:m]


class TrackEncoder(nn.Module):
    r"""Encodes each person's box track into a node feature with an LSTM
    (Hochreiter & Schmidhuber 1997), as in Jahangard et al. 2023, Sec. III-B.

    .. math::
        \mathbf{h}_i = \mathrm{LSTM}(\mathbf{x}_{i,1}, \dots, \mathbf{x}_{i,T})_T

    the hidden state after the key frame (the last step). Missing frames arrive with a
    presence flag of 0 in the input (see :mod:`groupdet.nn.features`), so the LSTM knows
    which boxes it saw.

    Args:
        in_features (int): channels per frame (5: normalized xyxy and presence).
        hidden (int): LSTM hidden size (paper: 32).

    Shapes:
        - **input:** ``x`` float32 ``[B, N, T, in_features]``
        - **output:** float32 ``[B, N, hidden]``
    """

    def __init__(self, in_features: int, hidden: int) -> None:
        super().__init__()
        self.in_features = in_features
        self.hidden = hidden
        self.lstm = nn.LSTM(in_features, hidden, batch_first=True)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        self.lstm.reset_parameters()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        B, N, T, C = x.shape
        _, (h, _) = self.lstm(x.reshape(B * N, T, C))
        return h[-1].reshape(B, N, self.hidden)

    def forward_inference(self, x: torch.Tensor) -> torch.Tensor:
        """:meth:`forward` for inference (no autograd, eval mode): the same LSTM kernel with
        its weights, called directly (without ``nn.LSTM``'s per-call argument handling,
        which costs as much as the kernel on the small graphs of a key frame)."""
        B, N, T, C = x.shape
        lstm = self.lstm
        h0 = x.new_zeros(lstm.num_layers, B * N, self.hidden)
        _, h, _ = torch.lstm(
            x.reshape(B * N, T, C),
            (h0, h0),
            lstm._flat_weights,
            lstm.bias,
            lstm.num_layers,
            0.0,
            False,
            False,
            True,
        )
        return h[-1].reshape(B, N, self.hidden)

    def __repr__(self) -> str:
        return f"{self.__class__.__name__}({self.in_features}, hidden={self.hidden})"


class GraphTransformerLayer(nn.Module):
    r"""The graph transformer layer with edge features of Dwivedi & Bresson,
    "A Generalization of Transformer Networks to Graphs" (AAAI DLG workshop 2021,
    arXiv 2012.09699), on a fully connected graph.

    Per head :math:`k` with width :math:`d_k`:

    .. math::
        \hat{\mathbf{w}}_{ij}^k = \Big(\frac{Q^k \mathbf{h}_i \odot K^k \mathbf{h}_j}
            {\sqrt{d_k}}\Big) \odot E^k \mathbf{e}_{ij}, \qquad
        w_{ij}^k = \exp\big(\mathrm{clamp}(\textstyle\sum \hat{\mathbf{w}}_{ij}^k, -5, 5)\big)

    .. math::
        \hat{\mathbf{h}}_i = O_h \big\Vert_k \frac{\sum_j w_{ij}^k V^k \mathbf{h}_j}
            {\sum_j w_{ij}^k}, \qquad
        \hat{\mathbf{e}}_{ij} = O_e \big\Vert_k \hat{\mathbf{w}}_{ij}^k

    then, for nodes and edges alike, ``x = LN(x + x_hat)`` and
    ``x = LN(x + FFN(x))`` with a two-layer ReLU FFN of width ``ffn_mult * dim``.
    The sum over j runs over the real people only (padding masked); it includes j = i.

    Args:
        dim (int): node and edge feature width.
        heads (int): number of heads (divides ``dim``).
        ffn_mult (int, optional): FFN width multiple. (default: ``2``)
        dropout (float, optional): dropout after attention and in the FFN. (default: ``0``)
        update_edges (bool, optional): compute the edge output. The last layer of a model
            that only reads nodes sets it to False, so it holds no unused parameters.
            (default: ``True``)

    Shapes:
        - **input:** nodes ``h`` ``[B, N, dim]``, edges ``e`` ``[B, N, N, dim]``,
          mask ``bool[B, N]``
        - **output:** ``(h', e')`` with the same shapes (``e'`` is None when
          ``update_edges=False``)
    """

    def __init__(
        self,
        dim: int,
        heads: int,
        ffn_mult: int = 2,
        dropout: float = 0.0,
        update_edges: bool = True,
    ) -> None:
        super().__init__()
        if dim % heads:
            raise ValueError(f"GraphTransformerLayer: heads={heads} must divide dim={dim}")
        self.dim, self.heads, self.ffn_mult, self.dropout = dim, heads, ffn_mult, dropout
        self.update_edges = update_edges
        self.qkv = nn.Linear(dim, 3 * dim)
        self.edge_proj = nn.Linear(dim, dim)
        self.out_h = nn.Linear(dim, dim)
        self.norm_h1 = nn.LayerNorm(dim)
        self.ffn_h = nn.Sequential(
            nn.Linear(dim, ffn_mult * dim),
            nn.ReLU(),
            nn.Dropout(dropout),
            nn.Linear(ffn_mult * dim, dim),
        )
        self.norm_h2 = nn.LayerNorm(dim)
        if update_edges:
            self.out_e = nn.Linear(dim, dim)
            self.norm_e1 = nn.LayerNorm(dim)
            self.ffn_e = nn.Sequential(
                nn.Linear(dim, ffn_mult * dim),
                nn.ReLU(),
                nn.Dropout(dropout),
                nn.Linear(ffn_mult * dim, dim),
            )
            self.norm_e2 = nn.LayerNorm(dim)
        self._set_linears()
        self.reset_parameters()

    def _set_linears(self) -> None:
        # The FFNs' linear layers as a plain tuple (not registered again: the state dict is
        # unchanged), so the inference path reaches them without Sequential indexing.
        ffn = (self.ffn_h[0], self.ffn_h[3]) + (
            (self.ffn_e[0], self.ffn_e[3]) if self.update_edges else ()
        )
        object.__setattr__(self, "_linears", ffn)

    def reset_parameters(self) -> None:
        for m in self.modules():
            if isinstance(m, (nn.Linear, nn.LayerNorm)):
                m.reset_parameters()

    def forward(
        self,
        h: torch.Tensor,
        e: torch.Tensor,
        mask: torch.Tensor,
        adj: torch.Tensor | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """``adj``: ``bool[B, N, N]``, whom each person attends to (:func:`neighbour_mask`);
        None for everyone."""
        B, N, D = h.shape
        H, dk = self.heads, D // self.heads
        q, k, v = self.qkv(h).chunk(3, dim=-1)
        # [B, N, N, D]: (Q_i * K_j / sqrt(dk)) * E_ij, all heads at once
        score = (q.unsqueeze(2) * k.unsqueeze(1)) * (self.edge_proj(e) * (1.0 / math.sqrt(dk)))
        w = torch.exp(score.reshape(B, N, N, H, dk).sum(-1).clamp(-5.0, 5.0))  # [B, N, N, H]
        seen = mask[:, None, :] if adj is None else mask[:, None, :] & adj
        w = w * seen[..., None].to(w.dtype)
        num = torch.einsum("bijh,bjhd->bihd", w, v.reshape(B, N, H, dk))
        h_att = (num / w.sum(2).unsqueeze(-1).clamp_min(1e-6)).reshape(B, N, D)
        h = self.norm_h1(h + self._drop(self.out_h(h_att)))
        h = self.norm_h2(h + self._drop(self.ffn_h(h)))
        if not self.update_edges:
            return h, None
        e = self.norm_e1(e + self._drop(self.out_e(score)))
        e = self.norm_e2(e + self._drop(self.ffn_e(e)))
        return h, e

    def _drop(self, x: torch.Tensor) -> torch.Tensor:
        return _dropout(x, self.dropout, self.training)

    def forward_blocks(
        self,
        h: torch.Tensor,
        mask: torch.Tensor,
        blocks: Sequence[EdgeBlock],
        e_blocks: Sequence[torch.Tensor] | None = None,
        affine: tuple[torch.Tensor, torch.Tensor, torch.Tensor] | None = None,
    ) -> tuple[torch.Tensor, list[torch.Tensor] | None]:
        r""":meth:`forward` for inference (eval mode, no autograd): the same math, with the
        edge stream processed block by block so each block's intermediates stay in cache,
        in place where possible, and without ever building the full ``[B, N, N, dim]``
        edge tensor.

        Args:
            h: nodes ``float32[B, N, dim]``.
            mask: ``bool[B, N]``.
            blocks: the edge blocks (:func:`edge_blocks`) covering all ``B * N`` rows.
            e_blocks: the edge input, one ``float32[(b1 - b0) * (i1 - i0) * N, dim]`` tensor
                per block (rows in ``[b, i, j]`` order) (what the previous layer's ``forward_blocks`` returned), or None with
                ``affine``.
            affine: ``(dist float32[B, N, N], a float32[dim], c float32[dim])``: edge input
                ``e_ij = dist_ij * a + c`` (the first layer, whose edges are a linear map of
                the track distance); then ``E e_ij = dist_ij * (E a) + (E c + b_E)`` needs
                no matrix product.

        Returns:
            ``(h', e')``: nodes ``float32[B, N, dim]`` and the edge output as blocks (None
            when ``update_edges=False``).
        """
        if (e_blocks is None) == (affine is None):
            raise ValueError(
                "GraphTransformerLayer.forward_blocks: give exactly one of e_blocks and affine"
            )
        B, N, D = h.shape
        H, dk = self.heads, D // self.heads
        scale = 1.0 / math.sqrt(dk)
        q, k, v = F.linear(h, self.qkv.weight, self.qkv.bias).split(D, dim=-1)
        q = (q * scale).unsqueeze(2)  # [B, N, 1, D]
        k = k.unsqueeze(1)  # [B, 1, N, D]
        # Values with a column of ones (the attention's denominator comes out of the same
        # product), zeroed on padded people (the mask), laid out [B, H, N, dk + 1].
        va = (
            F.pad(v.reshape(B, N, H, dk), (0, 1), value=1.0)
            .mul_(mask.to(h.dtype)[:, :, None, None])
            .transpose(1, 2)
        )
        heads = _head_indicator(H, dk, h.dtype)  # [D, H]: sums channels per head
        wE, bE = self.edge_proj.weight, self.edge_proj.bias
        if affine is not None:
            dist, a, c = affine
            ea, ec = wE @ a, torch.addmv(bE, wE, c)
        out: list[torch.Tensor] | None = [] if self.update_edges else None
        if out is not None:
            b_oe, edge_w = self._edge_weights(None if affine is None else c)
            fe1 = self._linears[2]
        single = len(blocks) == 1
        if single:  # one block: no scratch, no slicing (small graphs: few ops matter most)
            score_buf = w_buf = t_buf = f_buf = None
        else:
            # Scratch reused by every block and kept between calls (fresh memory costs
            # page faults: for n = 200 people about a quarter of the edge stream's time).
            num = torch.empty(B, N, H, dk + 1, dtype=h.dtype)
            most = max((b1 - b0) * (i1 - i0) * N for b0, b1, i0, i1 in blocks)
            score_buf = _scratch("score", most, D, h.dtype)
            w_buf = _scratch("w", most, H, h.dtype)
            if out is not None:
                t_buf = _scratch("t", most, D, h.dtype)
                f_buf = _scratch("f", most, fe1.out_features, h.dtype)
        for idx, (b0, b1, i0, i1) in enumerate(blocks):
            nb, r = b1 - b0, i1 - i0
            m = nb * r * N
            if affine is not None:
                d = (dist if single else dist[b0:b1, i0:i1]).reshape(m, 1)
                score = torch.addcmul(ec, d, ea, out=_head(score_buf, m))
            else:
                eb = e_blocks[idx]  # type: ignore[index]
                score = torch.addmm(bE, eb, wE.t(), out=_head(score_buf, m))
            # (Q_i K_j / sqrt(dk)) E_ij
            if single:
                score.view(nb, r, N, D).mul_(q).mul_(k)
            else:
                score.view(nb, r, N, D).mul_(q[b0:b1, i0:i1]).mul_(k[b0:b1])
            w = torch.mm(score, heads, out=_head(w_buf, m)).clamp_(-5.0, 5.0).exp_()
            att = torch.matmul(
                w.view(nb, r, N, H).permute(0, 3, 1, 2), va if single else va[b0:b1]
            ).transpose(1, 2)
            if single:
                num = att
            else:
                num[b0:b1, i0:i1] = att
            if out is not None:
                # The residual (with the bias) is written first and the product accumulated
                # onto it in place: one pass less than a bias-broadcasting addmm plus an add.
                if affine is not None:
                    t = torch.addcmul(b_oe, d, a, out=_head(t_buf, m))
                else:
                    t = torch.add(eb, b_oe, out=_head(t_buf, m))
                out.append(self._edge_out(t, score, edge_w, _head(f_buf, m)))
        return self._node_update(h, num, dk), out

    def _edge_weights(
        self, c: torch.Tensor | None
    ) -> tuple[torch.Tensor, tuple[torch.Tensor, ...]]:
        """The edge update's weights as the inference paths use them: ``b_Oe`` (+ ``c``, the
        first layer's edge shift, when given), the bias the residual starts from, and the
        weights :meth:`_edge_out` takes, ``(W_Oe^T, W_1^T, b_1 - W_1 b_2, W_2^T, LN1 shift +
        b_2)``."""
        b_oe = self.out_e.bias if c is None else self.out_e.bias + c
        fe1, fe2 = self._linears[2:]
        # FFN(e1) = W2 relu(W1 e1 + b1) + b2 with e1 + b2 in hand:
        # W1 e1 + b1 = W1 (e1 + b2) + (b1 - W1 b2).
        b_n1 = self.norm_e1.bias + fe2.bias
        b_f1 = fe1.bias - fe1.weight @ fe2.bias
        return b_oe, (self.out_e.weight.t(), fe1.weight.t(), b_f1, fe2.weight.t(), b_n1)

    def _edge_out(
        self,
        t: torch.Tensor,
        score: torch.Tensor,
        weights: tuple[torch.Tensor, ...],
        f_buf: torch.Tensor | None,
    ) -> torch.Tensor:
        """The edge output ``float32[m, dim]`` of ``m`` edges from the residual ``t`` (the
        edge input plus ``b_Oe``, overwritten), their scores ``float32[m, dim]`` and the
        second part of :meth:`_edge_weights`."""
        D = self.dim
        w_oe, w_f1, b_f1, w_f2, b_n1 = weights
        t.addmm_(score, w_oe)
        # e1 + b_f2 (the second FFN layer's bias, folded into the norm's shift; the
        # first FFN layer's bias is corrected for it), then e1 + b_f2 + FFN(e1) in place.
        e1 = F.layer_norm(t, (D,), self.norm_e1.weight, b_n1, self.norm_e1.eps)
        f = torch.addmm(b_f1, e1, w_f1, out=f_buf).relu_()
        t = e1.addmm_(f, w_f2)
        return F.layer_norm(t, (D,), self.norm_e2.weight, self.norm_e2.bias, self.norm_e2.eps)

    def _node_update(self, h: torch.Tensor, num: torch.Tensor, dk: int) -> torch.Tensor:
        """The node update from the attention's sums ``num float32[B, N, H, dk + 1]`` (the
        weighted values and, last, the weights' sum)."""
        B, N, D = h.shape
        h_att = (num[..., :dk] / num[..., dk:].clamp_min(1e-6)).reshape(B, N, D)
        h = F.layer_norm(
            F.linear(h_att, self.out_h.weight, self.out_h.bias).add_(h),
            (D,),
            self.norm_h1.weight,
            self.norm_h1.bias,
            self.norm_h1.eps,
        )
        fh1, fh2 = self._linears[:2]
        f = F.linear(h, fh1.weight, fh1.bias).relu_()
        t = F.linear(f, fh2.weight, fh2.bias).add_(h)
        return F.layer_norm(t, (D,), self.norm_h2.weight, self.norm_h2.bias, self.norm_h2.eps)

    def forward_neighbours(
        self,
        h: torch.Tensor,
        mask: torch.Tensor,
        cols: torch.Tensor,
        e_rows: torch.Tensor | None = None,
        affine: tuple[torch.Tensor, torch.Tensor, torch.Tensor] | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        r""":meth:`forward` with ``adj`` for inference (eval mode, no autograd), computing only
        the edges a person attends over: the same math as the dense forward masked to
        :func:`nearest_people`, with ``K`` edges a person instead of ``N``.

        Args:
            h: nodes ``float32[B, N, dim]``.
            mask: ``bool[B, N]``.
            cols: ``int64[B * N, K]``: the people (flat index ``b * N + j``) each of the
                ``B * N`` people attends to.
            e_rows: the edge input ``float32[B * N * K, dim]`` in ``cols``' order (what the
                previous layer's ``forward_neighbours`` returned), or None with ``affine``.
            affine: ``(dist float32[B * N, K], a float32[dim], c float32[dim])``: the edge
                input ``e = dist * a + c`` (the first layer; :meth:`forward_blocks`).

        Returns:
            ``(h', e')``: nodes ``float32[B, N, dim]`` and the edge output
            ``float32[B * N * K, dim]`` (None when ``update_edges=False``).
        """
        if (e_rows is None) == (affine is None):
            raise ValueError(
                "GraphTransformerLayer.forward_neighbours: give exactly one of e_rows and affine"
            )
        B, N, D = h.shape
        H, dk = self.heads, D // self.heads
        R, K = cols.shape
        q, k, v = F.linear(h, self.qkv.weight, self.qkv.bias).split(D, dim=-1)
        q = (q * (1.0 / math.sqrt(dk))).reshape(R, 1, D)
        k = k.reshape(R, D)
        va = (
            F.pad(v.reshape(B, N, H, dk), (0, 1), value=1.0)
            .mul_(mask.to(h.dtype)[:, :, None, None])
            .reshape(R, H, dk + 1)
        )
        heads = _head_indicator(H, dk, h.dtype)
        wE, bE = self.edge_proj.weight, self.edge_proj.bias
        if affine is not None:
            dist, a, c = affine
            ea, ec = wE @ a, torch.addmv(bE, wE, c)
        if self.update_edges:
            b_oe, edge_w = self._edge_weights(None if affine is None else c)
        num = torch.empty(R, H, dk + 1, dtype=h.dtype)
        out = torch.empty(R * K, D, dtype=h.dtype) if self.update_edges else None
        rows = max(1, EDGE_BLOCK // K)
        for r0 in range(0, R, rows):
            r1 = min(r0 + rows, R)
            m = (r1 - r0) * K
            if affine is not None:
                d = dist[r0:r1].reshape(m, 1)
                score = torch.addcmul(ec, d, ea)
            else:
                eb = e_rows[r0 * K : r1 * K]  # type: ignore[index]
                score = torch.addmm(bE, eb, wE.t())
            at = cols[r0:r1].reshape(m)
            score.view(r1 - r0, K, D).mul_(q[r0:r1]).mul_(k.index_select(0, at).view(-1, K, D))
            w = torch.mm(score, heads).clamp_(-5.0, 5.0).exp_()
            # sum over the K people attended to, per head: [rows, K, H, dk + 1] -> [rows, H, dk + 1]
            vals = va.index_select(0, at).view(r1 - r0, K, H, dk + 1)
            torch.sum(vals.mul_(w.view(r1 - r0, K, H, 1)), dim=1, out=num[r0:r1])
            if out is not None:
                t = torch.addcmul(b_oe, d, a) if affine is not None else torch.add(eb, b_oe)
                out[r0 * K : r1 * K] = self._edge_out(t, score, edge_w, None)
        return self._node_update(h, num.view(B, N, H, dk + 1), dk), out

    def __repr__(self) -> str:
        return (
            f"{self.__class__.__name__}(dim={self.dim}, heads={self.heads}, ffn_mult={self.ffn_mult}, "
            f"dropout={self.dropout}, update_edges={self.update_edges})"
        )


class GATLayer(nn.Module):
    r"""Graph attention layer of Velickovic et al., "Graph Attention Networks" (ICLR 2018),
    on a fully connected graph; the paper's "GAT instead of graph transformer" ablation.

    .. math::
        \alpha_{ij}^k = \mathrm{softmax}_j\Big(\mathrm{LeakyReLU}_{0.2}\big(
            \mathbf{a}_{src}^{k\top} W^k \mathbf{h}_i + \mathbf{a}_{dst}^{k\top} W^k \mathbf{h}_j\big)\Big),
        \qquad \hat{\mathbf{h}}_i = O \big\Vert_k \sum_j \alpha_{ij}^k W^k \mathbf{h}_j

    followed, as in :class:`GraphTransformerLayer`, by ``LN(h + h_hat)`` and
    ``LN(h + FFN(h))``. Edge features are not used (GAT has none); the track distance D
    still reaches the affinity and cardinality heads.

    Args:
        dim (int): node feature width.
        heads (int): number of heads (divides ``dim``).
        ffn_mult (int, optional): FFN width multiple. (default: ``2``)
        dropout (float, optional): dropout after attention and in the FFN. (default: ``0``)

    Shapes:
        - **input:** nodes ``h`` ``[B, N, dim]``, edges (ignored), mask ``bool[B, N]``
        - **output:** ``(h', None)``
    """

    def __init__(self, dim: int, heads: int, ffn_mult: int = 2, dropout: float = 0.0) -> None:
        super().__init__()
        if dim % heads:
            raise ValueError(f"GATLayer: heads={heads} must divide dim={dim}")
        self.dim, self.heads, self.ffn_mult, self.dropout = dim, heads, ffn_mult, dropout
        self.lin = nn.Linear(dim, dim, bias=False)
        self.att_src = nn.Parameter(torch.empty(heads, dim // heads))
        self.att_dst = nn.Parameter(torch.empty(heads, dim // heads))
        self.out = nn.Linear(dim, dim)
        self.norm1 = nn.LayerNorm(dim)
        self.ffn = nn.Sequential(
            nn.Linear(dim, ffn_mult * dim),
            nn.ReLU(),
            nn.Dropout(dropout),
            nn.Linear(ffn_mult * dim, dim),
        )
        self.norm2 = nn.LayerNorm(dim)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        for m in self.modules():
            if isinstance(m, (nn.Linear, nn.LayerNorm)):
                m.reset_parameters()
        nn.init.xavier_uniform_(self.att_src)
        nn.init.xavier_uniform_(self.att_dst)

    def forward(
        self,
        h: torch.Tensor,
        e: torch.Tensor | None,
        mask: torch.Tensor,
        adj: torch.Tensor | None = None,
    ) -> tuple[torch.Tensor, None]:
        """``adj``: ``bool[B, N, N]``, whom each person attends to (:func:`neighbour_mask`);
        None for everyone."""
        B, N, D = h.shape
        H, dk = self.heads, D // self.heads
        wh = self.lin(h).reshape(B, N, H, dk)
        src = (wh * self.att_src).sum(-1)  # [B, N, H]
        dst = (wh * self.att_dst).sum(-1)
        logits = F.leaky_relu(src.unsqueeze(2) + dst.unsqueeze(1), 0.2)  # [B, N(i), N(j), H]
        seen = mask[:, None, :] if adj is None else mask[:, None, :] & adj
        logits = logits.masked_fill(~seen[..., None], float("-inf"))
        alpha = torch.softmax(logits, dim=2)
        alpha = torch.nan_to_num(alpha)  # fully padded rows
        h_att = torch.einsum("bijh,bjhd->bihd", alpha, wh).reshape(B, N, D)
        h = self.norm1(h + self._drop(self.out(h_att)))
        h = self.norm2(h + self._drop(self.ffn(h)))
        return h, None

    def _drop(self, x: torch.Tensor) -> torch.Tensor:
        return _dropout(x, self.dropout, self.training)

    def __repr__(self) -> str:
        return f"{self.__class__.__name__}(dim={self.dim}, heads={self.heads}, ffn_mult={self.ffn_mult}, dropout={self.dropout})"
