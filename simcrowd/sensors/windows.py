"""Track windows straight from a :class:`~simcrowd.sensors.pipeline.Recording` (no files).

Windows follow JRDB-Act (``/work/shared/docs/jrdb-act.md``) exactly as
:func:`groupdet.datasets.jrdb.load_jrdb` builds them from the written files: key frames every
15 frames starting at frame 15, each window the frames ``k - 30, k - 28, ..., k`` (16
frames, every other frame). The ground truth of a key frame is its people with ``no_eval``
false and a box fully inside the image; with ``box_source="gt"`` they are the window's people
(with all their labelled boxes), with ``box_source="detections"`` the window's people are the
tracks present at the key frame. Group labels are the JRDB ``cluster_ID`` s
(:func:`cluster_ids`, as written to the label files) renumbered 0, 1, ... per key frame.
"""

from __future__ import annotations

import numpy as np

from groupdet.tracks import BOX_SOURCES, KeyFrameBoxes, Sample
from groupdet.tracks import canonical_labels
from groupdet.tracks import TrackWindow

from .pipeline import GroundTruthBoxes, Recording
from .visibility import OCCLUSION_TAGS

__all__ = ["cluster_ids", "cluster_offset", "no_eval", "inside_image", "recording_samples", "KEY_FRAME_STEP", "WINDOW_LENGTH", "WINDOW_STRIDE"]

KEY_FRAME_STEP = 15
WINDOW_LENGTH = 16
WINDOW_STRIDE = 2
FULLY_OCCLUDED = OCCLUSION_TAGS.index("Fully_occluded")


def cluster_ids(group: np.ndarray, person_id: np.ndarray, offset: int) -> np.ndarray:
    """JRDB ``cluster_ID`` per box: ``group + 1`` for people in a group, ``offset + person_id``
    for people alone (their own cluster, stable over the sequence). ``offset`` must exceed
    every ``group + 1`` of the sequence (see :func:`cluster_offset`)."""
    group = np.asarray(group, np.int64)
    return np.where(group >= 0, group + 1, offset + np.asarray(person_id, np.int64))


def cluster_offset(gt: GroundTruthBoxes) -> int:
    """The smallest power of ten above every group's cluster id (readable ids: 1000 + person)."""
    top = int(gt.group.max(initial=-1)) + 2
    return int(10 ** max(3, len(str(top))))


def no_eval(gt: GroundTruthBoxes) -> np.ndarray:
    """``bool[m]``: boxes excluded from evaluation (fully occluded people)."""
    return gt.occlusion == FULLY_OCCLUDED


def _windows(frame, ident, boxes, scores, keys, length, stride):
    """Yield (key, ids[n], boxes[n, T, 4], present[n, T], scores[n, T], rows_at_key[n]) per key frame."""
    starts = np.searchsorted(frame, keys - stride * (length - 1), side="left")
    ends = np.searchsorted(frame, keys, side="right")
    offsets = stride * (np.arange(length) - (length - 1))
    for k, a, b in zip(keys.tolist(), starts.tolist(), ends.tolist()):
        fr = frame[a:b]
        at_key = np.flatnonzero(fr == k)
        ids = ident[a:b][at_key]
        order = np.argsort(ids, kind="stable")
        ids, at_key = ids[order], at_key[order]
        n = ids.size
        wf = k + offsets
        sel = np.flatnonzero(np.isin(fr, wf) & np.isin(ident[a:b], ids))
        t = np.searchsorted(wf, fr[sel])
        i = np.searchsorted(ids, ident[a:b][sel])
        B = np.full((n, length, 4), np.nan, np.float32)
        P = np.zeros((n, length), bool)
        S = np.full((n, length), np.nan, np.float32)
        B[i, t] = boxes[a:b][sel]
        P[i, t] = True
        S[i, t] = scores[a:b][sel]
        yield k, wf, ids, B, P, S, a + at_key


def inside_image(boxes: np.ndarray, image_size: tuple[int, int]) -> np.ndarray:
    """``bool[m]``: xyxy boxes fully inside the image with positive size (JRDB's GT filter)."""
    W, H = image_size
    b = np.asarray(boxes)
    return (b[:, 2] > b[:, 0]) & (b[:, 3] > b[:, 1]) & (b[:, 0] >= 0) & (b[:, 1] >= 0) & (b[:, 2] <= W) & (b[:, 3] <= H)


