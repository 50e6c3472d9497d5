"""Layers of the detector, dense and batched over padded graphs (no graph library).

Every layer takes a node mask ``bool[B, N]`` (True for real people); padded nodes never
contribute to a real node's update, so a graph's output does not depend on the padding.
"""

from __future__ import annotations

import math

import torch
from torch import nn
import torch.nn.functional as F

__all__ = ["TrackEncoder", "GraphTransformerLayer", "GATLayer"]


def _dropout(x: torch.Tensor, p: float, training: bool) -> torch.Tensor:
    """``F.dropout`` that costs nothing when it does nothing (inference, p = 0)."""
    return F.dropout(x, p, True) if training and p > 0 else x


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

    def __init__(self, dim: int, heads: int, ffn_mult: int = 2, dropout: float = 0.0, update_edges: bool = True) -> None:
        super().__init__()
        if dim % heads:
            raise ValueError(f"GraphTransformerLayer: heads={heads} must divide dim={dim}")
        self.dim, self.heads, self.ffn_mult, self.dropout = dim, heads, ffn_mult, dropout
        self.update_edges = update_edges
        self.qkv = nn.Linear(dim, 3 * dim)
        self.edge_proj = nn.Linear(dim, dim)
        self.out_h = nn.Linear(dim, dim)
        self.norm_h1 = nn.LayerNorm(dim)
        self.ffn_h = nn.Sequential(nn.Linear(dim, ffn_mult * dim), nn.ReLU(), nn.Dropout(dropout), nn.Linear(ffn_mult * dim, dim))
        self.norm_h2 = nn.LayerNorm(dim)
        if update_edges:
            self.out_e = nn.Linear(dim, dim)
            self.norm_e1 = nn.LayerNorm(dim)
            self.ffn_e = nn.Sequential(nn.Linear(dim, ffn_mult * dim), nn.ReLU(), nn.Dropout(dropout), nn.Linear(ffn_mult * dim, dim))
            self.norm_e2 = nn.LayerNorm(dim)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        for m in self.modules():
            if isinstance(m, (nn.Linear, nn.LayerNorm)):
                m.reset_parameters()

    def forward(self, h: torch.Tensor, e: torch.Tensor, mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        B, N, D = h.shape
        H, dk = self.heads, D // self.heads
        q, k, v = self.qkv(h).chunk(3, dim=-1)
        # [B, N, N, D]: (Q_i * K_j / sqrt(dk)) * E_ij, all heads at once
        score = (q.unsqueeze(2) * k.unsqueeze(1)) * (self.edge_proj(e) * (1.0 / math.sqrt(dk)))
        w = torch.exp(score.reshape(B, N, N, H, dk).sum(-1).clamp(-5.0, 5.0))  # [B, N, N, H]
        w = w * mask[:, None, :, None].to(w.dtype)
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
        self.ffn = nn.Sequential(nn.Linear(dim, ffn_mult * dim), nn.ReLU(), nn.Dropout(dropout), nn.Linear(ffn_mult * dim, dim))
        self.norm2 = nn.LayerNorm(dim)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        for m in self.modules():
            if isinstance(m, (nn.Linear, nn.LayerNorm)):
                m.reset_parameters()
        nn.init.xavier_uniform_(self.att_src)
        nn.init.xavier_uniform_(self.att_dst)

    def forward(self, h: torch.Tensor, e: torch.Tensor | None, mask: torch.Tensor) -> tuple[torch.Tensor, None]:
        B, N, D = h.shape
        H, dk = self.heads, D // self.heads
        wh = self.lin(h).reshape(B, N, H, dk)
        src = (wh * self.att_src).sum(-1)  # [B, N, H]
        dst = (wh * self.att_dst).sum(-1)
        logits = F.leaky_relu(src.unsqueeze(2) + dst.unsqueeze(1), 0.2)  # [B, N(i), N(j), H]
        logits = logits.masked_fill(~mask[:, None, :, None], float("-inf"))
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
