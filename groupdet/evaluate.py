"""Run a group detector over a dataset's key frames and score it.

:func:`evaluate` runs a :class:`~groupdet.grouper.Grouper` on every sample's window and
scores the predictions two ways:

* **Grouping scores** (:class:`groupdet.metrics.GroupingScores`: group match at T = 2/3 and
  T = 1, G-MITRE, pairwise, ARI; P and R averaged over windows, F1 of the averages).
  With ground-truth boxes as input (``box_source="gt"``) the window's people are the annotated
  people: predicted labels are compared with ``window.groups``. With detector boxes
  (``box_source="detections"``) the window's people are detections: each annotated person of
  the key frame is matched one-to-one to a detection by the Hungarian algorithm on the
  key-frame box IoU, pairs with IoU >= 0.5 kept, and the scores are computed on the
  matched people only (unmatched annotated people and unmatched detections are left out;
  missed detections are penalized by the JRDB AP, not here).
  A key frame at which nobody is annotated is not a window (there is nothing to group): it
  is left out of these scores (its predictions still count for the JRDB AP, where false
  positives cost precision). The headline is the score on the windows whose ground truth
  has a group of two or more (``with_groups``): on windows without one, predicting
  "everyone alone" scores P = R = 1, so they dilute differences between methods; the score
  on all windows comes second (``docs/metrics.md``).
* **JRDB-Act AP** (:func:`groupdet.metrics.jrdb_group_ap`): the window's key-frame boxes
  with the predicted group ids and per-person scores as detections, against ``sample.gt``,
  scored on the JRDB toolkit's files of the run (:mod:`groupdet.datasets.jrdb.toolkit`): both
  sides are formatted as ``gt_group.txt`` / ``det_group.txt`` rows and read back, and the
  AP is computed on what was read. It therefore sees what the toolkit sees: the labels'
  own group ids (``cluster_ids``, JRDB ``cluster_ID``; the group assignment breaks ties by
  id), boxes and scores with the digits written, x clipped to the panorama, degenerate
  rows dropped; ``--toolkit-dir`` writes that same text, so ``groupdet jrdb-eval`` on the
  files gives the same figures, digit for digit.

**Timing**: ``ms_per_window`` is the median wall time of ``grouper.predict(window)`` over
the windows (one call per window, as a robot would run it per key frame; data loading and
scoring excluded).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from .datasets.jrdb.toolkit import ToolkitFiles, format_rows, panorama_width, sequence_ids
from .grouper import Grouper, GroupPrediction
from .metrics import GroupingScores, box_iou, jrdb_group_ap
from .params import Options, check_value
from .tracks import BOX_SOURCES, KeyFrameBoxes, Sample, key_frame_boxes

__all__ = ["EvalReport", "evaluate", "match_detections", "MATCH_IOU"]

#: IoU a detection needs with an annotated person's key-frame box to stand for it.
MATCH_IOU = 0.5


def _clean(value):
    """NaN -> None, numpy scalars -> Python, recursively (for JSON)."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return None if math.isnan(float(value)) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    return value


