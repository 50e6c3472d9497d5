"""Partitioning an affinity matrix into groups: spectral clustering and helpers.

Spectral clustering after Ng, Jordan & Weiss (2001): the k leading eigenvectors of the
symmetric normalized affinity ``D^-1/2 A D^-1/2``, rows normalized to unit length, then
k-means. The number of groups is either given (the detector's cardinality head) or picked
from the spectrum by the largest eigengap (the self-tuning idea of Zelnik-Manor & Perona
2004, in its eigengap form).

Everything is deterministic: k-means starts from farthest-point seeds chosen from row 0,
and since both the seeding and Lloyd's iterations depend only on distances between rows,
the result does not depend on eigenvector signs or on the basis chosen inside a repeated
eigenvalue's eigenspace.
"""

from __future__ import annotations

import numpy as np
from scipy.cluster.hierarchy import linkage
from scipy.sparse.csgraph import connected_components

from .params import Interval, check_value
from .tracks import canonical_labels

__all__ = [
    "spectral_clustering",
    "eigengap_k",
    "kmeans_deterministic",
    "threshold_components",
    "average_linkage",
]


def _normalized_affinity(affinity: np.ndarray) -> np.ndarray:
    a = np.asarray(affinity, np.float64)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise ValueError(f"affinity: expected a square matrix, got shape {a.shape}")
    if not np.isfinite(a).all() or (a < 0).any():
        raise ValueError("affinity: expected finite, non-negative values")
    a = (a + a.T) / 2
    a = a.copy()
    np.fill_diagonal(a, 1.0)  # self-affinity: every node is its own neighbour
    deg = a.sum(axis=1)
    inv = 1.0 / np.sqrt(deg)
    return a * inv[:, None] * inv[None, :]


#: From this many people on, the eigendecomposition goes through torch (below it numpy's
#: smaller call overhead wins).
_TORCH_EIGH_MIN = 16


def _eigh(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending) and eigenvectors of the symmetric ``float64[n, n]`` matrix.

    From :data:`_TORCH_EIGH_MIN` people on through torch's LAPACK (MKL): for the n ~ 200
    graphs of a crowded key frame it is about 20% faster than numpy's. The labels do not
    depend on the choice (k-means only reads distances between embedded rows, see the
    module docstring; checked label-identical on 170 detector affinities).
    """
    if m.shape[0] < _TORCH_EIGH_MIN:
        return np.linalg.eigh(m)
    import torch

    vals, vecs = torch.linalg.eigh(torch.from_numpy(np.ascontiguousarray(m, np.float64)))
    return vals.numpy(), vecs.numpy()


def eigengap_k(affinity: np.ndarray, max_k: int | None = None) -> int:
    """Number of groups from the largest gap between eigenvalues of the normalized affinity.

    Args:
        affinity: ``float[n, n]`` symmetric, non-negative.
        max_k: largest k considered (default n).

    Returns:
        k in [1, max_k]: the k whose gap ``lambda_k - lambda_{k+1}`` (eigenvalues in
        decreasing order) is largest; with n <= 1, n.
    """
    n = affinity.shape[0]
    if n <= 1:
        return n
    m = _normalized_affinity(affinity)
    return _eigengap_from_values(np.linalg.eigvalsh(m), max_k)


def _eigengap_from_values(ascending: np.ndarray, max_k: int | None) -> int:
    """:func:`eigengap_k` from the eigenvalues of the normalized affinity (ascending)."""
    n = ascending.shape[0]
    vals = ascending[::-1]
    max_k = n if max_k is None else max(1, min(int(max_k), n))
    ext = np.append(vals, 0.0)  # gap after the last eigenvalue: k = n possible
    gaps = ext[:max_k] - ext[1 : max_k + 1]
    return int(np.argmax(gaps) + 1)


def kmeans_deterministic(x: np.ndarray, k: int, iters: int = 50) -> np.ndarray:
    """Lloyd's k-means with farthest-point seeding from row 0.

    Args:
        x: ``float[n, d]`` points.
        k: number of clusters, 1 <= k <= n.
        iters: most Lloyd iterations (it stops earlier when no label changes).

    Returns:
        ``int64[n]`` labels in [0, k), canonical order (see :func:`canonical_labels`).

    Vectorised: each step scores all points against all centres with one matrix product
    (``|x|^2 + |c|^2 - 2 x.c``) and recomputes, from the exact differences
    ``sum((x - c)^2)``, only the rows whose best and second-best scores lie within a
    rounding margin of each other, so every decision (nearest centre, farthest point,
    first index on ties) is the one the exact distances give. Centres are updated with one
    sorted segment sum.
    """
    x = np.asarray(x, np.float64)
    n = x.shape[0]
    k = int(k)
    if n == 0:
        return np.zeros(0, np.int64)
    check_value(k, [Interval(int, 1, n)], "kmeans_deterministic.k")
    xx = np.einsum("ij,ij->i", x, x)
    # Error of the matrix-product distances is about d * eps * (|x|^2 + |c|^2); this
    # margin is orders of magnitude above it.
    tol = 1e-8 * max(float(xx.max()), 1e-300)
    seeds = _farthest_point_seeds(x, xx, k, tol)
    centers = x[seeds].copy()
    labels = np.full(n, -1)
    for _ in range(iters):
        new = _nearest_center(x, xx, centers, tol)
        if np.array_equal(new, labels):
            break
        labels = new
        order = np.argsort(labels, kind="stable")  # members of a cluster in index order
        counts = np.bincount(labels, minlength=k)
        present = np.flatnonzero(counts)
        starts = (np.cumsum(counts) - counts)[present]
        sums = np.add.reduceat(x[order], starts, axis=0)
        centers[present] = (
            sums / counts[present, None]
        )  # = x[members].mean(axis=0); empty keep theirs
    return canonical_labels(labels)


#: Below this many point-centre pairs the exact distances are cheaper than the matrix product.
_SMALL = 64

#: Up to this many elements (points x centres x dimensions) the exact differences are
#: computed directly, for the seeds and every Lloyd step: for the graphs of a key frame
#: (n ~ 20, k ~ 10) a few large numpy calls cost less than the matrix product's refinements.
_EXACT_ELEMENTS = 1 << 15


def _exact_sq_dist(x: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``float64[m, p]``: ``sum((x_i - c_j)^2)`` from exact differences."""
    return ((x[:, None, :] - c[None, :, :]) ** 2).sum(axis=2)


