"""Spectral clustering, the eigengap choice of k, deterministic k-means, components."""

import numpy as np
import pytest

from groupdet.clustering import (
    eigengap_k,
    kmeans_deterministic,
    spectral_clustering,
    threshold_components,
)
from groupdet.tracks import canonical_labels


def block_affinity(sizes, within=0.9, across=0.05, noise=0.05, seed=0):
    """Symmetric affinity with clear blocks of the given sizes, blocks shuffled in order."""
    rng = np.random.default_rng(seed)
    labels = np.repeat(np.arange(len(sizes)), sizes)
    perm = rng.permutation(len(labels))
    labels = labels[perm]
    same = labels[:, None] == labels[None, :]
    a = np.where(same, within, across) + rng.uniform(-noise, noise, same.shape)
    a = np.clip((a + a.T) / 2, 0, 1)
    np.fill_diagonal(a, 1)
    return a, labels


def same_partition(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return np.array_equal(a[:, None] == a[None, :], b[:, None] == b[None, :])


@pytest.mark.parametrize("sizes", [[3, 2, 1], [2, 2, 2, 2], [5], [1, 1, 1], [4, 3, 3, 2, 1, 1]])
def test_recovers_clear_blocks_with_eigengap_k(sizes):
    a, truth = block_affinity(sizes)
    assert eigengap_k(a) == len(sizes)
    labels = spectral_clustering(a)
    assert same_partition(labels, truth)
    assert labels.dtype == np.int64


def test_given_k_is_used_and_clipped():
    a, truth = block_affinity([3, 3, 2])
    assert same_partition(spectral_clustering(a, k=3), truth)
    assert spectral_clustering(a, k=2).max() == 1
    assert spectral_clustering(a, k=0).tolist() == [0] * 8  # clipped to 1
    assert spectral_clustering(a, k=99).tolist() == list(range(8))  # clipped to n


def test_deterministic_and_permutation_consistent():
    a, _ = block_affinity([4, 3, 3, 2], noise=0.2, within=0.6, across=0.2, seed=5)
    first = spectral_clustering(a)
    for _ in range(3):
        np.testing.assert_array_equal(spectral_clustering(a), first)
    # A relabelling of the people gives the same partition (clear structure).
    a2, truth = block_affinity([4, 3, 3, 2], seed=2)
    perm = np.random.default_rng(1).permutation(12)
    lab = spectral_clustering(a2)
    lab_p = spectral_clustering(a2[np.ix_(perm, perm)])
    assert same_partition(lab[perm], lab_p)


def test_labels_are_canonical():
    a, _ = block_affinity([2, 2, 2], seed=4)
    labels = spectral_clustering(a)
    first_seen = [labels.tolist().index(v) for v in range(labels.max() + 1)]
    assert first_seen == sorted(first_seen) and labels[0] == 0


def test_tiny_inputs():
    assert spectral_clustering(np.zeros((0, 0))).shape == (0,)
    assert spectral_clustering(np.ones((1, 1))).tolist() == [0]
    assert eigengap_k(np.ones((1, 1))) == 1
    # two people, no affinity: two groups; full affinity: one.
    assert spectral_clustering(np.array([[1.0, 0.0], [0.0, 1.0]])).tolist() == [0, 1]
    assert spectral_clustering(np.array([[1.0, 1.0], [1.0, 1.0]])).tolist() == [0, 0]


def test_eigengap_respects_max_k():
    # Four blocks of three in two pairs (0.9 within a block, 0.1 within a pair, 0 across):
    # normalized eigenvalues 1, 1, 0.806, 0.806, 0.032 x 8. The largest gap is after the
    # fourth (k = 4); with k capped below 4 the largest gap left is after the second.
    lab = np.repeat(np.arange(4), 3)
    a = np.where(
        lab[:, None] == lab[None], 0.9, np.where(lab[:, None] // 2 == lab[None] // 2, 0.1, 0.0)
    )
    np.fill_diagonal(a, 1.0)
    assert eigengap_k(a) == 4
    assert [eigengap_k(a, max_k=m) for m in range(1, 13)] == [1, 2, 2] + [4] * 9
    assert eigengap_k(a, max_k=0) == 1 and eigengap_k(a, max_k=99) == 4  # clipped to [1, n]
    assert spectral_clustering(a, k=eigengap_k(a, max_k=3)).tolist() == [0] * 6 + [1] * 6


def test_eigengap_on_singletons_and_its_tie_rule():
    # Six singletons: every normalized eigenvalue is 1, the only gap is after the sixth.
    a = np.eye(6)
    assert eigengap_k(a) == 6
    # Capped below 6 every gap considered is 0: among equal gaps the smallest k wins.
    assert [eigengap_k(a, max_k=m) for m in range(1, 8)] == [1, 1, 1, 1, 1, 6, 6]


def test_bad_affinity_is_rejected():
    with pytest.raises(ValueError, match="square"):
        eigengap_k(np.ones((2, 3)))
    with pytest.raises(ValueError, match="non-negative"):
        spectral_clustering(np.array([[1.0, -0.5], [-0.5, 1.0]]))
    with pytest.raises(ValueError, match="finite"):
        spectral_clustering(np.array([[1.0, np.nan], [np.nan, 1.0]]))


def test_kmeans_deterministic_separates_points():
    x = np.array([[0, 0], [0.1, 0], [5, 5], [5.1, 5], [10, 0]], float)
    assert kmeans_deterministic(x, 3).tolist() == [0, 0, 1, 1, 2]
    assert kmeans_deterministic(x, 1).tolist() == [0] * 5


def test_threshold_components_and_canonical_labels():
    d = np.array([[0, 0.2, 0.9, 0.9], [0.2, 0, 0.9, 0.4], [0.9, 0.9, 0, 0.9], [0.9, 0.4, 0.9, 0]])
    assert threshold_components(d, 0.5).tolist() == [0, 0, 1, 0]  # chaining 0-1-3
    assert threshold_components(d, 0.3).tolist() == [0, 0, 1, 2]
    assert threshold_components(d, 0.2).tolist() == [0, 1, 2, 3]  # strictly below
    assert threshold_components(np.zeros((0, 0)), 1).shape == (0,)
    assert canonical_labels(np.array([7, 3, 7, 9, 3])).tolist() == [0, 1, 0, 2, 1]


# --- the vectorised k-means against the straightforward implementation it replaced ---------


def reference_kmeans(x, k, iters=50):
    """Lloyd's k-means with farthest-point seeding from row 0, written out plainly."""
    n = x.shape[0]
    seeds = [0]
    d2 = ((x - x[0]) ** 2).sum(axis=1)
    for _ in range(1, k):
        nxt = int(np.argmax(d2))
        seeds.append(nxt)
        d2 = np.minimum(d2, ((x - x[nxt]) ** 2).sum(axis=1))
    centers = x[seeds].copy()
    labels = np.full(n, -1)
    for _ in range(iters):
        dist = ((x[:, None, :] - centers[None, :, :]) ** 2).sum(axis=2)
        new = np.argmin(dist, axis=1)
        if np.array_equal(new, labels):
            break
        labels = new
        for c in range(k):
            members = labels == c
            if members.any():
                centers[c] = x[members].mean(axis=0)
    return canonical_labels(labels)


def reference_spectral(affinity, k):
    a = (affinity + affinity.T) / 2
    np.fill_diagonal(a, 1.0)
    inv = 1.0 / np.sqrt(a.sum(axis=1))
    _, vecs = np.linalg.eigh(a * inv[:, None] * inv[None, :])
    emb = vecs[:, ::-1][:, :k]
    emb = emb / np.maximum(np.linalg.norm(emb, axis=1, keepdims=True), 1e-12)
    return reference_kmeans(emb, k)


@pytest.mark.parametrize("kind", ["normal", "lattice_ties", "unit_rows", "near_duplicates"])
def test_kmeans_matches_the_reference_exactly(kind):
    rng = np.random.default_rng(
        {"normal": 0, "lattice_ties": 1, "unit_rows": 2, "near_duplicates": 3}[kind]
    )
    for _ in range(150):
        n = int(rng.integers(2, 60))
        k = int(rng.integers(1, n + 1))
        d = int(rng.integers(1, 10))
        if kind == "normal":
            x = rng.normal(size=(n, d))
        elif kind == "lattice_ties":  # many exactly equal distances: first-index tie rules matter
            x = rng.integers(0, 3, size=(n, d)).astype(float)
        elif kind == "unit_rows":
            x = rng.normal(size=(n, d))
            x /= np.linalg.norm(x, axis=1, keepdims=True)
        else:
            c = rng.normal(size=(max(1, k // 2), d))
            x = c[rng.integers(0, len(c), n)] + rng.normal(0, 1e-9, (n, d))
        np.testing.assert_array_equal(kmeans_deterministic(x, k), reference_kmeans(x, k))


def test_spectral_clustering_matches_the_reference_on_random_affinities():
    rng = np.random.default_rng(7)
    for _ in range(60):
        n = int(rng.integers(3, 90))
        a = rng.random((n, n)) ** int(rng.integers(1, 10))
        a = (a + a.T) / 2
        k = int(rng.integers(2, n))
        np.testing.assert_array_equal(spectral_clustering(a, k=k), reference_spectral(a, k))


def test_kmeans_rejects_k_out_of_range():
    with pytest.raises(ValueError, match="k"):
        kmeans_deterministic(np.zeros((3, 2)), 4)
    assert kmeans_deterministic(np.zeros((0, 2)), 1).shape == (0,)


def test_average_linkage_cuts_at_the_mean_affinity():
    from groupdet.clustering import average_linkage

    a = np.eye(5)
    a[0, 1] = a[1, 0] = 0.9
    # 2 joins {0, 1} on average (0.7 + 0.2) / 2 = 0.45 < 0.5: stays apart; 3-4 at exactly 0.5 joins
    a[0, 2] = a[2, 0] = 0.7
    a[1, 2] = a[2, 1] = 0.2
    a[3, 4] = a[4, 3] = 0.5
    np.testing.assert_array_equal(average_linkage(a), [0, 0, 1, 2, 2])
    a[1, 2] = a[2, 1] = 0.4  # now (0.7 + 0.4) / 2 = 0.55: joins
    np.testing.assert_array_equal(average_linkage(a), [0, 0, 0, 1, 1])
    np.testing.assert_array_equal(average_linkage(a, threshold=0.6), [0, 0, 1, 2, 3])
    assert average_linkage(np.ones((1, 1))).tolist() == [0] and average_linkage(
        np.zeros((0, 0))
    ).shape == (0,)


def test_average_linkage_does_not_collapse_a_dense_window():
    # a dense window: 60 people in 20 triples, every triple found without choosing k
    sizes = [3] * 20
    a, labels = block_affinity(sizes, within=0.9, across=0.1, noise=0.05, seed=3)
    from groupdet.clustering import average_linkage

    got = average_linkage(a)
    assert len(set(got.tolist())) == 20
    assert all(len(set(got[labels == g].tolist())) == 1 for g in range(20))


def test_tree_cut_matches_scipys_fcluster():
    """The cut of the linkage tree gives scipy's fcluster clusters, ties and all."""
    from scipy.cluster.hierarchy import fcluster, linkage

    from groupdet.clustering import average_linkage, cut_tree_at
    from groupdet.tracks import canonical_labels

    rng = np.random.default_rng(0)
    for trial in range(300):
        n = int(rng.integers(2, 40))
        a = rng.random((n, n))
        if trial % 3 == 0:
            a = np.round(a * 4) / 4  # many equal affinities: tied merges
        a = (a + a.T) / 2
        np.fill_diagonal(a, 1.0)
        d = 1.0 - np.clip(a, 0.0, 1.0)
        z = linkage(d[np.triu_indices(n, 1)], method="average")
        for t in (0.0, 0.25, 0.5, float(rng.random()), 1.0):
            want = canonical_labels(fcluster(z, t=t, criterion="distance") - 1)
            np.testing.assert_array_equal(canonical_labels(cut_tree_at(z, n, t)), want)
        want = canonical_labels(fcluster(z, t=0.5, criterion="distance") - 1)
        np.testing.assert_array_equal(average_linkage(a, 0.5), want)


def test_tree_cut_matches_fcluster_on_trees_with_inversions():
    """Centroid linkage makes merges lower than merges below them: the cut still agrees."""
    from scipy.cluster.hierarchy import fcluster, linkage

    from groupdet.clustering import cut_tree_at
    from groupdet.tracks import canonical_labels

    rng = np.random.default_rng(1)
    inversions = 0
    for _ in range(200):
        n = int(rng.integers(3, 30))
        z = linkage(rng.random((n, 2)), method="centroid")
        inversions += int((np.diff(z[:, 2]) < 0).any())
        for t in np.quantile(z[:, 2], [0.1, 0.3, 0.5, 0.7, 0.9]):
            want = canonical_labels(fcluster(z, t=t, criterion="distance") - 1)
            np.testing.assert_array_equal(canonical_labels(cut_tree_at(z, n, float(t))), want)
    assert inversions > 0
