"""Sensor faults applied to a cut window: misses (random and in bursts), box jitter, false
positives with noisy scores, track fragmentation and identity switches.

The sensor pipeline (:func:`simcrowd.sensors.pipeline.sense`) models faults on a camera's
boxes over a whole sequence; the world view (meters, :func:`simcrowd.datasets.io.world_samples`)
has no sensor, and neither has bursts of misses. :func:`apply_faults` corrupts one
:class:`~groupdet.tracks.TrackWindow` in either unit with the faults of a
:class:`WindowFaults`, as a tracker would have reported the window:

=================  ===========================================================================
fault              model (``T`` window frames, the last the key frame)
=================  ===========================================================================
identity switch    each frame but the key frame, each pair of boxes overlapping (IoU above
                   ``switch_iou``) swaps the two tracks' histories up to that frame with
                   probability ``switch``; labels stay with the person at the key frame
miss               every box dropped with probability ``miss``
burst              each person, with probability ``burst``, loses a run of consecutive frames
                   (length uniform in [2, T]); a person missed at the key frame leaves the
                   window (a tracker reports no track there)
fragmentation      with ``gap`` frames (source frames, not window frames): a track's history
                   before a gap longer than ``gap`` is cut off (a new track id after it)
jitter             box centres move by ``N(0, jitter x box size)`` per frame and axis
scores             a real box's score is ``1 - |N(0, score_sigma)|``, at least 0.05
false positives    ``Poisson(fp)`` ghost tracks at the key frame, each a still box of the
                   median person's size within the people's extent (2 box sizes around it),
                   seen for ``Geometric(1 / fp_length)`` window frames up to the key frame,
                   scores uniform in [0.05, ``fp_score_max``], each its own group
=================  ===========================================================================

Random draws, in order: switches, misses, bursts, jitter, scores, ghosts; a window with
the same faults and generator state gives the same output bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from groupdet.tracks import Sample, TrackWindow

__all__ = ["WindowFaults", "apply_faults", "apply_faults_sample"]


@dataclass(frozen=True)
class WindowFaults:
    """The faults of one window (all off by default).

    Attributes:
        miss: probability each box is dropped, in [0, 1].
        burst: probability each person loses one run of frames, in [0, 1].
        jitter: box centre noise std, a fraction of the box's width / height.
        fp: mean number of ghost tracks at the key frame (>= 0).
        fp_length: mean ghost track length, window frames (>= 1).
        fp_score_max: ghosts' highest score, in [0.05, 1].
        switch: probability per overlapping pair and frame of an identity switch.
        switch_iou: IoU above which two boxes overlap.
        gap: the longest gap (source frames) a track survives; None: never fragments.
        score_sigma: real boxes' score noise (0: scores stay as they are).
    """

    miss: float = 0.0
    burst: float = 0.0
    jitter: float = 0.0
    fp: float = 0.0
    fp_length: float = 3.0
    fp_score_max: float = 0.6
    switch: float = 0.0
    switch_iou: float = 0.3
    gap: int | None = None
    score_sigma: float = 0.0

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def _iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of box rows ``a[k, 4]`` and ``b[k, 4]`` (x1, y1, x2, y2)."""
    w = np.clip(np.minimum(a[:, 2], b[:, 2]) - np.maximum(a[:, 0], b[:, 0]), 0, None)
    h = np.clip(np.minimum(a[:, 3], b[:, 3]) - np.maximum(a[:, 1], b[:, 1]), 0, None)
    inter = w * h
    area = lambda x: (x[:, 2] - x[:, 0]) * (x[:, 3] - x[:, 1])
    union = area(a) + area(b) - inter
    return np.where(union > 0, inter / np.where(union > 0, union, 1), 0.0)


def _switch(boxes, present, scores, f: WindowFaults, rng) -> None:
    n, T = present.shape
    if n < 2 or f.switch <= 0:
        return
    i, j = np.triu_indices(n, 1)
    # Frame by frame, the pairs present at t, in pair order, each with one draw. A swap at t
    # rewrites frames up to t only, so frame t is as given when its turn comes: the pairs,
    # overlaps and draws of every frame are found at once (one draw of all of them is the
    # frames' draws one after the other), then the swaps run in the same order.
    both = present[i, : T - 1] & present[j, : T - 1]  # [pairs, T - 1]
    t_at, p_at = both.T.nonzero()  # by frame, then pair
    if t_at.size == 0:
        return
    hit = (rng.random(t_at.size) < f.switch).nonzero()[0]
    t_at, pi, pj = t_at[hit], i[p_at[hit]], j[p_at[hit]]  # the overlap asked of these alone
    on = _iou(boxes[pi, t_at], boxes[pj, t_at]) > f.switch_iou
    for a, b, t in zip(pi[on].tolist(), pj[on].tolist(), t_at[on].tolist()):
        for arr in (boxes, present, scores):
            arr[[a, b], : t + 1] = arr[[b, a], : t + 1]


