"""From track windows to the detector's tensors.

Node input (per person, per frame): the box ``x1, y1, x2, y2`` normalized, and a presence
flag. Normalization:

- ``units="pixels"``: x divided by the image width, y by the image height (the paper's
  choice), so coordinates lie in about [0, 1]. On a panorama (``wrap``) each box is first
  moved by a multiple of the image width to the copy nearest the person's key-frame box,
  so a track that crosses the seam stays continuous.
- ``units="meters"``: the window's key-frame centroid (mean of the key-frame box centres
  of everyone present) is subtracted and the result divided by ``config.meter_scale``
  meters, so the network sees positions relative to the scene, independent of where the
  world origin is.

Gaps are handled with the presence channel: at a frame where a person is absent the
coordinates repeat the last observed box (the first observed one before the person's first
frame) and the presence flag is 0, so the LSTM is told, not fooled. With
``config.no_motion`` only the key frame is kept.

The edge input is the track distance D (:func:`groupdet.distance.track_distance`, averaged
over the frames either person is seen, or with ``config.distance_frames="shared"`` over
those both are: :func:`edge_distance`); with ``no_motion`` it is the key-frame distance
``(1 - GIoU) / 2``.

Two options make the input independent of where a scene lies and how it is turned
(``docs/detector.md``, "Options"):

- ``config.node_input="motion"``: instead of the boxes, each person's own motion, per frame
  (:data:`MOTION_FEATURES`): speed, distance from the person's own key-frame position and box
  width relative to the key-frame box, in body widths (the key-frame box width; 0.6 m for
  ETH/UCY footprints) and seconds, plus the presence flag. Nothing depends on the position or orientation of the scene: translating, rotating
  or mirroring a metric scene leaves it unchanged.
- ``config.pair_features=True``: D is joined by :data:`PAIR_FEATURES`, per pair and over the
  frames both are present: mean and key-frame centre distance and mean velocity difference
  (in body widths, per second) and the fraction of the window both are present. They are what the strong distance-and-velocity baselines see, and like D they are
  unchanged by translations, rotations and mirror images of a metric scene.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import torch

from ..baselines import pair_stats
from ..distance import pairwise_giou, track_distance
from ..tracks import TrackWindow, canonical_labels
from .config import DetectorConfig

__all__ = [
    "NODE_FEATURES",
    "MOTION_FEATURES",
    "PAIR_FEATURES",
    "node_channels",
    "edge_channels",
    "GraphBatch",
    "window_features",
    "edge_distance",
    "motion_features",
    "pair_features",
    "group_targets",
    "collate",
]

#: Channels of the node input, in order (``node_input="boxes"``, the paper's).
NODE_FEATURES = ("x1", "y1", "x2", "y2", "present")
#: Channels of the node input with ``node_input="motion"``.
MOTION_FEATURES = ("speed", "offset", "size", "present")
#: Edge channels after D with ``pair_features=True``.
PAIR_FEATURES = ("mean_distance", "key_distance", "velocity_difference", "together")

# Scales of the pair channels, in body widths (distances) and body widths per second
# (velocity): a channel is ``1 - exp(-value / scale)`` in [0, 1).
_PAIR_DISTANCE_SCALE = 4.0
_PAIR_VELOCITY_SCALE = 2.0
# Node offsets (body widths) are divided by this to stay of order one over a 6 s window.
_OFFSET_SCALE = 10.0


def node_channels(config: DetectorConfig) -> int:
    """Number of node input channels of ``config``."""
    return len(MOTION_FEATURES if config.node_input == "motion" else NODE_FEATURES)


def edge_channels(config: DetectorConfig) -> int:
    """Number of edge input channels of ``config``: D, then :data:`PAIR_FEATURES` if on."""
    return 1 + (len(PAIR_FEATURES) if config.pair_features else 0)


def _filled_boxes(window: TrackWindow) -> np.ndarray:
    """``float32[n, T, 4]``: boxes with gaps filled by the last (else next) observed box."""
    present = window.present
    T = window.T
    idx = np.where(present, np.arange(T)[None, :], -1)
    last = np.maximum.accumulate(idx, axis=1)
    first = np.argmax(present, axis=1)  # every person is present at least at the key frame
    src = np.where(last < 0, first[:, None], last)
    return np.take_along_axis(window.boxes, src[..., None], axis=1)


def motion_features(window: TrackWindow, boxes: np.ndarray) -> np.ndarray:
    """``float32[n, T, 4]`` (:data:`MOTION_FEATURES`) of a window whose gaps are filled
    (``boxes`` ``float32[n, T, 4]``, absent frames repeating an observed box).

    Per person and frame: ``speed`` (body widths per second, from the previous frame; the
    first frame repeats the second's), ``offset`` (distance from the key-frame centre in body
    widths, divided by 10), ``size`` (box width over the key-frame box width) and ``present``
    (0 or 1). A body width is the person's key-frame box width (0.6 m for ETH/UCY footprints),
    the unit of the baselines' distances too (:func:`groupdet.baselines.pair_stats`).
    """
    n, T = window.n, window.T
    if n == 0:
        return np.zeros((0, T, len(MOTION_FEATURES)), np.float32)
    b = boxes.astype(np.float64)
    c = np.stack(
        [(b[..., 0] + b[..., 2]) * 0.5, (b[..., 1] + b[..., 3]) * 0.5], axis=-1
    )  # [n, T, 2]
    if window.wrap:  # unroll the panorama to the copy nearest each key-frame box
        w = float(window.image_size[0])
        c[..., 0] += np.round((c[:, -1:, 0] - c[..., 0]) / w) * w
    width = np.clip(b[..., 2] - b[..., 0], 1e-6, None)
    unit = width[:, -1:]
    t = np.asarray(window.frames, np.float64) / (window.fps if window.fps else 1.0)
    speed = np.zeros((n, T))
    if T > 1:
        step = np.hypot(*np.moveaxis(np.diff(c, axis=1), -1, 0)) / unit
        speed[:, 1:] = step / np.diff(t)[None, :]
        speed[:, 0] = speed[:, 1]
    offset = np.hypot(*np.moveaxis(c - c[:, -1:], -1, 0)) / unit / _OFFSET_SCALE
    out = np.stack([speed, offset, width / unit, window.present.astype(np.float64)], axis=-1)
    return out.astype(np.float32)


def pair_features(window: TrackWindow) -> np.ndarray:
    """``float32[n, n, 4]`` (:data:`PAIR_FEATURES`), from the baselines' pair statistics
    (:func:`groupdet.baselines.pair_stats`: body widths, seconds, the panorama seam handled).

    Channels, each in [0, 1]: the mean centre distance over the frames both are present and
    the key-frame centre distance, mapped by ``1 - exp(-d / 4)``; the mean velocity difference
    over the frames both velocities are known, mapped by ``1 - exp(-v / 2)`` (0 where there is
    none); the fraction of the window's frames both are present. The diagonal is 0.
    """
    n, T = window.n, window.T
    if n == 0:
        return np.zeros((0, 0, len(PAIR_FEATURES)), np.float32)
    st = pair_stats(window)
    kb = window.key_boxes.astype(np.float64)
    kc = np.stack([(kb[:, 0] + kb[:, 2]) * 0.5, (kb[:, 1] + kb[:, 3]) * 0.5], axis=-1)
    dx = kc[:, None, 0] - kc[None, :, 0]
    if window.wrap:
        w = float(window.image_size[0])
        dx = dx - np.round(dx / w) * w
    kw = kb[:, 2] - kb[:, 0]
    key_d = np.hypot(dx, kc[:, None, 1] - kc[None, :, 1]) / ((kw[:, None] + kw[None, :]) / 2)
    dv = np.nan_to_num(st.velocity_difference, nan=0.0)
    out = np.stack(
        [
            1.0 - np.exp(-st.distance / _PAIR_DISTANCE_SCALE),
            1.0 - np.exp(-key_d / _PAIR_DISTANCE_SCALE),
            1.0 - np.exp(-dv / _PAIR_VELOCITY_SCALE),
            st.co_frames / T,
        ],
        axis=-1,
    )
    idx = np.arange(n)
    out[idx, idx] = 0.0
    return out.astype(np.float32)


def window_features(
    window: TrackWindow, config: DetectorConfig, distance: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Node and edge inputs of one window.

    Args:
        window: n people over T frames.
        config: the model config (normalization scale, ``no_motion``).
        distance: ``float32[n, n]`` precomputed track distance, or None to compute it.

    Returns:
        ``(x, d)``: ``x`` is ``float32[n, T', C]`` (:data:`NODE_FEATURES`, C = 5, or with
        ``node_input="motion"`` :data:`MOTION_FEATURES`, C = 4; T' = 1 with ``no_motion``,
        else T), ``d`` is ``float32[n, n]`` in [0, 1], or with ``pair_features``
        ``float32[n, n, 5]``: D then :data:`PAIR_FEATURES`.
    """
    n = window.n
    boxes = _filled_boxes(window) if n else window.boxes.copy()
    present = window.present
    d = _distance_input(window, config, distance)
    view = window
    if config.no_motion:  # the key frame only
        boxes, present = boxes[:, -1:], present[:, -1:]
        view = replace(
            window,
            boxes=window.boxes[:, -1:],
            present=present,
            scores=window.scores[:, -1:],
            frames=window.frames[-1:],
        )
    if config.node_input == "motion":
        x = motion_features(view, boxes)
    else:
        x = _box_input(window, config, boxes, present)
    if config.pair_features:
        d = np.ascontiguousarray(
            np.concatenate([d[..., None], pair_features(view)], axis=-1), np.float32
        )
    return np.ascontiguousarray(x, np.float32), d