@dataclass(frozen=True, eq=False)
class EvalReport:
    """The result of :func:`evaluate`.

    Attributes:
        data: the data spec or name evaluated.
        model: the model spec or name.
        key_frames: number of key frames (samples) run.
        windows: number of windows scored: key frames with at least one annotated person.
        people: total number of window people (nodes) over the windows.
        with_groups: :meth:`GroupingScores.summary` over the windows whose GT has a group of
            >= 2 people (the headline).
        scores: the same over all windows.
        jrdb: ``{"G1", "G2", "G3", "G4", "G5+", "mAP"}`` fractions (None for a bin without GT).
        ms_per_window: median milliseconds of one ``predict`` call.
        scored_people: people the grouping scores were computed on (all people for GT
            boxes; the matched annotated people for detections).
        ground_truth, detections: the key frames the JRDB AP's files were made from;
            not part of :meth:`as_dict`.
        toolkit: the text of the JRDB toolkit's ``gt_group.txt`` and ``det_group.txt`` of
            the run, the files ``jrdb`` was computed on (``groupdet eval --toolkit-dir``
            writes them); not part of :meth:`as_dict`.
    """

    data: str
    model: str
    key_frames: int
    windows: int
    people: int
    with_groups: dict
    scores: dict
    jrdb: dict
    ms_per_window: float | None
    scored_people: int
    ground_truth: tuple[KeyFrameBoxes, ...] = field(default=(), repr=False)
    detections: tuple[KeyFrameBoxes, ...] = field(default=(), repr=False)
    toolkit: ToolkitFiles = field(default=ToolkitFiles("", ""), repr=False)

    def as_dict(self) -> dict:
        """``{"data", "model", "key_frames", "windows", "people", "with_groups": {"windows",
        "group_match", "gmitre", "pairwise", "ari"}, "group_match": {"2/3": {"precision",
        "recall", "f1"}, "1": {...}}, "gmitre": {...}, "pairwise": {...}, "ari", "jrdb":
        {"G1", .., "G5+", "mAP"}, "ms_per_window"}``: the windows with a labelled group first,
        then all windows at the top level; fractions, NaN as None."""
        s = self.scores
        return _clean(
            {
                "data": self.data,
                "model": self.model,
                "key_frames": self.key_frames,
                "windows": self.windows,
                "people": self.people,
                "with_groups": {
                    "windows": self.with_groups["windows"],
                    "group_match": self.with_groups["group_match"],
                    "gmitre": self.with_groups["gmitre"],
                    "pairwise": self.with_groups["pairwise"],
                    "ari": self.with_groups["ari"],
                },
                "group_match": s["group_match"],
                "gmitre": s["gmitre"],
                "pairwise": s["pairwise"],
                "ari": s["ari"],
                "jrdb": self.jrdb,
                "ms_per_window": self.ms_per_window,
            }
        )

    def format_table(self) -> str:
        """A readable multi-line table of the scores."""

        def num(v) -> str:
            return (
                "   -  " if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:6.3f}"
            )

        def pct(v) -> str:  # AP in percent, as in simcrowd demo and groupdet jrdb-eval
            return (
                "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{100 * v:.1f}"
            )

        d = self.as_dict()
        wg = d["with_groups"]
        ms = "-" if d["ms_per_window"] is None else f"{d['ms_per_window']:.3f}"
        lines = [
            f"data {d['data']}  model {d['model']}",
            f"{d['key_frames']} key frames, {d['windows']} windows with people, {d['people']} people, "
            f"{ms} ms per window (median)",
            "",
            f"{'':22}{'with a labelled group':^20}    {'all windows':^20}",
            f"{'':22}{'(' + str(wg['windows']) + ' windows)':^20}    {'(' + str(d['windows']) + ' windows)':^20}",
            f"{'':22}{'P':>6} {'R':>6} {'F1':>6}    {'P':>6} {'R':>6} {'F1':>6}",
        ]
        rows = (
            ("group match T=2/3", ("group_match", "2/3")),
            ("group match T=1", ("group_match", "1")),
            ("G-MITRE", ("gmitre",)),
            ("pairwise", ("pairwise",)),
        )
        for label, path in rows:
            a, b = wg, d
            for key in path:
                a, b = a[key], b[key]
            lines.append(
                f"{label:22}{num(a['precision'])} {num(a['recall'])} {num(a['f1'])}    "
                f"{num(b['precision'])} {num(b['recall'])} {num(b['f1'])}"
            )
        lines.append(f"{'ARI':22}{'':14}{num(wg['ari'])}    {'':14}{num(d['ari'])}")
        lines.append("")
        j = d["jrdb"]
        lines.append("JRDB-Act AP (%)  " + "  ".join(f"{k} {pct(v)}" for k, v in j.items()))
        if any(v is None for v in j.values()):
            lines.append(
                "-: no ground-truth person in a group of that size (the bin is left out of the mAP)"
            )
        return "\n".join(lines)


