"""The JRDB-Act social-grouping metric: per-size-bin AP G1..G5+ (toolkit ``task_3``) and its
single-bin variant (``task_2``).

Ehsanpour et al., "JRDB-Act: A Large-scale Dataset for Spatio-temporal Action, Social
Group and Activity Detection", CVPR 2022; the evaluation script ``JRDB_eval.py`` of the
public JRDB toolkit. The metric is person-level. Per key frame:

1. **GT size bins.** Each GT box gets the bin of its GT group's size in that key frame:
   1, 2, 3, 4 -> G1..G4, 5 or more -> G5+.
2. **Person matching.** Each predicted box takes the GT box of highest IoU (no one-to-one
   constraint); IoU >= 0.5 is a match, anything else a false positive (FP).
3. **Group id mapping.** Over the matched pairs the contingency matrix
   ``w[pred_group, gt_group]`` is built and a maximum-weight one-to-one assignment solved
   (Hungarian, :func:`scipy.optimize.linear_sum_assignment`). Every predicted box of a
   predicted group with matched members carries the mapped id afterwards.
4. **Class of each prediction.** Matched with mapped id == the GT group of its box: the
   bin of that GT group. Matched but wrongly grouped: *dropped* (neither TP nor FP). FP:
   the bin of the GT group whose id equals its (mapped) id if there is one, else the bin
   of the number of predictions in the frame that carry that id.
5. **Per-bin VOC AP at IoU 0.5.** Within each bin and key frame the predictions, by
   descending score, each take their highest-IoU GT box of the bin; a TP if IoU >= 0.5 and
   that box is not yet taken, else an FP (the VOC rule: no fall-back to the second-best
   box). Labels and scores are pooled over all key frames; positives are all GT boxes of
   the bin, also in key frames without predictions. AP is the VOC area under the
   precision/recall curve with precision made non-increasing from the right.
6. **mAP** is the mean over the bins that have GT; a bin without GT has AP NaN and is
   skipped.

With ground-truth boxes as detections there are no FPs, and AP_k is the fraction of the GT
people of bin k whose predicted group is correct after the mapping of step 3.

Conventions where the toolkit is silent or accidental (documented choices):

- **Score ties** keep their input order (stable sorts everywhere): key frames in the
  order of ``det``, boxes in the order of each :class:`KeyFrameBoxes`. The toolkit's order
  among equal scores depends on a heap and an unstable ``argsort``; give real confidences.
- **Assignment ties.** As in the toolkit, the assignment is solved on the matrix indexed
  by the raw group ids (the toolkit's is square, side ``max id + 1``; its all-zero rows
  above the largest predicted id are left out, which changes no choice of the solver: see
  ``_map_groups``), so the same of several equally good assignments is chosen. A smaller matrix of the same ids
  does not choose the same: with the ids compressed, the classes of 2 of 240 key frames
  of a simulated JRDB-layout set (ids up to about 1200) changed. Only a matrix of more
  than ``RAW_MATRIX_LIMIT`` entries is solved on compressed (order-preserving) ids, which
  can change the choice among equally good assignments; with ten predicted groups that
  takes GT ids above 1.5 million.
- **Ids of predicted groups without matched members** stay their raw ids, and an FP in
  such a group whose raw id equals a GT group id of the frame takes that GT group's bin
  (the toolkit does this; with ids numbered 1..k on both sides it happens often).
- **Degenerate boxes** (``x2 <= x1`` or ``y2 <= y1``) are removed from GT and predictions
  before anything else (the toolkit's box list refuses ``x2 < x1`` outright).
- A predicted key frame without a GT key frame is all FP (classed by rule 4 with no GT
  ids); the toolkit crashes on it. A key frame where no prediction overlaps any GT box
  likewise gives only FPs.
- GT difficulty is not used: the toolkit treats difficulty >= 2 as difficult, and its GT
  conversion script writes only 0 or 1.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..distance import iou
from ..errors import DataError
from ..tracks import KeyFrameBoxes

__all__ = [
    "BINS",
    "SINGLE_BIN",
    "IOU_THRESHOLD",
    "RAW_MATRIX_LIMIT",
    "JRDBResult",
    "jrdb_group_ap",
    "box_iou",
    "voc_ap",
]

BINS: tuple[str, ...] = ("G1", "G2", "G3", "G4", "G5+")
"""The size bins of toolkit task_3: GT group sizes 1, 2, 3, 4 and 5 or more."""
SINGLE_BIN: tuple[str, ...] = ("all",)
"""The one bin of toolkit task_2."""
IOU_THRESHOLD = 0.5
RAW_MATRIX_LIMIT = 1 << 24
"""Largest assignment matrix (entries) indexed by the raw group ids, as the toolkit does:
``(max predicted id + 1) * (max id + 1)`` in a key frame (see ``_map_groups``)."""

_DROPPED = -1


@dataclass(frozen=True)
class JRDBResult:
    """The result of :func:`jrdb_group_ap`.

    Attributes:
        ap: bin name -> AP as a fraction in [0, 1]; NaN for a bin without GT. Keys are
            :data:`BINS` (``"G1" .. "G5+"``), or :data:`SINGLE_BIN` (``"all"``) for the
            single-bin variant.
        mAP: mean of ``ap`` over the bins with GT; NaN if there is no GT at all.
        positives: bin name -> number of GT boxes of the bin (over all key frames).
        predictions: bin name -> number of predictions classed into the bin (TP + FP).
        true_positives: bin name -> number of TPs of the bin.
        dropped: number of matched but wrongly grouped predictions (neither TP nor FP).
        frames: number of distinct key frames seen (GT or prediction).
        single_bin: whether this is the single-bin variant (toolkit task_2).
    """

    ap: dict[str, float]
    mAP: float
    positives: dict[str, int]
    predictions: dict[str, int]
    true_positives: dict[str, int]
    dropped: int
    frames: int
    single_bin: bool

    def as_dict(self) -> dict[str, float | None]:
        """``{"G1": .., "G2": .., "G3": .., "G4": .., "G5+": .., "mAP": ..}`` (``{"all": ..,
        "mAP": ..}`` for the single bin), fractions, NaN turned into None (for JSON)."""
        out: dict[str, float | None] = {k: _none_if_nan(v) for k, v in self.ap.items()}
        out["mAP"] = _none_if_nan(self.mAP)
        return out

    def format_table(self) -> str:
        """A text table: AP in percent per bin and the mAP, GT people and predictions per
        bin, the number of key frames and of dropped predictions."""
        names = list(self.ap)
        width = 7

        def pct(v: float) -> str:
            return "-" if math.isnan(v) else f"{100.0 * v:.1f}"

        head = " " * 10 + "".join(f"{n:>{width}}" for n in names + ["mAP"])
        ap = (
            f"{'AP (%)':<10}"
            + "".join(f"{pct(self.ap[n]):>{width}}" for n in names)
            + f"{pct(self.mAP):>{width}}"
        )
        gt = f"{'GT people':<10}" + "".join(f"{self.positives[n]:>{width}}" for n in names)
        pred = f"{'predicted':<10}" + "".join(f"{self.predictions[n]:>{width}}" for n in names)
        lines = [
            head,
            ap,
            gt,
            pred,
            f"key frames: {self.frames}, dropped (matched, wrong group): {self.dropped}",
        ]
        if any(math.isnan(v) for v in self.ap.values()):
            lines.append(
                "-: no ground-truth person in a group of that size (the bin is left out of the mAP)"
            )
        return "\n".join(lines)


def _none_if_nan(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of every box in ``a`` (``float[k, 4]`` xyxy) with every box in ``b`` (``float[m, 4]``):
    ``float64[k, m]``. Areas without the VOC "+1"; boxes of zero area give IoU 0."""
    a = np.asarray(a, np.float64).reshape(-1, 4)
    b = np.asarray(b, np.float64).reshape(-1, 4)
    return iou(a[:, None, :], b[None, :, :])