def _nearest_center(x: np.ndarray, xx: np.ndarray, centers: np.ndarray, tol: float) -> np.ndarray:
    """``int64[n]`` index of the nearest centre by exact squared distance (first on ties)."""
    if x.shape[0] * centers.shape[0] <= _SMALL or x.size * centers.shape[0] <= _EXACT_ELEMENTS:
        return np.argmin(_exact_sq_dist(x, centers), axis=1)
    g = xx[:, None] + np.einsum("ij,ij->i", centers, centers)[None, :] - 2.0 * (x @ centers.T)
    best = np.argmin(g, axis=1)
    near = g <= g[np.arange(len(best)), best][:, None] + tol
    unsure = np.flatnonzero(near.sum(axis=1) > 1)
    if unsure.size:
        best[unsure] = np.argmin(_exact_sq_dist(x[unsure], centers), axis=1)
    return best


def _farthest_point_seeds(x: np.ndarray, xx: np.ndarray, k: int, tol: float) -> list[int]:
    """k seeds: row 0, then repeatedly the point farthest (exact squared distance) from the
    seeds so far, the first such point on ties."""
    seeds = [0]
    if k == 1:
        return seeds
    if x.shape[0] * k <= _SMALL:  # few points: the exact distances directly
        d2 = ((x - x[0]) ** 2).sum(axis=1)
        for _ in range(1, k):
            nxt = int(np.argmax(d2))
            seeds.append(nxt)
            d2 = np.minimum(d2, ((x - x[nxt]) ** 2).sum(axis=1))
        return seeds
    if x.size * x.shape[0] <= _EXACT_ELEMENTS:  # all exact pairwise distances at once
        pair = _exact_sq_dist(x, x)
        dmin = pair[0].copy()
        for _ in range(1, k):
            nxt = int(dmin.argmax())
            seeds.append(nxt)
            np.minimum(dmin, pair[nxt], out=dmin)
        return seeds
    g = xx[:, None] + xx[None, :] - 2.0 * (x @ x.T)  # approximate, refined below
    dmin = g[0].copy()
    for _ in range(1, k):
        top = float(dmin.max())
        cand = np.flatnonzero(dmin >= top - tol)
        if cand.size == 1:
            nxt = int(cand[0])
        else:
            exact = _exact_sq_dist(x[cand], x[seeds]).min(axis=1)
            nxt = int(cand[np.argmax(exact)])
        seeds.append(nxt)
        np.minimum(dmin, g[nxt], out=dmin)
    return seeds


