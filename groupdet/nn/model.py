"""The detector network: box tracks -> node features -> graph transformer -> affinity, count."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from .config import DetectorConfig
from .features import node_channels
from .layers import (
    EDGE_BLOCK,
    GATLayer,
    GraphTransformerLayer,
    TrackEncoder,
    _scratch,
    edge_blocks,
    nearest_people,
    neighbour_mask,
)

__all__ = ["DetectorOutput", "GroupDetectorNet"]

#: Up to this many edges (B * N * N) the plain dense forward is as fast as the blocked
#: inference path (per-op overhead dominates), so ``forward`` keeps it.
SMALL_EDGES = 64


@dataclass(frozen=True, eq=False)
class DetectorOutput:
    """What the network returns for a batch of B graphs padded to N people.

    Attributes:
        logits: ``float32[B, N, N]`` symmetric same-group logits; ``sigmoid(logits)`` is
            the predicted adjacency Y'. Entries on padding are meaningless.
        count: ``float32[B]`` predicted number of groups (singletons included).
    """

    logits: torch.Tensor
    count: torch.Tensor

    @property
    def affinity(self) -> torch.Tensor:
        return torch.sigmoid(self.logits)


class GroupDetectorNet(nn.Module):
    r"""The social group detector of Jahangard, Hayat & Rezatofighi, "Real-time
    Trajectory-based Social Group Detection" (IROS 2023, arXiv 2304.05678), Fig. 2.

    .. math::
        H = \mathrm{LSTM}(\text{tracks}), \quad
        H' = \mathrm{GT}^{(L)}(H, D), \quad H_N = H + H'

    .. math::
        D_{E,ij} = 1 - \exp\big(-\lVert H_{N,i} - H_{N,j} \rVert / \sqrt{d}\big), \qquad
        Y'_{ij} = \sigma\big(\mathrm{MLP}([D_{E,ij}, D_{ij}])\big)

    .. math::
        \hat{c} = W\,[F_{L2}(\textstyle\sum_i H_{N,i}) \,\Vert\, F_{L3}(\operatorname{mean}_{i \ne j} D_{ij})] + b

    ``GT`` is a stack of :class:`~groupdet.nn.layers.GraphTransformerLayer` with edge
    features initialised from D (or :class:`~groupdet.nn.layers.GATLayer` with
    ``config.gat``). The paper normalizes D_E "to [0, 1]"; here the map
    ``1 - exp(-x / sqrt(d))`` does that per pair, so a pair's affinity does not depend on
    who else is in the window (dividing by the window's largest distance would make every
    two-person window's D_E equal 1). Node features are summed, not averaged, before the
    count head, so the count can grow with the number of people.

    Args:
        config (DetectorConfig): architecture and ablation switches.

    Shapes:
        - **input:** ``x`` float32 ``[B, N, T, C]`` (C = :func:`groupdet.nn.features.node_channels`: 5, the paper's),
          ``dist`` float32 ``[B, N, N]`` (the track distance D), ``mask`` bool ``[B, N]``
        - **output:** :class:`DetectorOutput` with ``logits [B, N, N]``, ``count [B]``
    """

    def __init__(self, config: DetectorConfig) -> None:
        super().__init__()
        self.config = c = config
        self.encoder = TrackEncoder(node_channels(c), c.lstm_hidden)
        self.node_in = nn.Linear(c.lstm_hidden, c.dim) if c.lstm_hidden != c.dim else nn.Identity()
        if c.gat:
            self.edge_in = None
            self.layers = nn.ModuleList(
                GATLayer(c.dim, c.heads, c.ffn_mult, c.dropout) for _ in range(c.layers)
            )
        else:
            self.edge_in = nn.Linear(1, c.dim)
            self.layers = nn.ModuleList(
                GraphTransformerLayer(
                    c.dim, c.heads, c.ffn_mult, c.dropout, update_edges=i < c.layers - 1
                )
                for i in range(c.layers)
            )
        pair_in = 2 * c.dim + 1 if c.no_euclidean else 2
        self.affinity_mlp = nn.Sequential(
            nn.Linear(pair_in, c.affinity_hidden), nn.ReLU(), nn.Linear(c.affinity_hidden, 1)
        )
        self.count_nodes = nn.Sequential(nn.Linear(c.dim, c.count_hidden), nn.ReLU())  # F_L2
        self.count_dist = nn.Sequential(nn.Linear(1, c.count_hidden), nn.ReLU())  # F_L3
        self.count_out = nn.Linear(2 * c.count_hidden, 1)

    def reset_parameters(self) -> None:
        for m in self.modules():
            if m is not self and hasattr(m, "reset_parameters"):
                m.reset_parameters()

    def forward(self, x: torch.Tensor, dist: torch.Tensor, mask: torch.Tensor) -> DetectorOutput:
        """:meth:`forward_inference` when no gradient is recorded (eval mode, ``torch.no_grad``
        or ``torch.inference_mode``, not tracing) and the batch has more than
        :data:`SMALL_EDGES` edges, else :meth:`forward_reference`; both give the same
        outputs up to float rounding."""
        fast = not (
            self.training
            or torch.is_grad_enabled()
            or torch.jit.is_tracing()
            or torch.jit.is_scripting()
        )
        if fast and mask.shape[0] * mask.shape[1] ** 2 > SMALL_EDGES:
            return self.forward_inference(x, dist, mask)
        return self.forward_reference(x, dist, mask)

    def _concat_affinity_logits(self, hn: torch.Tensor, dist: torch.Tensor) -> torch.Tensor:
        """Affinity logits of the ``no_euclidean`` ablation: the MLP on ``[H_N,i, H_N,j, D_ij]``.

        The first linear layer is split by blocks so that no ``[B, N, N, 2 dim + 1]`` tensor
        is built; the result is symmetrized. Shapes: ``hn`` ``[B, N, dim]``, ``dist``
        ``[B, N, N]`` -> ``[B, N, N]``.
        """
        dim = self.config.dim
        first, rest = self.affinity_mlp[0], self.affinity_mlp[1:]
        w_i, w_j, w_d = first.weight.split([dim, dim, 1], dim=1)
        edge_term = dist.unsqueeze(-1) * w_d[:, 0]
        pre = (hn @ w_i.T).unsqueeze(2) + (hn @ w_j.T).unsqueeze(1) + edge_term + first.bias
        logits = rest(pre)[..., 0]
        return 0.5 * (logits + logits.transpose(1, 2))

    def forward_reference(
        self, x: torch.Tensor, dist: torch.Tensor, mask: torch.Tensor
    ) -> DetectorOutput:
        """The straightforward dense implementation (training, autograd, ONNX export)."""
        c = self.config
        B, N = mask.shape
        maskf = mask.to(x.dtype)
        edges = dist.unsqueeze(-1)  # [B, N, N, 1]
        h = self.node_in(self.encoder(x)) * maskf[..., None]
        e = None if self.edge_in is None else self.edge_in(edges)
        adj = neighbour_mask(nearest_people(dist, mask, c.attention_neighbours), N)
        hn = h
        for layer in self.layers:
            hn, e = layer(hn, e, mask, adj)
        hn = hn if c.no_residual else h + hn
        hn = hn * maskf[..., None]

        if c.no_euclidean:
            logits = self._concat_affinity_logits(hn, dist)
        else:
            diff = hn.unsqueeze(2) - hn.unsqueeze(
                1
            )  # exact differences (no |a|^2 + |b|^2 - 2ab cancellation)
            d2 = (diff * diff).sum(-1)
            de = 1.0 - torch.exp(-torch.sqrt(d2 + 1e-8) * (1.0 / math.sqrt(c.dim)))
            pairs = torch.cat([de.unsqueeze(-1), edges], dim=-1)
            logits = self.affinity_mlp(pairs)[..., 0]

        pair_mask = (
            maskf.unsqueeze(2)
            * maskf.unsqueeze(1)
            * (1.0 - torch.eye(N, dtype=x.dtype, device=x.device))
        )
        mean_d = (dist * pair_mask).sum((1, 2)) / pair_mask.sum((1, 2)).clamp_min(1.0)
        pooled = torch.cat(
            [self.count_nodes(hn.sum(1)), self.count_dist(mean_d.unsqueeze(-1))], dim=-1
        )
        count = self.count_out(pooled)[..., 0]
        return DetectorOutput(logits=logits, count=count)

    def forward_inference(
        self, x: torch.Tensor, dist: torch.Tensor, mask: torch.Tensor
    ) -> DetectorOutput:
        """:meth:`forward_reference` without autograd (``torch.no_grad`` or
        ``torch.inference_mode``, eval mode): the same math and outputs up to float
        rounding, faster. :meth:`forward` picks it by itself when no gradient is recorded.

        The edge stream of the graph transformer runs in blocks of rows
        (:meth:`~groupdet.nn.layers.GraphTransformerLayer.forward_blocks`): the first layer
        reads its edges as the affine map ``edge_in(D)`` of the track distance, later layers
        read the previous layer's blocks, and no ``[B, N, N, dim]`` tensor is built whole.
        The feature distance comes from ``torch.cdist`` on exact differences. With
        ``config.attention_neighbours`` = K and more than K + 1 people, the edge stream holds
        each person's K + 1 edges only
        (:meth:`~groupdet.nn.layers.GraphTransformerLayer.forward_neighbours`).
        """
        if self.training or torch.is_grad_enabled():
            raise RuntimeError(
                "GroupDetectorNet.forward_inference: call it in eval mode under torch.no_grad or torch.inference_mode"
            )
        c = self.config
        B, N = mask.shape
        maskf = mask.to(x.dtype)
        h = self.encoder.forward_inference(x)
        node_in = self.node_in
        if not isinstance(node_in, nn.Identity):
            h = F.linear(h, node_in.weight, node_in.bias)
        h = h.mul_(maskf[..., None])
        hn = h
        nearest = nearest_people(dist, mask, c.attention_neighbours)
        if self.edge_in is None:
            adj = neighbour_mask(nearest, N)
            for layer in self.layers:
                hn, _ = layer(hn, None, mask, adj)
        elif nearest is not None:
            # Each person's edges to the people they attend to only, [B * N, K] of them.
            K = nearest.shape[-1]
            cols = (nearest + (torch.arange(B) * N)[:, None, None]).view(B * N, K)
            affine = (
                torch.gather(dist, 2, nearest).view(B * N, K),
                self.edge_in.weight[:, 0],
                self.edge_in.bias,
            )
            e_rows = None
            for i, layer in enumerate(self.layers):
                hn, e_rows = layer.forward_neighbours(
                    hn, mask, cols, e_rows, affine if i == 0 else None
                )
        else:
            blocks = edge_blocks(B, N, max(1, EDGE_BLOCK // c.ffn_mult * 2))
            affine = (dist, self.edge_in.weight[:, 0], self.edge_in.bias)
            e_blocks = None
            for i, layer in enumerate(self.layers):
                hn, e_blocks = layer.forward_blocks(
                    hn, mask, blocks, e_blocks, affine if i == 0 else None
                )
        hn = hn if c.no_residual else h + hn
        hn = hn * maskf[..., None]

        if c.no_euclidean:
            logits = self._concat_affinity_logits(hn, dist)
        else:
            dn = torch.cdist(
                hn, hn, compute_mode="donot_use_mm_for_euclid_dist"
            )  # exact differences
            # D_E = 1 - exp(-sqrt(d^2 + 1e-8) / sqrt(dim)), in place
            de = (
                dn.square_()
                .add_(1e-8)
                .sqrt_()
                .mul_(-1.0 / math.sqrt(c.dim))
                .exp_()
                .neg_()
                .add_(1.0)
            )
            first, second = self.affinity_mlp[0], self.affinity_mlp[2]
            # The pair MLP as two matrix products on [B * N * N, 2] (broadcasting
            # multiply-adds over the narrow hidden layer are slower), in kept scratch memory.
            width = 2
            pairs = _scratch("pairs", B * N * N, width, de.dtype).view(B, N, N, width)
            torch.stack([de, dist], dim=-1, out=pairs)
            hidden = _scratch("pair_hidden", B * N * N, first.out_features, de.dtype)
            pre = torch.addmm(
                first.bias, pairs.view(B * N * N, width), first.weight.t(), out=hidden
            ).relu_()
            flat = torch.addmm(second.bias, pre, second.weight.t())
            logits = flat.view(B, N, N)

        pair_mask = maskf.unsqueeze(2) * maskf.unsqueeze(1)
        pair_mask.diagonal(dim1=1, dim2=2).zero_()
        mean_d = (dist * pair_mask).sum((1, 2)) / pair_mask.sum((1, 2)).clamp_min(1.0)
        cn, cd, co = self.count_nodes[0], self.count_dist[0], self.count_out
        pooled = torch.cat(
            [
                F.linear(hn.sum(1), cn.weight, cn.bias).relu_(),
                F.linear(mean_d.unsqueeze(-1), cd.weight, cd.bias).relu_(),
            ],
            dim=-1,
        )
        count = F.linear(pooled, co.weight, co.bias)[..., 0]
        return DetectorOutput(logits=logits, count=count)

    def num_parameters(self) -> int:
        return sum(p.numel() for p in self.parameters())