def voc_ap(scores: np.ndarray, tp: np.ndarray, positives: int) -> float:
    """VOC average precision of detections with ``scores`` (``float[N]``) and TP flags
    (``bool[N]``) against ``positives`` GT boxes: the area under the precision/recall
    curve, precision made non-increasing from the right. Sorted by descending score with
    a stable sort (ties keep input order). NaN if ``positives == 0``; 0 without detections."""
    if positives <= 0:
        return float("nan")
    scores = np.asarray(scores, np.float64).reshape(-1)
    tp = np.asarray(tp, bool).reshape(-1)
    order = np.argsort(-scores, kind="stable")
    tp = tp[order]
    ctp = np.cumsum(tp)
    cfp = np.cumsum(~tp)
    precision = ctp / np.maximum(ctp + cfp, 1)
    recall = ctp / float(positives)
    precision = np.concatenate([[0.0], precision, [0.0]])
    recall = np.concatenate([[0.0], recall, [1.0]])
    precision = np.maximum.accumulate(precision[::-1])[::-1]
    steps = np.nonzero(recall[1:] != recall[:-1])[0] + 1
    return float(np.sum((recall[steps] - recall[steps - 1]) * precision[steps]))


def _size_bins(groups: np.ndarray, n_bins: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unique ids, their bin (``int64``) and the bin of every entry of ``groups``."""
    uniq, inverse, counts = np.unique(groups, return_inverse=True, return_counts=True)
    if n_bins == 1:
        bins_u = np.zeros(uniq.shape[0], np.int64)
    else:
        bins_u = np.minimum(counts, n_bins).astype(np.int64) - 1
    return uniq, bins_u, bins_u[inverse.reshape(-1)]


def _valid_rows(frame: KeyFrameBoxes) -> np.ndarray:
    b = frame.boxes
    return (b[:, 2] > b[:, 0]) & (b[:, 3] > b[:, 1])


def _map_groups(pred_ids: np.ndarray, gt_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Maximum-weight one-to-one assignment of predicted to GT group ids over matched pairs
    (``int64[k]`` each). Returns the distinct predicted ids and the GT id each maps to.

    The toolkit solves the square matrix ``w[pred id, gt id]`` of side ``max id + 1``. Its
    rows above the largest predicted id are all zero, and the solver
    (:func:`scipy.optimize.linear_sum_assignment`, rows in order) gives such a row the
    lowest free column without moving any earlier row: a fresh row's reduced costs are
    ``max(w) - v[j]`` with every dual ``v[j] <= 0`` and ``v[j] = 0`` on the free columns, so
    a free column is its shortest path at once. Dropping those rows therefore leaves the
    assignment of the others as the toolkit's (checked against the square matrix in the
    tests), at a cost of ``(max pred id + 1) (max id + 1)`` entries instead of ``(max id + 1)**2``.
    """
    upred = np.unique(pred_ids)
    top = int(max(pred_ids.max(), gt_ids.max()))
    rows = int(pred_ids.max()) + 1
    if rows * (top + 1) <= RAW_MATRIX_LIMIT:
        w = np.zeros((rows, top + 1), np.float64)  # counts, exact in float64: the solver's own type
        np.add.at(w, (pred_ids, gt_ids), 1.0)
        _, col = linear_sum_assignment(w.max() - w)
        return upred, col[upred].astype(np.int64)
    union = np.union1d(pred_ids, gt_ids)
    p = np.searchsorted(union, pred_ids)
    g = np.searchsorted(union, gt_ids)
    w = np.zeros((union.shape[0], union.shape[0]), np.int64)
    np.add.at(w, (p, g), 1)
    _, col = linear_sum_assignment(w.max() - w)
    return upred, union[col[np.searchsorted(union, upred)]]


def _classify_frame(
    gt: KeyFrameBoxes | None, det: KeyFrameBoxes, n_bins: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Steps 1-5 on one key frame.

    Returns ``(scores float64[k'], classes int64[k'], tp bool[k'])`` for the kept
    (non-degenerate) predictions; class -1 is "dropped".
    """
    keep = _valid_rows(det)
    boxes = det.boxes[keep]
    pgroups = det.groups[keep]
    scores = det.scores[keep].astype(np.float64)
    k = boxes.shape[0]
    if gt is not None:
        gkeep = _valid_rows(gt)
        gboxes = gt.boxes[gkeep]
        ggroups = gt.groups[gkeep]
    else:
        gboxes = np.zeros((0, 4), np.float32)
        ggroups = np.zeros(0, np.int64)
    m = gboxes.shape[0]
    guniq, gbins_u, gt_bins = _size_bins(ggroups, n_bins)
    classes = np.full(k, _DROPPED, np.int64)
    tp = np.zeros(k, bool)
    if k == 0:
        return scores, classes, tp

    if m > 0:
        iou = box_iou(boxes, gboxes)
        best = np.argmax(iou, axis=1)
        matched = iou[np.arange(k), best] >= IOU_THRESHOLD
    else:
        iou = np.zeros((k, 0))
        best = np.zeros(k, np.int64)
        matched = np.zeros(k, bool)

    labels = pgroups.copy()
    if matched.any():
        upred, mapped = _map_groups(pgroups[matched], ggroups[best[matched]])
        pos = np.searchsorted(upred, pgroups)
        pos_c = np.minimum(pos, upred.shape[0] - 1)
        has_map = upred[pos_c] == pgroups
        labels[has_map] = mapped[pos_c[has_map]]
        correct = matched & (labels == ggroups[best])
        classes[correct] = gt_bins[best[correct]]
    fp = ~matched
    if fp.any():
        luniq, linv, lcounts = np.unique(labels, return_inverse=True, return_counts=True)
        linv = linv.reshape(-1)
        own_bin = (np.zeros_like(lcounts) if n_bins == 1 else np.minimum(lcounts, n_bins) - 1)[linv]
        gpos = np.minimum(np.searchsorted(guniq, labels), max(guniq.shape[0] - 1, 0))
        in_gt = (guniq[gpos] == labels) if guniq.shape[0] else np.zeros(k, bool)
        fp_bin = np.where(in_gt, gbins_u[gpos] if guniq.shape[0] else 0, own_bin)
        classes[fp] = fp_bin[fp]

    # Step 5: VOC matching within each bin, by descending score (stable).
    scored = np.nonzero(classes >= 0)[0]
    if scored.size and m > 0:
        order = scored[np.argsort(-scores[scored], kind="stable")]
        same_bin = classes[order][:, None] == gt_bins[None, :]
        iou_bin = np.where(same_bin, iou[order], -1.0)
        target = np.argmax(iou_bin, axis=1)
        ok = iou_bin[np.arange(order.size), target] >= IOU_THRESHOLD
        target = np.where(ok, target, -1)
        valid = np.nonzero(ok)[0]
        _, first = np.unique(target[valid], return_index=True)
        tp[order[valid[first]]] = True
    return scores, classes, tp


def jrdb_group_ap(
    gt: Sequence[KeyFrameBoxes], det: Sequence[KeyFrameBoxes], single_bin: bool = False
) -> JRDBResult:
    """JRDB-Act social-grouping AP per GT group-size bin (toolkit task_3) or over one bin
    (task_2, ``single_bin=True``); see the module docstring for the exact rules.

    Args:
        gt: ground-truth key frames; ``boxes`` ``float32[m, 4]`` xyxy (pixels), ``groups``
            ``int64[m]`` non-negative ids, unique per group within the key frame. Scores are
            ignored. At most one entry per ``(sequence, key_frame)``.
        det: predicted key frames, matched to ``gt`` by ``(sequence, key_frame)``; ``scores``
            ``float32[k]`` are the box confidences that rank predictions. At most one entry
            per key.
        single_bin: one bin ``"all"`` for everyone instead of G1..G5+.

    Returns:
        :class:`JRDBResult`, APs as fractions in [0, 1].

    Raises:
        DataError: a key frame appears twice on one side, a group id is negative, or a
            score is not finite.
    """
    names = SINGLE_BIN if single_bin else BINS
    n_bins = len(names)
    gt_by_key: dict[tuple[str, int], KeyFrameBoxes] = {}
    for frame in gt:
        _check_frame(frame, "gt")
        if frame.key in gt_by_key:
            raise DataError(f"gt: key frame {frame.key} appears twice")
        gt_by_key[frame.key] = frame
    det_keys: set[tuple[str, int]] = set()
    all_scores: list[np.ndarray] = []
    all_classes: list[np.ndarray] = []
    all_tp: list[np.ndarray] = []
    dropped = 0
    for frame in det:
        _check_frame(frame, "det")
        if not np.all(np.isfinite(frame.scores)):
            raise DataError(f"det: key frame {frame.key}: scores must be finite")
        if frame.key in det_keys:
            raise DataError(f"det: key frame {frame.key} appears twice")
        det_keys.add(frame.key)
        scores, classes, tp = _classify_frame(gt_by_key.get(frame.key), frame, n_bins)
        all_scores.append(scores)
        all_classes.append(classes)
        all_tp.append(tp)
        dropped += int(np.count_nonzero(classes == _DROPPED))

    positives_arr = np.zeros(n_bins, np.int64)
    for frame in gt_by_key.values():
        _, _, gt_bins = _size_bins(frame.groups[_valid_rows(frame)], n_bins)
        positives_arr += np.bincount(gt_bins, minlength=n_bins)

    scores = np.concatenate(all_scores) if all_scores else np.zeros(0)
    classes = np.concatenate(all_classes) if all_classes else np.zeros(0, np.int64)
    tp = np.concatenate(all_tp) if all_tp else np.zeros(0, bool)
    ap: dict[str, float] = {}
    positives: dict[str, int] = {}
    predictions: dict[str, int] = {}
    true_pos: dict[str, int] = {}
    for c, name in enumerate(names):
        sel = classes == c
        ap[name] = voc_ap(scores[sel], tp[sel], int(positives_arr[c]))
        positives[name] = int(positives_arr[c])
        predictions[name] = int(np.count_nonzero(sel))
        true_pos[name] = int(np.count_nonzero(tp[sel]))
    with_gt = [v for v in ap.values() if not math.isnan(v)]
    mean = float(np.mean(with_gt)) if with_gt else float("nan")
    return JRDBResult(
        ap=ap,
        mAP=mean,
        positives=positives,
        predictions=predictions,
        true_positives=true_pos,
        dropped=dropped,
        frames=len(set(gt_by_key) | det_keys),
        single_bin=single_bin,
    )


def _check_frame(frame: KeyFrameBoxes, side: str) -> None:
    if frame.groups.size and int(frame.groups.min()) < 0:
        raise DataError(
            f"{side}: key frame {frame.key}: group ids must be non-negative, got {int(frame.groups.min())}"
        )