def recording_samples(
    rec: Recording,
    box_source: str = "gt",
    label_detections: bool = False,
    length: int = WINDOW_LENGTH,
    stride: int = WINDOW_STRIDE,
    step: int = KEY_FRAME_STEP,
) -> list[Sample]:
    """One :class:`~groupdet.tracks.Sample` per key frame of ``rec``, exactly as
    :func:`groupdet.datasets.jrdb.load_jrdb` reads them back from the written files.

    Args:
        rec: a sensed sequence.
        box_source: ``"gt"`` (true boxes, scores 1, groups known) or ``"detections"`` (the
            tracker's boxes and scores; groups unknown, -1).
        label_detections: with ``box_source="detections"``, label each track with the group of
            the true person behind its key-frame box (false positives and people outside
            the ground truth get their own singleton labels): training data on noisy tracks.
        length, stride, step: window frames and key-frame spacing (JRDB-Act: 16, 2, 15).

    Returns:
        Samples in key-frame order (key frames ``step, 2 step, ...`` up to the last frame,
        empty ones included). ``gt``: the key frame's people with ``no_eval`` false and a
        box fully inside the image, groups numbered 0, 1, ... in person-id order. With
        ``box_source="gt"`` the window's people are exactly those, with all their boxes.
    """
    if box_source not in BOX_SOURCES:
        raise ValueError(f"box_source: expected one of {BOX_SOURCES}, got {box_source!r}")
    gt = rec.gt
    cid = cluster_ids(gt.group, gt.person_id, cluster_offset(gt))
    evaluated = ~no_eval(gt) & inside_image(gt.boxes, rec.image_size)
    last = int(rec.frames.max())
    keys = np.arange(step, last + 1, step, dtype=np.int64)
    common = dict(image_size=rec.image_size, wrap=rec.wrap, units="pixels", fps=rec.fps, source="simcrowd", sequence=rec.sequence)
    valid_gt = (gt.boxes[:, 2] > gt.boxes[:, 0]) & (gt.boxes[:, 3] > gt.boxes[:, 1])
    gt_windows = _windows(
        gt.frame[valid_gt], gt.person_id[valid_gt], gt.boxes[valid_gt].astype(np.float32), np.ones(int(valid_gt.sum()), np.float32), keys, length, stride
    )
    gt_rows = np.flatnonzero(valid_gt)
    det = rec.detections
    det_windows = None
    det_cid = np.full(len(det), -1, np.int64)
    if box_source == "detections":
        det_windows = _windows(det.frame, det.track_id, det.boxes.astype(np.float32), det.score.astype(np.float32), keys, length, stride)
        if label_detections and len(det):
            real = det.person_id >= 0
            lookup = {(f, p): c for f, p, c in zip(gt.frame.tolist(), gt.person_id.tolist(), cid.tolist())}
            det_cid[real] = [lookup.get((f, p), -1) for f, p in zip(det.frame[real].tolist(), det.person_id[real].tolist())]
    out: list[Sample] = []
    for k, wf, ids, B, P, S, rows in gt_windows:
        rows = gt_rows[rows]
        sel = evaluated[rows]
        gids = ids[sel]
        groups = canonical_labels(cid[rows][sel]) if sel.any() else np.zeros(0, np.int64)
        gt_k = KeyFrameBoxes(
            sequence=rec.sequence,
            key_frame=k,
            boxes=gt.boxes[rows][sel].astype(np.float32),
            groups=groups,
            scores=np.ones(gids.size, np.float32),
            person_ids=gids,
        )
        if det_windows is None:
            window = TrackWindow(boxes=B[sel], present=P[sel], person_ids=gids, frames=wf, groups=groups, scores=S[sel], **common)
        else:
            _, wf, ids, B, P, S, drows = next(det_windows)
            labels = None
            if label_detections:
                labels = det_cid[drows]
                lone = labels < 0
                labels[lone] = labels.max(initial=0) + 1 + np.arange(int(lone.sum()))
                labels = canonical_labels(labels) if labels.size else labels
            window = TrackWindow(boxes=B, present=P, person_ids=ids, frames=wf, groups=labels, scores=S, **common)
        out.append(Sample(window=window, gt=gt_k))
    return out
