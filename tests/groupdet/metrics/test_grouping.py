"""Grouping scores: group match, G-MITRE, pairwise, ARI and the window accumulator."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from groupdet.metrics.grouping import (
    GroupingScores,
    adjusted_rand_index,
    f1,
    gmitre,
    group_match,
    labels_to_partition,
    pairwise_prf,
)


def test_f1():
    assert f1(0.5, 1.0) == pytest.approx(2 / 3)
    assert f1(0.0, 0.0) == 0.0


def test_group_match_hand_cases():
    gt = [[1, 2, 3], [4, 5], [6]]
    # {1,2} matches {1,2,3} at 2/3, {4,5} exactly; singleton 6 is ignored on both sides.
    pred = [[1, 2], [3], [4, 5], [6]]
    assert group_match(pred, gt, 2 / 3) == (1.0, 1.0)
    assert group_match(pred, gt, 1.0) == (0.5, 0.5)
    # {1,2,3,4} vs {1,2,3}: 3/4 >= 2/3 but not exact
    assert group_match([[1, 2, 3, 4], [5, 6]], gt, 2 / 3) == (0.5, 0.5)
    # {1,2,3,4,5,6} vs {1,2,3}: 3/6 < 2/3
    assert group_match([[1, 2, 3, 4, 5, 6]], gt, 2 / 3) == (0.0, 0.0)


def test_group_match_edge_cases():
    assert group_match([[1], [2]], [[1], [2]], 2 / 3) == (1.0, 1.0)
    assert group_match([[1], [2]], [[1, 2]], 2 / 3) == (1.0, 0.0)
    assert group_match([[1, 2]], [[1], [2]], 2 / 3) == (0.0, 1.0)
    assert group_match([], [], 1.0) == (1.0, 1.0)
    with pytest.raises(ValueError, match="threshold"):
        group_match([[1, 2]], [[1, 2]], 0.0)
    with pytest.raises(ValueError, match="more than once"):
        group_match([[1, 2], [2, 3]], [[1, 2]], 1.0)


def test_each_gt_group_counted_once():
    # Two predicted groups both match the same GT group at T = 1/2: still one TP.
    assert group_match([[1, 2], [3, 4]], [[1, 2, 3, 4]], 0.5) == (0.5, 1.0)


def test_gmitre_counts_distinct_clusters():
    # The trap: label-change counting gives recall 0; distinct clusters give 0.5.
    assert gmitre([[1, 3], [2]], [[1, 2, 3]]) == (0.5, 0.5)


def test_gmitre_hand_cases():
    assert gmitre([[1, 2], [3]], [[1, 2], [3]]) == (1.0, 1.0)
    # all alone predicted, truth one pair + a singleton: augmented truth {1,2},{1'},{2'},{3,3'}
    # recall: pair split -> 0 of 1, {3,3'} kept -> 1 of 1 -> 1/2; precision: {1,1'} and
    # {2,2'} each split over truth clusters (0), {3,3'} kept (1) -> 1/3
    p, r = gmitre([[1], [2], [3]], [[1, 2], [3]])
    assert r == pytest.approx(0.5)
    assert p == pytest.approx(1 / 3)
    assert gmitre([], []) == (1.0, 1.0)


def test_missing_people_are_singletons():
    assert gmitre([[1, 2]], [[1, 2], [3]]) == gmitre([[1, 2], [3]], [[1, 2], [3]])
    assert pairwise_prf([[1, 2]], [[1, 2], [3]]) == (1.0, 1.0)


def test_pairwise_hand_and_edge_cases():
    # pred pairs {12,13,23}, gt pairs {12}: P = 1/3, R = 1
    assert pairwise_prf([[1, 2, 3]], [[1, 2], [3]]) == (pytest.approx(1 / 3), 1.0)
    assert pairwise_prf([[1], [2]], [[1], [2]]) == (1.0, 1.0)
    assert pairwise_prf([[1], [2]], [[1, 2]]) == (1.0, 0.0)
    assert pairwise_prf([[1, 2]], [[1], [2]]) == (0.0, 1.0)


def test_ari_hand_value_and_degenerate_cases():
    # classic example: sklearn's docstring adjusted_rand_score([0,0,1,2],[0,0,1,1]) = 0.5714...
    assert adjusted_rand_index([0, 0, 1, 1], [0, 0, 1, 2]) == pytest.approx(0.5714285714285714)
    assert adjusted_rand_index([], []) == 1.0
    assert adjusted_rand_index([3], [7]) == 1.0
    assert adjusted_rand_index([0, 1, 2], [5, 6, 7]) == 1.0
    assert adjusted_rand_index([0, 0, 0], [1, 1, 1]) == 1.0
    assert adjusted_rand_index([0, 0, 0, 0], [0, 1, 2, 3]) == 0.0
    with pytest.raises(ValueError, match="lengths"):
        adjusted_rand_index([0, 1], [0])


@settings(max_examples=60, deadline=None)
@given(
    st.integers(0, 12).flatmap(
        lambda n: st.tuples(
            st.lists(st.integers(0, 4), min_size=n, max_size=n),
            st.lists(st.integers(0, 4), min_size=n, max_size=n),
        )
    )
)
def test_ari_matches_sklearn(pair):
    metrics = pytest.importorskip("sklearn.metrics")
    a, b = pair
    assert adjusted_rand_index(a, b) == pytest.approx(metrics.adjusted_rand_score(b, a), abs=1e-12)


def groups_of(labels):
    out = {}
    for i, lab in enumerate(labels):
        out.setdefault(lab, []).append(i)
    return list(out.values())


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 9).flatmap(
        lambda n: st.tuples(
            st.lists(st.integers(0, 3), min_size=n, max_size=n),
            st.lists(st.integers(0, 3), min_size=n, max_size=n),
        )
    )
)
def test_scores_in_range_and_perfect_on_identity(pair):
    a, b = groups_of(pair[0]), groups_of(pair[1])
    for fn in (
        lambda p, g: group_match(p, g, 2 / 3),
        lambda p, g: group_match(p, g, 1.0),
        gmitre,
        pairwise_prf,
    ):
        p, r = fn(a, b)
        assert 0.0 <= p <= 1.0 and 0.0 <= r <= 1.0
        assert fn(b, b) == (1.0, 1.0)
    # G-MITRE and pairwise precision are the recall of the swapped problem
    assert gmitre(a, b) == gmitre(b, a)[::-1]
    assert pairwise_prf(a, b) == pairwise_prf(b, a)[::-1]


def test_gmitre_against_brute_force_definition():
    # Independent computation on explicit augmented element sets.
    def mitre_recall(truth, pred):
        num = den = 0
        for s in truth:
            num += len(s) - len({i for i, q in enumerate(pred) for x in s if x in q})
            den += len(s) - 1
        return num / den

    def augment(groups):
        out = []
        for g in groups:
            out += [set(g) | {f"{g[0]}'"}] if len(g) == 1 else [set(g)] + [{f"{x}'"} for x in g]
        return out

    people = range(6)
    rng = np.random.default_rng(3)
    for _ in range(30):
        a = groups_of(rng.integers(0, 3, len(people)).tolist())
        b = groups_of(rng.integers(0, 3, len(people)).tolist())
        expect = (mitre_recall(augment(a), augment(b)), mitre_recall(augment(b), augment(a)))
        assert gmitre(a, b) == pytest.approx(expect)


def test_labels_to_partition():
    np.testing.assert_array_equal(labels_to_partition([-1, 0, -1, 0, 2]), [3, 0, 4, 0, 2])


def test_grouping_scores_summary_and_floor():
    scores = GroupingScores()
    scores.add([0, 0, 1], [5, 5, -1])  # perfect, has a group
    scores.add([0, 0, 1], [-1, -1, -1])  # merges two lone people; no GT group
    scores.add([0, 1, 2], [-1, -1, -1])  # everyone alone, correctly: P = R = 1 (the floor)
    s = scores.summary()
    assert s["windows"] == 3
    gm = s["group_match"]["2/3"]
    assert gm["precision"] == pytest.approx(2 / 3)  # 1, 0, 1
    assert gm["recall"] == pytest.approx(1.0)  # 1, 1, 1
    assert gm["f1"] == pytest.approx(f1(2 / 3, 1.0))
    assert set(s) == {"group_match", "gmitre", "pairwise", "ari", "windows"}
    assert set(s["group_match"]) == {"2/3", "1"}
    assert set(s["gmitre"]) == {"precision", "recall", "f1"}
    only = scores.summary(labelled_groups_only=True)
    assert only["windows"] == 1
    assert only["group_match"]["1"] == {"precision": 1.0, "recall": 1.0, "f1": 1.0}
    assert only["ari"] == 1.0
    assert s["ari"] == pytest.approx((1.0 + 0.0 + 1.0) / 3)


def test_grouping_scores_empty_and_bad_lengths():
    scores = GroupingScores()
    s = scores.summary()
    assert s["windows"] == 0 and s["ari"] is None and s["gmitre"]["f1"] is None
    with pytest.raises(ValueError, match="lengths"):
        scores.add([0, 1], [0])


def test_label_changes_bug_is_absent_for_all_orderings():
    # For any order of the members, truth [[a, b, c]] split as {a, c}, {b} has recall 1/2.
    for a, b, c in itertools.permutations([1, 2, 3]):
        assert gmitre([[a, c], [b]], [[a, b, c]])[1] == 0.5
