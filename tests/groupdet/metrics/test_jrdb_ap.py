"""The JRDB-Act G1..G5+ metric: hand-computed cases and the GT-box identity."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from groupdet.metrics.jrdb import BINS, box_iou, jrdb_group_ap, voc_ap
from groupdet.tracks import KeyFrameBoxes


def boxes_for(n: int, offset: float = 0.0) -> np.ndarray:
    """n disjoint boxes 50 px wide, 100 px apart (IoU 0 between any two)."""
    x = 100.0 * np.arange(n) + offset
    return np.stack([x, np.zeros(n), x + 50.0, np.full(n, 100.0)], axis=1).astype(np.float32)


def frame(groups, scores=None, boxes=None, seq="seq", kf=15) -> KeyFrameBoxes:
    groups = np.asarray(groups, np.int64)
    n = groups.shape[0]
    return KeyFrameBoxes(
        sequence=seq,
        key_frame=kf,
        boxes=boxes_for(n) if boxes is None else boxes,
        groups=groups,
        scores=np.ones(n) if scores is None else scores,
        person_ids=np.arange(n),
    )


def test_box_iou_hand_values():
    a = np.array([[0, 0, 10, 10]], np.float32)
    b = np.array([[5, 0, 15, 10], [0, 0, 10, 10], [20, 20, 30, 30], [3, 3, 3, 8]], np.float32)
    np.testing.assert_allclose(box_iou(a, b), [[50 / 150, 1.0, 0.0, 0.0]])


def test_voc_ap_hand_value():
    # precision 1, 1/2, 2/3 at recall 1/3, 1/3, 2/3 of 3 positives: monotone -> 1, 2/3, 2/3
    assert voc_ap(np.array([0.9, 0.8, 0.7]), np.array([1, 0, 1], bool), 3) == pytest.approx(5 / 9)
    assert voc_ap(np.zeros(0), np.zeros(0, bool), 4) == 0.0
    assert math.isnan(voc_ap(np.array([0.5]), np.array([False]), 0))


def test_voc_ap_ties_keep_input_order():
    tp = np.array([False, True])
    assert voc_ap(np.array([0.5, 0.5]), tp, 1) == pytest.approx(0.5)
    assert voc_ap(np.array([0.5, 0.5]), tp[::-1], 1) == pytest.approx(1.0)


def test_perfect_grouping_every_bin_is_one():
    gt = frame([1, 2, 2, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 5, 5])
    # Different ids, random scores: only the partition matters.
    det = frame([9, 7, 7, 0, 0, 0, 3, 3, 3, 3, 8, 8, 8, 8, 8, 8], scores=np.linspace(0.1, 0.9, 16))
    res = jrdb_group_ap([gt], [det])
    assert res.ap == {b: 1.0 for b in BINS}
    assert res.mAP == 1.0
    assert res.positives == {"G1": 1, "G2": 2, "G3": 3, "G4": 4, "G5+": 6}
    assert res.dropped == 0


def test_merged_pair_and_singleton():
    # GT: pair {0,1} (G2) and singleton {2} (G1); prediction merges all three.
    res = jrdb_group_ap([frame([5, 5, 6])], [frame([0, 0, 0])])
    assert res.ap["G2"] == 1.0
    assert res.ap["G1"] == 0.0  # the singleton is dropped, never recalled
    assert res.dropped == 1
    assert math.isnan(res.ap["G3"])
    assert res.mAP == pytest.approx(0.5)  # bins without GT are skipped
    assert res.as_dict() == {"G1": 0.0, "G2": 1.0, "G3": None, "G4": None, "G5+": None, "mAP": 0.5}


def test_split_triple_best_part_is_right_and_dropped_is_not_fp():
    # GT triple split 2 + 1; the dropped person has the highest score but costs no precision.
    res = jrdb_group_ap([frame([1, 1, 1])], [frame([4, 4, 2], scores=np.array([0.2, 0.3, 0.9]))])
    assert res.ap["G3"] == pytest.approx(2 / 3)
    assert res.true_positives["G3"] == 2
    assert res.predictions["G3"] == 2
    assert res.dropped == 1


def test_fp_in_a_mapped_group_takes_the_gt_bin():
    # GT pair; the prediction groups the pair with an extra box that matches nothing and
    # has the top score: its group maps to the GT pair, so the FP lands in G2.
    boxes = np.concatenate([boxes_for(2), [[1000, 0, 1050, 100]]]).astype(np.float32)
    det = frame([3, 3, 3], scores=np.array([0.9, 0.8, 0.95]), boxes=boxes)
    res = jrdb_group_ap([frame([1, 1])], [det])
    # FP, TP, TP: precision 0, 1/2, 2/3 at recall 0, 1/2, 1 -> AP = 2/3
    assert res.ap["G2"] == pytest.approx(2 / 3)
    assert res.predictions["G2"] == 3


def test_fp_without_mapped_group_takes_its_own_size():
    # Two FP boxes in their own predicted group (id 9, no GT group 9): size 2 -> G2, and
    # they outrank the correct pair.
    boxes = np.concatenate([boxes_for(2), [[1000, 0, 1050, 100], [1100, 0, 1150, 100]]]).astype(
        np.float32
    )
    det = frame([3, 3, 9, 9], scores=np.array([0.5, 0.4, 0.9, 0.8]), boxes=boxes)
    res = jrdb_group_ap([frame([1, 1])], [det])
    # FP FP TP TP: precision at recall 1/2 is 1/3, at 1 is 1/2 -> AP = 1/2 * 1/2 + 1/2 * 1/2
    assert res.ap["G2"] == pytest.approx(0.5)


def test_fp_raw_id_equal_to_a_gt_id_takes_that_bin():
    # The toolkit's rule: an unmatched predicted group keeps its raw id; if it equals a GT
    # group id of the frame the FP takes that GT group's bin (here the triple 7 -> G3).
    boxes = np.concatenate([boxes_for(3), [[1000, 0, 1050, 100]]]).astype(np.float32)
    det = frame([0, 0, 0, 7], scores=np.array([0.5, 0.5, 0.5, 0.9]), boxes=boxes)
    res = jrdb_group_ap([frame([7, 7, 7])], [det])
    assert res.predictions["G3"] == 4
    assert res.ap["G3"] == pytest.approx(0.75)  # FP first, then 3 TPs: 3/4 over full recall
    assert res.predictions["G1"] == 0


def test_detection_frame_without_gt_frame_is_all_fp():
    gt = [frame([0], kf=15)]
    det = [frame([0], scores=np.array([0.5]), kf=15), frame([0], scores=np.array([0.9]), kf=30)]
    res = jrdb_group_ap(gt, det)
    # the FP of key frame 30 (own size 1 -> G1) outranks the TP of key frame 15
    assert res.ap["G1"] == pytest.approx(0.5)
    assert res.frames == 2


def test_gt_frame_without_predictions_counts_positives():
    gt = [frame([0, 0], kf=15), frame([0, 0], kf=30)]
    res = jrdb_group_ap(gt, [frame([0, 0], kf=15)])
    assert res.positives["G2"] == 4
    assert res.ap["G2"] == pytest.approx(0.5)


def test_no_prediction_overlaps_any_gt():
    gt = frame([0, 0, 1])
    det = frame([0, 1], boxes=boxes_for(2, offset=5000.0), scores=np.array([0.3, 0.4]))
    res = jrdb_group_ap([gt], [det])
    assert res.ap["G1"] == 0.0 and res.ap["G2"] == 0.0
    assert res.true_positives == {b: 0 for b in BINS}
    assert sum(res.predictions.values()) == 2


def test_empty_inputs_and_empty_frames():
    res = jrdb_group_ap([], [])
    assert math.isnan(res.mAP) and all(math.isnan(v) for v in res.ap.values())
    empty = frame(np.zeros(0, np.int64), boxes=np.zeros((0, 4), np.float32))
    res = jrdb_group_ap([frame([0, 0])], [empty])
    assert res.ap["G2"] == 0.0 and res.positives["G2"] == 2


def test_degenerate_boxes_are_dropped():
    boxes = boxes_for(3)
    boxes[2] = [500, 0, 500, 100]  # x2 == x1
    # Without the degenerate third box the GT pair {0,1} is a pair, not a triple.
    res = jrdb_group_ap([frame([1, 1, 1], boxes=boxes)], [frame([1, 1, 1], boxes=boxes)])
    assert res.positives["G2"] == 2 and res.positives["G3"] == 0
    assert res.ap["G2"] == 1.0


def test_jittered_detections_match_like_gt_boxes():
    rng = np.random.default_rng(0)
    gt = frame([0, 0, 1, 2, 2, 2])
    jitter = gt.boxes + rng.uniform(-3, 3, gt.boxes.shape).astype(np.float32)
    det = frame([5, 5, 5, 1, 1, 2], boxes=jitter, scores=rng.uniform(size=6))
    ref = jrdb_group_ap([gt], [frame([5, 5, 5, 1, 1, 2])])
    assert jrdb_group_ap([gt], [det]).as_dict() == ref.as_dict()


def test_single_bin_variant():
    res = jrdb_group_ap([frame([5, 5, 6])], [frame([0, 0, 0])], single_bin=True)
    assert list(res.ap) == ["all"]
    assert res.ap["all"] == pytest.approx(2 / 3)
    assert res.as_dict() == {"all": pytest.approx(2 / 3), "mAP": pytest.approx(2 / 3)}


def test_large_ids_give_the_same_result():
    gt = frame([1, 1, 2, 3, 3, 3])
    det = frame([0, 0, 0, 1, 1, 2], scores=np.linspace(0.2, 0.7, 6))
    shifted_gt = frame(gt.groups + 10**7)
    shifted_det = frame(det.groups + 10**9, scores=det.scores)
    assert (
        jrdb_group_ap([shifted_gt], [shifted_det]).as_dict() == jrdb_group_ap([gt], [det]).as_dict()
    )


def test_bad_input():
    with pytest.raises(ValueError, match="twice"):
        jrdb_group_ap([frame([0]), frame([0])], [])
    with pytest.raises(ValueError, match="non-negative"):
        jrdb_group_ap([frame([-1])], [])
    with pytest.raises(ValueError, match="finite"):
        jrdb_group_ap([frame([0])], [frame([0], scores=np.array([np.nan]))])


# --- the identity: GT boxes as detections -> AP_k = fraction of bin-k people grouped right


def correct_counts_per_bin(gt_labels: list[int], pred_labels: list[int]) -> set[tuple[int, ...]]:
    """Plain Python: per-bin counts of correctly grouped people for every maximum-weight
    one-to-one mapping of predicted to GT groups (a set: equally good mappings may differ)."""
    size = {g: gt_labels.count(g) for g in set(gt_labels)}
    bin_of = {g: min(s, 5) - 1 for g, s in size.items()}
    preds = sorted(set(pred_labels))
    gts = sorted(set(gt_labels))
    weight = {
        (p, g): sum(1 for a, b in zip(pred_labels, gt_labels) if a == p and b == g)
        for p in preds
        for g in gts
    }
    best = -1
    outcomes: set[tuple[int, ...]] = set()
    options = gts + [None] * len(preds)
    for image in set(itertools.permutations(options, len(preds))):
        mapping = dict(zip(preds, image))
        w = sum(weight[(p, g)] for p, g in mapping.items() if g is not None)
        counts = [0] * 5
        for a, b in zip(pred_labels, gt_labels):
            if mapping[a] == b:
                counts[bin_of[b]] += 1
        if w > best:
            best, outcomes = w, {tuple(counts)}
        elif w == best:
            outcomes.add(tuple(counts))
    return outcomes


partitions = st.integers(1, 7).flatmap(
    lambda n: st.tuples(
        st.lists(st.integers(0, 3), min_size=n, max_size=n),
        st.lists(st.integers(0, 3), min_size=n, max_size=n),
    )
)


@settings(max_examples=60, deadline=None)
@given(frames=st.lists(partitions, min_size=1, max_size=3), seed=st.integers(0, 2**16))
def test_identity_with_gt_boxes(frames, seed):
    rng = np.random.default_rng(seed)
    gt, det = [], []
    possible = {(0, 0, 0, 0, 0)}
    positives = [0] * 5
    for k, (g, p) in enumerate(frames):
        gt.append(frame(g, kf=15 * (k + 1)))
        det.append(frame(p, scores=rng.uniform(size=len(p)), kf=15 * (k + 1)))
        outcomes = correct_counts_per_bin(g, p)
        possible = {tuple(a + b for a, b in zip(x, y)) for x in possible for y in outcomes}
        for lab in g:
            positives[min(g.count(lab), 5) - 1] += 1
    res = jrdb_group_ap(gt, det)
    assert [res.positives[b] for b in BINS] == positives
    assert res.predictions == res.true_positives  # no FP: every scored prediction is a TP
    got = tuple(round(res.ap[b] * positives[i]) if positives[i] else 0 for i, b in enumerate(BINS))
    assert got in possible
    for i, b in enumerate(BINS):
        if positives[i]:
            assert res.ap[b] == pytest.approx(got[i] / positives[i], abs=1e-12)
        else:
            assert math.isnan(res.ap[b])