def spectral_clustering(
    affinity: np.ndarray, k: int | None = None, max_k: int | None = None
) -> np.ndarray:
    """Partition n people by spectral clustering of their affinity.

    Args:
        affinity: ``float[n, n]`` symmetric, non-negative (1 = surely the same group).
        k: number of groups; clipped to [1, n]. ``None`` picks it with :func:`eigengap_k`.
        max_k: upper bound for the eigengap choice.

    Returns:
        ``int64[n]`` group labels 0..k-1 in order of first appearance.
    """
    affinity = np.asarray(affinity, np.float64)
    n = affinity.shape[0]
    if n == 0:
        return np.zeros(0, np.int64)
    if n == 1:
        return np.zeros(1, np.int64)
    m = _normalized_affinity(affinity)
    if k is None:
        # One eigendecomposition serves both the choice of k and the embedding.
        vals, vecs = _eigh(m)
        k = _eigengap_from_values(vals, max_k)
    else:
        k = int(min(max(int(k), 1), n))
        vecs = None
    if k == 1:
        return np.zeros(n, np.int64)
    if k == n:
        return np.arange(n, dtype=np.int64)
    if vecs is None:
        _, vecs = _eigh(m)
    emb = vecs[:, ::-1][:, :k]
    emb = emb / np.maximum(np.linalg.norm(emb, axis=1, keepdims=True), 1e-12)
    return kmeans_deterministic(emb, k)


def threshold_components(distance: np.ndarray, threshold: float) -> np.ndarray:
    """Connected components of the graph with an edge where ``distance < threshold``.

    Args:
        distance: ``float[n, n]`` symmetric.
        threshold: edges strictly below it join two people.

    Returns:
        ``int64[n]`` labels in order of first appearance.
    """
    n = distance.shape[0]
    if n == 0:
        return np.zeros(0, np.int64)
    adj = np.asarray(distance) < threshold
    _, labels = connected_components(adj, directed=False)
    return canonical_labels(labels)


def average_linkage(affinity: np.ndarray, threshold: float = 0.5) -> np.ndarray:
    """Groups by average-linkage agglomerative clustering of ``1 - affinity``.

    Two clusters merge while the mean of ``1 - affinity`` over their cross pairs is at most
    ``1 - threshold``: a group is kept together when its members are, on average, more
    likely than ``threshold`` to belong with each other. Unlike spectral clustering no
    number of groups is chosen, so it does not collapse on dense windows where the
    eigengap finds one large cluster. Deterministic (scipy's linkage on the condensed
    matrix, ties in input order).

    Args:
        affinity: ``float[n, n]`` pairwise same-group probabilities in [0, 1] (symmetrized).
        threshold: the affinity a merge needs on average.

    Returns:
        ``int64[n]`` labels in order of first appearance.
    """
    a = np.asarray(affinity, np.float64)
    n = a.shape[0] if a.ndim == 2 else -1
    if a.ndim != 2 or a.shape[1] != n:
        raise ValueError(f"affinity: expected a square matrix, got shape {a.shape}")
    if n <= 1:
        return np.zeros(n, np.int64)
    d = 1.0 - np.clip((a + a.T) * 0.5, 0.0, 1.0)
    iu = np.triu_indices(n, 1)
    z = linkage(d[iu], method="average")
    return canonical_labels(cut_tree_at(z, n, 1.0 - threshold))


def cut_tree_at(z: np.ndarray, n: int, t: float) -> np.ndarray:
    """``int64[n]`` flat clusters of a linkage matrix ``z`` (``float64[n - 1, 4]``, scipy's
    format) cut at height ``t``: what ``scipy.cluster.hierarchy.fcluster(z, t,
    criterion="distance")`` gives (up to the labels' numbering), without its validation of
    ``z``, which costs more than the cut on the small trees of a key frame.

    A merge joins its two clusters when no merge inside it, itself included, is higher than
    ``t`` (fcluster's rule, which also holds where float rounding makes a merge lower than
    one below it). Labels are the root node ids, any order.
    """
    parent = np.arange(2 * n - 1)
    highest = np.zeros(2 * n - 1)  # the highest merge at or below each node (0 for a person)
    for i, (a, b, h, _) in enumerate(z.tolist()):
        a, b, node = int(a), int(b), n + i
        highest[node] = top = max(h, highest[a], highest[b])
        if top <= t:
            parent[a] = parent[b] = node
    # every person's root: follow merged links upwards (each link goes to a higher node id,
    # so one pass from the top down resolves all of them)
    for node in range(2 * n - 2, -1, -1):
        parent[node] = parent[parent[node]]
    return parent[:n].astype(np.int64)
