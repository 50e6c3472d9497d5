"""Training losses of the detector (Jahangard et al. 2023, Sec. III-E).

.. math::
    \\mathcal{L} = \\lambda_1 \\mathrm{BCE}(Y', Y) + \\lambda_2 \\mathcal{L}_{eig}
                 + \\lambda_3 \\mathrm{MSE}(\\hat c, c)

All three are computed on padded batches (:class:`groupdet.nn.GraphBatch`): padding and
the diagonal never enter a loss.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, ClassVar

import torch
import torch.nn.functional as F

from .params import BOOLEAN, Interval, Validated

__all__ = [
    "LossConfig",
    "LossTerms",
    "adjacency_bce",
    "eig_loss",
    "count_mse",
    "detector_loss",
    "indicator_basis",
]


@dataclass(frozen=True)
class LossConfig(Validated):
    """Weights of the three loss terms and the constants of :func:`eig_loss`.

    The defaults are the released code's weights (BCE 0.1, eig 5e-4, MSE 5e-4); the paper's
    text gives 5e-4 / 0.1 / 5e-4. Both are just configurations.

    ``per_window``: average the BCE over each window's pairs first, then over the windows,
    so that every window weighs the same (the plain mean over all pairs of a batch lets a
    dense window of 40 people outweigh twenty windows of 5).
    """

    bce: float = 0.1
    eig: float = 5e-4
    count: float = 5e-4
    alpha: float = 1.0
    beta: float = 1.0
    per_window: bool = False

    constraints: ClassVar = {
        "bce": [Interval(float, 0, None)],
        "eig": [Interval(float, 0, None)],
        "count": [Interval(float, 0, None)],
        "alpha": [Interval(float, 0, None)],
        "beta": [Interval(float, 0, None)],
        "per_window": [BOOLEAN],
    }

    def to_dict(self) -> dict[str, Any]:
        """The weights as a plain mapping (read back with :func:`groupdet.params.from_mapping`)."""
        return asdict(self)


@dataclass(frozen=True, eq=False)
class LossTerms:
    """The weighted total and its unweighted parts (scalar tensors)."""

    total: torch.Tensor
    bce: torch.Tensor
    eig: torch.Tensor
    count: torch.Tensor


def _pair_mask(labels: torch.Tensor) -> torch.Tensor:
    valid = labels >= 0
    N = labels.shape[1]
    eye = torch.eye(N, dtype=torch.bool, device=labels.device)
    return valid.unsqueeze(2) & valid.unsqueeze(1) & ~eye


def same_group(labels: torch.Tensor) -> torch.Tensor:
    """``float[B, N, N]``: 1 where i and j share a label (padding -1 never matches)."""
    return ((labels.unsqueeze(2) == labels.unsqueeze(1)) & (labels.unsqueeze(2) >= 0)).to(
        torch.float32
    )


def adjacency_bce(
    logits: torch.Tensor, labels: torch.Tensor, per_window: bool = False
) -> torch.Tensor:
    """Mean binary cross-entropy of the adjacency over the real off-diagonal pairs.

    .. math::
        -\\operatorname{mean}_{ij} \\big[ y_{ij} \\log \\sigma(z_{ij})
            + (1 - y_{ij}) \\log (1 - \\sigma(z_{ij})) \\big]

    Args:
        logits: ``float[B, N, N]``.
        labels: ``int64[B, N]`` group labels, -1 for padding.
        per_window: the mean over each window's pairs, then over the windows that have a
            pair (every window weighs the same), instead of the mean over all pairs.
    """
    m = _pair_mask(labels)
    if not bool(m.any()):  # only one-person graphs: nothing to classify
        return logits.sum() * 0.0
    if per_window:
        each = F.binary_cross_entropy_with_logits(logits, same_group(labels), reduction="none")
        mf = m.to(logits.dtype)
        pairs = mf.sum((1, 2))
        has = pairs > 0
        return ((each * mf).sum((1, 2))[has] / pairs[has]).mean()
    return F.binary_cross_entropy_with_logits(logits[m], same_group(labels)[m])


def indicator_basis(labels: torch.Tensor) -> torch.Tensor:
    """``float[B, N, G]``: column g is the unit indicator ``1_g / sqrt(|g|)`` of group g
    (zero columns for groups a graph does not have). Labels are 0..G_b-1, -1 for padding."""
    G = int(labels.max().item()) + 1 if labels.numel() else 0
    G = max(G, 1)
    onehot = (labels.unsqueeze(-1) == torch.arange(G, device=labels.device)).to(torch.float32)
    size = onehot.sum(1, keepdim=True)
    return onehot / size.clamp_min(1.0).sqrt()


def eig_loss(
    affinity: torch.Tensor, labels: torch.Tensor, alpha: float = 1.0, beta: float = 1.0
) -> torch.Tensor:
    r"""The eigendecomposition-free loss of Dang et al. 2018 on the predicted Laplacian.

    .. math::
        L' = \mathrm{diag}(Y'\mathbf{1}) - Y', \qquad
        \mathcal{L}_{eig} = \operatorname{mean}_g \Big[ e_g^\top L'^\top L' e_g
            + \alpha \exp\big(-\beta \lVert L'(I - e_g e_g^\top) \rVert_F^2\big) \Big]

    with :math:`e_g` the unit indicator of ground-truth group g (singletons included):
    a basis of the ground-truth Laplacian's null space, built from the labels, no
    eigensolver. Uses :math:`\lVert L'(I - e e^\top)\rVert_F^2 = \lVert L'\rVert_F^2 -
    \lVert L' e\rVert^2` for unit e. The mean runs over the groups of each graph, then over
    graphs.

    Args:
        affinity: ``float[B, N, N]`` predicted adjacency Y' in [0, 1] (diagonal ignored).
        labels: ``int64[B, N]`` labels 0..G_b-1, -1 for padding.
        alpha, beta: constants of the second term.

    Returns:
        scalar tensor.
    """
    valid = (labels >= 0).to(affinity.dtype)
    N = labels.shape[1]
    off = 1.0 - torch.eye(N, dtype=affinity.dtype, device=affinity.device)
    y = affinity * valid.unsqueeze(2) * valid.unsqueeze(1) * off
    lap = torch.diag_embed(y.sum(-1)) - y
    e = indicator_basis(labels)  # [B, N, G]
    le = lap @ e
    fit = (le * le).sum(1)  # [B, G]: ||L' e_g||^2
    frob = (lap * lap).sum((1, 2)).unsqueeze(-1)  # [B, 1]
    term = fit + alpha * torch.exp(-beta * (frob - fit).clamp_min(0.0))
    has = (e.sum(1) > 0).to(affinity.dtype)  # [B, G] groups present in each graph
    per_graph = (term * has).sum(-1) / has.sum(-1).clamp_min(1.0)
    graphs = (valid.sum(-1) > 0).to(affinity.dtype)
    return (per_graph * graphs).sum() / graphs.sum().clamp_min(1.0)


def count_mse(count: torch.Tensor, labels: torch.Tensor) -> torch.Tensor:
    """Mean squared error of the predicted number of groups ``float[B]`` against the labels'."""
    target = (labels.max(-1).values + 1).to(count.dtype)
    return F.mse_loss(count, target)


def detector_loss(
    logits: torch.Tensor, count: torch.Tensor, labels: torch.Tensor, config: LossConfig
) -> LossTerms:
    """The weighted sum of the three losses for one padded batch."""
    bce = adjacency_bce(logits, labels, config.per_window)
    eig = eig_loss(torch.sigmoid(logits), labels, config.alpha, config.beta)
    mse = count_mse(count, labels)
    total = config.bce * bce + config.eig * eig + config.count * mse
    return LossTerms(total=total, bce=bce, eig=eig, count=mse)