def edge_distance(window: TrackWindow, config: DetectorConfig) -> np.ndarray:
    """``float32[n, n]`` in [0, 1]: the track distance D the network of ``config`` reads
    (:func:`groupdet.distance.track_distance` over ``config.distance_frames``)."""
    return track_distance(window, config.distance_frames)


def _distance_input(
    window: TrackWindow, config: DetectorConfig, distance: np.ndarray | None
) -> np.ndarray:
    """``float32[n, n]``: the track distance D, or with ``no_motion`` the key-frame distance
    ``(1 - GIoU) / 2``."""
    if not config.no_motion:
        return (
            edge_distance(window, config) if distance is None else np.asarray(distance, np.float32)
        )
    if not window.n:
        return np.zeros((0, 0), np.float32)
    wrap_width = window.image_size[0] if window.wrap else None
    g = pairwise_giou(window.boxes[:, -1:], wrap_width)[0]
    d = np.clip((1.0 - g) * 0.5, 0.0, 1.0).astype(np.float32)
    np.fill_diagonal(d, 0.0)
    return d


def _box_input(
    window: TrackWindow, config: DetectorConfig, boxes: np.ndarray, present: np.ndarray
) -> np.ndarray:
    """``float32[n, T', 5]`` (:data:`NODE_FEATURES`): the filled ``boxes`` normalized (see the
    module docstring) and the presence flag."""
    n = window.n
    boxes = boxes.astype(np.float32, copy=True)
    if window.units == "pixels":
        w, h = window.image_size
        if window.wrap and n:
            cx = (boxes[..., 0] + boxes[..., 2]) * 0.5
            shift = np.round((cx[:, -1:] - cx) / w) * w
            boxes[..., 0] += shift
            boxes[..., 2] += shift
        boxes /= np.array([w, h, w, h], np.float32)
    else:
        if n:
            kb = window.key_boxes
            c = np.array(
                [(kb[:, 0] + kb[:, 2]).mean() / 2, (kb[:, 1] + kb[:, 3]).mean() / 2], np.float32
            )
            boxes -= np.concatenate([c, c])
        boxes /= np.float32(config.meter_scale)
    return np.concatenate([boxes, present[..., None].astype(np.float32)], axis=-1)


