"""Detector and tracker models: what a perception stack makes of the true boxes.

**Detector** (per frame, per visible person; every draw from the passed
``numpy.random.Generator``):

* *Miss.* A person is missed with probability
  ``p = miss_base + miss_occlusion * (1 - visible) + miss_truncation * (1 - in_image)
  + miss_distance * max(0, range - miss_distance_start)``, clipped to [0, 1]; always if
  ``visible < min_visible``.
* *Box noise.* The centre moves by ``N(0, center_sigma)`` times the box width / height; the
  size scales by ``exp(N(0, scale_sigma))`` and the aspect ratio by
  ``exp(N(0, aspect_sigma))`` (width and height by the square root each way).
* *Score.* ``iou(noisy, true) * (score_floor + (1 - score_floor) * visible) + N(0, score_sigma)``
  clipped to [0.01, 1]: confidence tracks localisation quality and visibility.
* *False positives.* New ghosts appear at ``fp_rate`` per frame (Poisson), each a static,
  person-sized phantom on the ground within the camera's range that lives a geometric
  number of frames (mean ``fp_length``); they are projected, jittered like people and
  scored ``Uniform(0.05, fp_score_max)``.

**Tracker** (:func:`track_rows`; turns detections of true people and ghosts into track ids):

* *Delayed birth.* The first ``birth_delay`` detections of a track are not reported.
* *Fragmentation.* A track unseen for more than ``max_gap`` frames dies; when its person is
  detected again a new track id starts (``max_gap=None``: never).
* *Identity switches.* Two confirmed tracks whose boxes overlap with IoU above
  ``switch_iou`` swap ids with probability ``switch_prob`` per frame.

The parameters are the records :class:`~simcrowd.sensors.config.DetectorNoise` and
:class:`~simcrowd.sensors.config.TrackerNoise`; the presets
(:data:`~simcrowd.sensors.config.PRESETS`): ``clean`` (the true boxes of everyone not fully
occluded, scores 1, no tracker errors), ``jrdb-like`` (roughly a modern detector and
tracker on JRDB), ``harsh``; :func:`~simcrowd.sensors.config.noise_from_dict` overrides any
parameter from a plain mapping (a scenario's ``sensor:`` section).
"""

from __future__ import annotations

import numpy as np

from groupdet.distance import iou

from .config import DetectorNoise, TrackerNoise

__all__ = [
    "jitter_boxes",
    "miss_probability",
    "detection_scores",
    "track_rows",
]


# ----------------------------------------------------------------------------- detector


def jitter_boxes(boxes: np.ndarray, det: DetectorNoise, rng: np.random.Generator) -> np.ndarray:
    """Noisy copies of ``boxes`` (``float64[m, 4]`` xyxy px): centre jitter, scale and aspect noise.

    Draws ``4 * m`` normals from ``rng`` (always, so the stream does not depend on the values).
    """
    m = boxes.shape[0]
    z = rng.standard_normal((4, m))
    w = boxes[:, 2] - boxes[:, 0]
    h = boxes[:, 3] - boxes[:, 1]
    cx = (boxes[:, 0] + boxes[:, 2]) / 2 + det.center_sigma * w * z[0]
    cy = (boxes[:, 1] + boxes[:, 3]) / 2 + det.center_sigma * h * z[1]
    s = np.exp(det.scale_sigma * z[2])
    a = np.exp(0.5 * det.aspect_sigma * z[3])
    w2 = w * s * a / 2
    h2 = h * s / a / 2
    return np.stack([cx - w2, cy - h2, cx + w2, cy + h2], axis=1)


def miss_probability(
    visible: np.ndarray, in_image: np.ndarray, range_m: np.ndarray, det: DetectorNoise
) -> np.ndarray:
    """Miss probability ``float64[m]`` per person (see the module docstring)."""
    p = (
        det.miss_base
        + det.miss_occlusion * (1 - visible)
        + det.miss_truncation * (1 - in_image)
        + det.miss_distance * np.clip(range_m - det.miss_distance_start, 0, None)
    )
    p = np.clip(p, 0.0, 1.0)
    return np.where(visible < det.min_visible, 1.0, p)