def match_detections(
    gt: KeyFrameBoxes, det_boxes: np.ndarray, min_iou: float = MATCH_IOU
) -> tuple[np.ndarray, np.ndarray]:
    """One-to-one matching of annotated people to detections on the key frame.

    Args:
        gt: the key frame's annotated people (``boxes float32[m, 4]``).
        det_boxes: ``float32[n, 4]`` the window's key-frame boxes, same units.
        min_iou: a matched pair needs at least this IoU.

    Returns:
        ``(gt_index int64[k], det_index int64[k])``: the Hungarian assignment maximizing the
        total IoU, restricted to pairs with IoU >= ``min_iou``, sorted by ``gt_index``.
    """
    m, n = len(gt), int(np.asarray(det_boxes).shape[0])
    if m == 0 or n == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    iou = np.asarray(box_iou(gt.boxes, np.asarray(det_boxes, np.float32)), np.float64)
    rows, cols = linear_sum_assignment(-iou)
    keep = iou[rows, cols] >= min_iou
    order = np.argsort(rows[keep], kind="stable")
    return rows[keep][order].astype(np.int64), cols[keep][order].astype(np.int64)


def evaluate(
    samples: Sequence[Sample],
    grouper: Grouper,
    progress: bool = True,
    box_source: str = "gt",
    data: str = "",
    model: str | None = None,
) -> EvalReport:
    """Run ``grouper`` on every sample and score it (see the module docstring).

    Every key frame is run and enters the JRDB AP; key frames with no annotated person are
    not windows for the grouping scores (with nothing to group, they would score a free
    P = R = 1); windows without a labelled group are left out of ``with_groups``. The JRDB
    AP is computed on the toolkit files of the run (``EvalReport.toolkit``): ``seq_id`` the
    index of the sequence in the sorted names of ``samples``, x clipped to the panorama
    width of wrapping windows.

    Args:
        samples: the dataset's key frames (:func:`groupdet.datasets.spec.load_samples`).
        grouper: any :class:`~groupdet.grouper.Grouper`.
        progress: a tqdm progress bar on stderr.
        box_source: ``"gt"`` (the windows hold the annotated people, scored against
            ``window.groups``) or ``"detections"`` (matched to ``sample.gt`` first).
        data: the name to report for the data.
        model: the name to report for the model (default ``grouper.name``).

    Returns:
        :class:`EvalReport`.

    Raises:
        DataError: a ground-truth group id the toolkit files cannot hold (negative), before
            anything is run.
    """
    check_value(box_source, [Options(*BOX_SOURCES)], "box_source")
    from tqdm.auto import tqdm

    seq_ids = sequence_ids([s.gt.sequence for s in samples] + [s.window.sequence for s in samples])
    width = panorama_width(s.window for s in samples)
    gt_rows = format_rows(
        [s.gt for s in samples], seq_ids, "gt", width
    )  # bad GT ids fail here, before the runs

    scores = GroupingScores()
    times: list[float] = []
    gts: list[KeyFrameBoxes] = []
    dets: list[KeyFrameBoxes] = []
    people = scored = windows = 0
    for sample in tqdm(
        samples,
        desc=f"eval {model or grouper.name}",
        unit="window",
        disable=None if progress else True,
    ):
        w = sample.window
        t0 = time.perf_counter()
        pred: GroupPrediction = grouper.predict(w)
        times.append(time.perf_counter() - t0)
        if pred.labels.shape != (w.n,):
            raise ValueError(
                f"{grouper.name}: predicted {pred.labels.shape} labels for a window of {w.n} people"
            )
        people += w.n
        gts.append(sample.gt)
        dets.append(key_frame_boxes(w, groups=pred.labels, scores=pred.scores))
        if len(sample.gt) == 0:
            continue  # nobody annotated: not a window
        windows += 1
        if box_source == "gt":
            scores.add(pred.labels, w.groups)
            scored += w.n
        else:
            gi, di = match_detections(sample.gt, w.key_boxes)
            scores.add(pred.labels[di], sample.gt.groups[gi])
            scored += len(gi)
    toolkit = ToolkitFiles.from_rows(gt_rows, format_rows(dets, seq_ids, "det", width))
    jrdb = jrdb_group_ap(*toolkit.frames()).as_dict()
    return EvalReport(
        data=data,
        model=grouper.name if model is None else model,
        key_frames=len(samples),
        windows=windows,
        people=people,
        with_groups=scores.summary(labelled_groups_only=True),
        scores=scores.summary(),
        jrdb=jrdb,
        ms_per_window=float(np.median(times) * 1e3) if times else None,
        scored_people=scored,
        ground_truth=tuple(gts),
        detections=tuple(dets),
        toolkit=toolkit,
    )