def _fragment(present: np.ndarray, frames: np.ndarray, gap: int) -> None:
    """Cut every track's history before its last gap longer than ``gap`` source frames."""
    rows, cols = present.nonzero()  # by person, then frame
    frames = np.asarray(frames)[cols]
    # source frames missing between a person's two boxes in a row, where too many
    long = ((rows[1:] == rows[:-1]) & (frames[1:] - frames[:-1] - 1 > gap)).nonzero()[0]
    cut = dict(zip(rows[long].tolist(), cols[long + 1].tolist()))  # each person's last
    for p, end in cut.items():
        present[p, :end] = False


def apply_faults(
    window: TrackWindow, faults: WindowFaults, rng: np.random.Generator
) -> TrackWindow:
    """``window`` as a faulty sensor would have reported it (see the module table).

    Args:
        window: a window in meters or pixels, every person present at the key frame.
        faults: what goes wrong.
        rng: the only source of randomness.

    Returns:
        A new window: people missed at the key frame removed, ghosts appended (ids and
        group labels above every existing one), boxes float32, absent boxes NaN.
    """
    f = faults
    n, T = window.present.shape
    boxes = np.array(window.boxes, np.float64)
    present = np.array(window.present, bool)
    scores = np.nan_to_num(np.array(window.scores, np.float64), nan=1.0)
    boxes = np.where(present[..., None], boxes, 0.0)
    _switch(boxes, present, scores, f, rng)
    if f.miss > 0:
        present &= rng.random((n, T)) >= f.miss
    if f.burst > 0 and n:
        hit = rng.random(n) < f.burst
        length = rng.integers(2, max(T, 2) + 1, size=n)
        start = rng.integers(0, T, size=n)
        for p in np.flatnonzero(hit):
            present[p, start[p] : start[p] + length[p]] = False
    if f.gap is not None:
        _fragment(present, window.frames, int(f.gap))
    size = np.stack([boxes[..., 2] - boxes[..., 0], boxes[..., 3] - boxes[..., 1]], axis=-1)
    if f.jitter > 0:
        shift = rng.normal(0.0, 1.0, (n, T, 2)) * f.jitter * size
        boxes = boxes + np.concatenate([shift, shift], axis=-1)
    if f.score_sigma > 0:
        noisy = 1.0 - np.abs(rng.normal(0.0, f.score_sigma, (n, T)))
        scores = np.clip(np.minimum(scores, noisy), 0.05, 1.0)
    keep = present[:, -1]
    boxes, present, scores = boxes[keep], present[keep], scores[keep]
    ids = np.asarray(window.person_ids)[keep]
    groups = None if window.groups is None else np.asarray(window.groups)[keep]
    k = int(rng.poisson(f.fp)) if f.fp > 0 else 0
    if k and n:
        ref = np.asarray(window.boxes)[np.asarray(window.present)]
        w, h = np.median(ref[:, 2] - ref[:, 0]), np.median(ref[:, 3] - ref[:, 1])
        lo, hi = ref[:, :2].min(axis=0) - 2 * np.array([w, h]), ref[:, :2].max(axis=0)
        hi = hi + 2 * np.array([w, h])
        corner = lo + rng.random((k, 2)) * (hi - lo)
        life = np.minimum(rng.geometric(1.0 / max(f.fp_length, 1.0), size=k), T)
        g_box = np.repeat(np.concatenate([corner, corner + [w, h]], axis=1)[:, None], T, axis=1)
        if f.jitter > 0:
            shift = rng.normal(0.0, 1.0, (k, T, 2)) * f.jitter * np.array([w, h])
            g_box = g_box + np.concatenate([shift, shift], axis=-1)
        g_present = np.arange(T)[None, :] >= (T - life)[:, None]
        g_score = 0.05 + (f.fp_score_max - 0.05) * rng.random((k, T))
        top = int(window.person_ids.max(initial=-1)) + 1
        boxes = np.concatenate([boxes, g_box])
        present = np.concatenate([present, g_present])
        scores = np.concatenate([scores, g_score])
        ids = np.concatenate([ids, top + np.arange(k)])
        if groups is not None:
            gtop = int(np.asarray(window.groups).max(initial=-1)) + 1
            groups = np.concatenate([groups, gtop + np.arange(k)])
    boxes = np.where(present[..., None], boxes, np.nan).astype(np.float32)
    scores = np.where(present, scores, np.nan).astype(np.float32)
    if window.wrap and window.image_size is not None:
        width = float(window.image_size[0])
        shift = np.floor(boxes[..., 0] / width) * width
        boxes[..., 0] -= shift
        boxes[..., 2] -= shift
    return replace(
        window, boxes=boxes, present=present, person_ids=ids, groups=groups, scores=scores
    )


def apply_faults_sample(sample: Sample, faults: WindowFaults, rng: np.random.Generator) -> Sample:
    """:func:`apply_faults` on a sample's window; the ground truth stays."""
    return replace(sample, window=apply_faults(sample.window, faults, rng))