def detection_scores(
    noisy: np.ndarray,
    true: np.ndarray,
    visible: np.ndarray,
    det: DetectorNoise,
    rng: np.random.Generator,
) -> np.ndarray:
    """Confidence ``float64[m]`` in [0.01, 1] from IoU with the true box and visibility."""
    q = iou(noisy, true) * (det.score_floor + (1 - det.score_floor) * visible)
    return np.clip(q + det.score_sigma * rng.standard_normal(q.shape[0]), 0.01, 1.0)


# ----------------------------------------------------------------------------- tracker


def track_rows(
    frame: np.ndarray,
    key: np.ndarray,
    boxes: np.ndarray,
    config: TrackerNoise,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Track ids for a sequence's detections of known identities, with tracker errors.

    Args:
        frame: ``int64[m]`` frame per detection, sorted (non-decreasing).
        key: ``int64[m]`` the identity behind each detection (a person or a ghost), unique
            within a frame.
        boxes: ``float64[m, 4]`` xyxy pixels (for identity switches).
        config: the tracker model.
        rng: random source for identity switches (draws one uniform per candidate pair).

    Returns:
        ``(report bool[m], track_id int64[m])``: the detections the tracker reports
        (confirmed: past ``birth_delay`` detections of their track) and their ids (>= 1),
        numbered in order of track birth (frame, then row order).

    A *segment* is a run of one identity's detections without a gap longer than
    ``max_gap`` frames; each segment is one track (fragmentation). Identity switches at
    frame ``f`` exchange the ids two segments carry from ``f`` on.
    """
    frame = np.asarray(frame, np.int64)
    key = np.asarray(key, np.int64)
    m = frame.size
    if m == 0:
        return np.zeros(0, bool), np.zeros(0, np.int64)
    o = np.lexsort((frame, key))
    fk, kk = frame[o], key[o]
    new = np.r_[True, kk[1:] != kk[:-1]]
    if config.max_gap is not None:
        new |= np.r_[True, np.diff(fk) - 1 > config.max_gap]
    seg_sorted = np.cumsum(new) - 1
    seg_start = np.flatnonzero(new)
    hits = np.arange(m) - seg_start[seg_sorted] + 1
    seg = np.empty(m, np.int64)
    seg[o] = seg_sorted
    confirmed = np.empty(m, bool)
    confirmed[o] = hits > config.birth_delay
    # Number tracks by birth: the first row of each segment in the input (frame) order.
    first_row = o[seg_start]
    rank = np.empty(seg_start.size, np.int64)
    rank[np.argsort(first_row, kind="stable")] = np.arange(seg_start.size)
    track = rank[seg] + 1
    if config.switch_prob > 0:
        from .visibility import frame_blocks

        conf_rows = np.flatnonzero(confirmed)
        pairs_i, pairs_j = [], []
        for idx in frame_blocks(frame[conf_rows]):
            if idx.shape[1] < 2:
                continue
            ok = idx >= 0
            rows = conf_rows[np.where(ok, idx, 0)]
            b = boxes[rows]
            overlap = iou(b[:, :, None, :], b[:, None, :, :])
            cand = (overlap > config.switch_iou) & ok[:, :, None] & ok[:, None, :]
            cand &= np.triu(np.ones(cand.shape[1:], bool), 1)[None]
            g, a, c = np.nonzero(cand)
            pairs_i.append(rows[g, a])
            pairs_j.append(rows[g, c])
        if pairs_i:
            ii, jj = np.concatenate(pairs_i), np.concatenate(pairs_j)
            take = rng.random(ii.size) < config.switch_prob
            seg_end = np.r_[seg_start[1:], m]
            used: set[int] = set()
            last_frame = None
            for i, j in zip(ii[take].tolist(), jj[take].tolist()):
                f = int(frame[i])
                if f != last_frame:
                    used, last_frame = set(), f
                if i in used or j in used:
                    continue
                used.update((i, j))
                ti, tj = track[i], track[j]
                for r, t_new in ((i, tj), (j, ti)):
                    s_ = seg[r]
                    a0, a1 = seg_start[s_], seg_end[s_]
                    later = o[a0 + np.searchsorted(fk[a0:a1], f) : a1]
                    track[later] = t_new
    return confirmed, track
