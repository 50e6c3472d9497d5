"""Spectral clustering, the eigengap choice of k, deterministic k-means, components."""

import numpy as np
import pytest

from groupdet.clustering import (
    canonical_labels,
    eigengap_k,
    kmeans_deterministic,
    spectral_clustering,
    threshold_components,
)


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
    a = np.eye(6)  # six singletons: eigengap says 6
    assert eigengap_k(a) == 6
    assert eigengap_k(a, max_k=3) <= 3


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