def group_targets(window: TrackWindow) -> np.ndarray:
    """``int64[n]`` ground-truth labels 0..G-1 in order of first appearance; unknown labels
    (-1) become singletons."""
    groups = np.asarray(window.groups).copy()
    unknown = groups < 0
    groups[unknown] = groups.max(initial=-1) + 1 + np.arange(int(unknown.sum()))
    return canonical_labels(groups) if len(groups) else groups.astype(np.int64)


@dataclass(frozen=True, eq=False)
class GraphBatch:
    """B windows padded to N people and T frames.

    Attributes:
        x: ``float32[B, N, T, C]`` node input (:data:`NODE_FEATURES`, or
            :data:`MOTION_FEATURES` with ``node_input="motion"``); zeros for padding.
            Windows shorter than T are padded at the start with absent frames.
        dist: ``float32[B, N, N]`` track distance D (``float32[B, N, N, 5]``, D then
            :data:`PAIR_FEATURES`, with ``pair_features``); 1 off the real graph.
        mask: ``bool[B, N]``, True for real people.
        labels: ``int64[B, N]`` ground-truth group labels 0..G-1, -1 for padding; None when
            not built for training.
        sizes: number of people of each window.
    """

    x: torch.Tensor
    dist: torch.Tensor
    mask: torch.Tensor
    labels: torch.Tensor | None
    sizes: tuple[int, ...]


def collate(
    windows: Sequence[TrackWindow],
    config: DetectorConfig,
    with_labels: bool = False,
    distances: Sequence[np.ndarray | None] | None = None,
) -> GraphBatch:
    """Pad ``windows`` into one :class:`GraphBatch`.

    Args:
        windows: B track windows (any n >= 0, any T).
        config: the model config.
        with_labels: also build ``labels`` from ``window.groups`` (see :func:`group_targets`).
        distances: optional precomputed track distances, one per window (None entries are
            computed).
    """
    feats = [
        window_features(w, config, None if distances is None else distances[b])
        for b, w in enumerate(windows)
    ]
    B = len(windows)
    N = max((w.n for w in windows), default=0)
    N = max(N, 1)
    T = max((f[0].shape[1] for f in feats), default=1)
    x = np.zeros((B, N, T, node_channels(config)), np.float32)
    C = edge_channels(config)
    dist = np.ones((B, N, N) if C == 1 else (B, N, N, C), np.float32)
    mask = np.zeros((B, N), bool)
    labels = np.full((B, N), -1, np.int64) if with_labels else None
    for b, (w, (xb, db)) in enumerate(zip(windows, feats)):
        n, t = xb.shape[0], xb.shape[1]
        x[b, :n, T - t :] = xb
        if t < T:  # leading absent frames repeat the first frame's input, like any gap
            x[b, :n, : T - t, :-1] = xb[:, :1, :-1]
        dist[b, :n, :n] = db
        mask[b, :n] = True
        if labels is not None:
            labels[b, :n] = group_targets(w)
    return GraphBatch(
        x=torch.from_numpy(x),
        dist=torch.from_numpy(dist),
        mask=torch.from_numpy(mask),
        labels=None if labels is None else torch.from_numpy(labels),
        sizes=tuple(w.n for w in windows),
    )
