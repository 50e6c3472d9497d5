"""Scores per person: how sure a grouping is, from its affinity and the key-frame box scores.

The JRDB-Act AP (:mod:`groupdet.metrics.jrdb`) ranks every predicted person by its score
(``GroupPrediction.scores``, the det file's box score). A real person in a wrong group is
neither a true nor a false positive there: only boxes matching nobody cost precision. These
functions turn a detector's affinity ``float[n, n]`` (same-group probabilities in [0, 1]),
its predicted labels ``int64[n]`` and the box scores ``float[n]`` into that score, under one
of :data:`SCORE_RULES` (the detector's ``score`` inference setting, ``docs/detector.md``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["SCORE_RULES", "person_confidence", "group_confidence", "person_scores"]


def person_confidence(affinity: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Grouping confidence per person, the score every detector writes to the toolkit files.

    For a member of a predicted group of two or more: the mean affinity to the other members
    of its group; for a person predicted alone: one minus its largest affinity to anyone
    else; 1 in a window of one person. It reads "how sure is the detector that this person
    belongs exactly where it was put".

    Args:
        affinity: ``float[n, n]`` same-group affinity in [0, 1].
        labels: ``int64[n]`` predicted groups.

    Returns:
        ``float32[n]`` in [0, 1].
    """
    n = len(labels)
    if n <= 1:
        return np.ones(n, np.float32)
    a = np.asarray(affinity, np.float64).copy()
    np.fill_diagonal(a, 0.0)
    same = labels[:, None] == labels[None, :]
    np.fill_diagonal(same, False)
    mates = same.sum(1)
    cohesion = (a * same).sum(1) / np.maximum(mates, 1)
    alone = 1.0 - a.max(1)
    return np.clip(np.where(mates > 0, cohesion, alone), 0.0, 1.0).astype(np.float32)


def group_confidence(affinity: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """The probability that each predicted group is right, from the affinities inside it
    against those across it, given to every member.

    For a predicted group G: ``inside(G)``, the mean affinity over the pairs of its members
    (1 for a group of one), times ``1 - across(G)``, one minus the largest affinity between
    a member and anyone outside G (0 when nobody is outside). With the affinities read as
    independent same-group probabilities this is the chance that a typical pair inside
    belongs together and that no one outside belongs with the group: it is high only when
    the cluster is tight *and* apart from the rest. Unlike :func:`person_confidence`, every
    member of a group gets the same value, and a group of one is doubted as much as its
    closest neighbour is likely to be its mate.

    Args:
        affinity: ``float[n, n]`` same-group affinity in [0, 1] (symmetrised here).
        labels: ``int64[n]`` predicted groups.

    Returns:
        ``float32[n]`` in [0, 1]; 1 in a window of one person.
    """
    labels = np.asarray(labels)
    n = len(labels)
    if n <= 1:
        return np.ones(n, np.float32)
    a = np.clip(np.asarray(affinity, np.float64), 0.0, 1.0)
    a = (a + a.T) / 2
    np.fill_diagonal(a, 0.0)
    _, inv, sizes = np.unique(labels, return_inverse=True, return_counts=True)
    inv = inv.reshape(-1)
    k = sizes.shape[0]
    onehot = np.zeros((n, k))
    onehot[np.arange(n), inv] = 1.0
    inside_sum = onehot.T @ a @ onehot  # [k, k]: summed affinity between groups
    pairs = sizes * (sizes - 1)
    inside = np.where(pairs > 0, np.diag(inside_sum) / np.maximum(pairs, 1), 1.0)
    outside = inv[:, None] != np.arange(k)[None, :]  # [n, k]: person outside group
    across = np.zeros(k)
    for g in range(k):  # k <= n, each a vector max: cheap next to the network
        members = inv == g
        if (~members).any():
            across[g] = a[np.ix_(members, outside[:, g])].max()
    return np.clip(inside * (1.0 - across), 0.0, 1.0)[inv].astype(np.float32)


#: How a detector turns its grouping and the key-frame box scores into the score per person
#: (``GroupPrediction.scores``, the det file's box score that the JRDB-Act AP ranks by):
#: ``product`` (:func:`person_confidence` x box score), ``group`` (:func:`group_confidence`
#: x box score), ``odds`` (box score b and group confidence q combined as the probability
#: that the person's entry is a true positive when b is the chance the box is a real person
#: and q the chance its group is right: ``b q / (b q + 1 - b)``, b at most 0.999; the
#: JRDB-Act AP counts a real person in a wrong group as neither true nor false positive, so
#: only a false box costs precision) and ``box`` (the box score
#: alone). See :func:`person_scores`.
SCORE_RULES = ("product", "group", "odds", "box")

#: ``odds`` reads a box score above this as this: boxes scored 1 (a clean sensor) are then
#: ordered by their group confidence instead of tying.
_SURE = 0.999


def person_scores(
    rule: str, affinity: np.ndarray, labels: np.ndarray, box_scores: np.ndarray | None
) -> np.ndarray:
    """The score per person under one of :data:`SCORE_RULES`.

    Args:
        rule: a name in :data:`SCORE_RULES`.
        affinity: ``float[n, n]`` same-group affinity in [0, 1].
        labels: ``int64[n]`` predicted groups.
        box_scores: ``float[n]`` key-frame detection confidences in [0, 1], or None (all 1).

    Returns:
        ``float32[n]`` in [0, 1].

    Raises:
        ValueError: an unknown rule.
    """
    n = len(labels)
    b = np.ones(n) if box_scores is None else np.clip(np.asarray(box_scores, np.float64), 0, 1)
    if rule == "product":
        s = person_confidence(affinity, labels) * b
    elif rule == "group":
        s = group_confidence(affinity, labels) * b
    elif rule == "odds":
        q = group_confidence(affinity, labels).astype(np.float64)
        sure = np.minimum(b, _SURE)  # a box scored 1 still leaves the group to rank by
        s = sure * q / (sure * q + (1.0 - sure))
    elif rule == "box":
        s = b
    else:
        raise ValueError(f"score rule {rule!r}: expected one of {', '.join(SCORE_RULES)}")
    return np.clip(s, 0.0, 1.0).astype(np.float32)
