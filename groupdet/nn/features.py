"""From track windows to the detector's tensors.

Node input (per person, per frame): the box ``x1, y1, x2, y2`` normalized, and a presence
flag. Normalization:

- ``units="pixels"``: x divided by the image width, y by the image height (the paper's
  choice), so coordinates lie in about [0, 1]. On a panorama (``wrap``) each box is first
  moved by a multiple of the image width to the copy nearest the person's key-frame box,
  so a track that crosses the seam stays continuous. With ``config.pixel_frame="local"``
  the boxes are instead taken relative to the window's key-frame centroid and scaled to
  pseudo-meters by the median key-frame box height (a box as tall as a person,
  :data:`PERSON_HEIGHT`), then divided by ``config.meter_scale`` as metric windows are:
  in a 3760-pixel panorama two people a meter apart 7 m away are 0.02 image widths apart,
  and about 0.2 units in the local frame, whatever their distance.
- ``units="meters"``: the window's key-frame centroid (mean of the key-frame box centres
  of everyone present) is subtracted and the result divided by ``config.meter_scale``
  meters, so the network sees positions relative to the scene, independent of where the
  world origin is.

Gaps are handled with the presence channel: at a frame where a person is absent the
coordinates repeat the last observed box (the first observed one before the person's first
frame) and the presence flag is 0, so the LSTM is told, not fooled. With
``config.no_motion`` only the key frame is kept.

The edge input is the track distance D (:func:`groupdet.distance.track_distance`, OSPA(2)
over the frames either person is seen: :func:`edge_distance`); with ``no_motion`` it is the
key-frame distance ``(1 - GIoU) / 2``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from ..distance import pairwise_giou, track_distance
from ..tracks import TrackWindow, canonical_labels
from .config import DetectorConfig

__all__ = [
    "NODE_FEATURES",
    "node_channels",
    "GraphBatch",
    "window_features",
    "edge_distance",
    "group_targets",
    "collate",
    "pad_features",
]

#: Channels of the node input, in order (the paper's).
NODE_FEATURES = ("x1", "y1", "x2", "y2", "present")


def node_channels(config: DetectorConfig) -> int:
    """Channels of the node input of ``config``'s network: the paper's five
    (:data:`NODE_FEATURES`), or nine with ``pixel_frame="both"`` (the four coordinates
    again in the local frame, before the presence flag, which stays last)."""
    return len(NODE_FEATURES) + (4 if config.pixel_frame == "both" else 0)


#: Meters a box's height stands for in the ``pixel_frame="local"`` normalization (a standing
#: adult); only the scale of the local frame depends on it.
PERSON_HEIGHT = 1.7


def _filled_boxes(window: TrackWindow) -> np.ndarray:
    """``float32[n, T, 4]``: boxes with gaps filled by the last (else next) observed box."""
    present = window.present
    T = window.T
    idx = np.where(present, np.arange(T)[None, :], -1)
    last = np.maximum.accumulate(idx, axis=1)
    first = np.argmax(present, axis=1)  # every person is present at least at the key frame
    src = np.where(last < 0, first[:, None], last)
    return np.take_along_axis(window.boxes, src[..., None], axis=1)


def window_features(
    window: TrackWindow, config: DetectorConfig, distance: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Node and edge inputs of one window.

    Args:
        window: n people over T frames.
        config: the model config (normalization scale, ``no_motion``).
        distance: ``float32[n, n]`` precomputed track distance, or None to compute it.

    Returns:
        ``(x, d)``: ``x`` is ``float32[n, T', 5]`` (:data:`NODE_FEATURES`; T' = 1 with
        ``no_motion``, else T), ``d`` is ``float32[n, n]`` in [0, 1].
    """
    n = window.n
    boxes = _filled_boxes(window) if n else window.boxes.copy()
    present = window.present
    d = _distance_input(window, config, distance)
    if config.no_motion:  # the key frame only
        boxes, present = boxes[:, -1:], present[:, -1:]
    x = _box_input(window, config, boxes, present)
    return np.ascontiguousarray(x, np.float32), d


def edge_distance(window: TrackWindow, config: DetectorConfig) -> np.ndarray:
    """``float32[n, n]`` in [0, 1]: the track distance D the network of ``config`` reads
    (:func:`groupdet.distance.track_distance`, its frames weighted by
    ``config.recency_halflife``: uniform, the paper's, by default; a pixel window's over the
    frames both are seen where ``config.pixel_distance_frames`` is ``"shared"``)."""
    shared = window.units == "pixels" and config.pixel_distance_frames == "shared"
    return track_distance(window, config.recency_halflife, "shared" if shared else "union")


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
    """``float32[n, T', C]`` (:func:`node_channels`): the filled ``boxes`` normalized (see the
    module docstring; with ``pixel_frame="both"`` then again in the local frame) and the
    presence flag, last."""
    n = window.n
    boxes = boxes.astype(np.float32, copy=True)
    if window.units == "pixels":
        w, h = window.image_size
        if window.wrap and n:
            cx = (boxes[..., 0] + boxes[..., 2]) * 0.5
            shift = np.round((cx[:, -1:] - cx) / w) * w
            boxes[..., 0] += shift
            boxes[..., 2] += shift
        if config.pixel_frame == "both":
            local = _local_pixel_boxes(window, boxes, config.meter_scale)
        if config.pixel_frame == "local":
            boxes = _local_pixel_boxes(window, boxes, config.meter_scale)
        else:
            boxes /= np.array([w, h, w, h], np.float32)
    else:
        if n:
            kb = window.key_boxes
            c = np.array(
                [(kb[:, 0] + kb[:, 2]).mean() / 2, (kb[:, 1] + kb[:, 3]).mean() / 2], np.float32
            )
            boxes -= np.concatenate([c, c])
        boxes /= np.float32(config.meter_scale)
        if config.pixel_frame == "both":
            local = boxes  # a metric window is in its local frame already
    flag = present[..., None].astype(np.float32)
    if config.pixel_frame == "both":
        return np.concatenate([boxes, local, flag], axis=-1)
    return np.concatenate([boxes, flag], axis=-1)


def _local_pixel_boxes(window: TrackWindow, boxes: np.ndarray, meter_scale: float) -> np.ndarray:
    """``float32[n, T', 4]``: pixel ``boxes`` (each track already continuous across a
    panorama's seam) in the ``pixel_frame="local"`` frame: relative to the key-frame centroid
    (on a panorama the circular mean of the key-frame centres, each track moved to its copy
    nearest it), in pseudo-meters (:data:`PERSON_HEIGHT` over the median key-frame box
    height, in pixels) divided by ``meter_scale``. Moving every box by the same pixels (a
    panorama turned by any angle) or scaling the image leaves the result unchanged up to
    rounding."""
    n = window.n
    if not n:
        return boxes
    kb = window.key_boxes.astype(np.float64)
    kcx = (kb[:, 0] + kb[:, 2]) * 0.5
    kcy = (kb[:, 1] + kb[:, 3]) * 0.5
    if window.wrap:
        W = float(window.image_size[0])
        ang = kcx * (2.0 * np.pi / W)
        ref = float(np.arctan2(np.sin(ang).mean(), np.cos(ang).mean())) * W / (2.0 * np.pi)
        # each track to the copy whose key-frame centre is nearest the reference
        shift = -np.round((kcx - ref) / W) * W
        boxes = boxes + np.stack([shift, np.zeros(n), shift, np.zeros(n)], -1)[:, None].astype(
            np.float32
        )
        cx0 = ref
    else:
        cx0 = float(kcx.mean())
    cy0 = float(kcy.mean())
    height = float(np.median(np.maximum(kb[:, 3] - kb[:, 1], 1e-6)))
    scale = np.float32(PERSON_HEIGHT / (height * meter_scale))
    origin = np.array([cx0, cy0, cx0, cy0], np.float32)
    return ((boxes - origin) * scale).astype(np.float32)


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
        x: ``float32[B, N, T, 5]`` node input (:data:`NODE_FEATURES`); zeros for padding.
            Windows shorter than T are padded at the start with absent frames.
        dist: ``float32[B, N, N]`` track distance D; 1 off the real graph.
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
    x, dist, mask = pad_features(feats)
    labels = None
    if with_labels:
        labels = np.full(tuple(mask.shape), -1, np.int64)
        for b, w in enumerate(windows):
            labels[b, : w.n] = group_targets(w)
    return GraphBatch(
        x=x,
        dist=dist,
        mask=mask,
        labels=None if labels is None else torch.from_numpy(labels),
        sizes=tuple(w.n for w in windows),
    )


def pad_features(
    feats: Sequence[tuple[np.ndarray, np.ndarray]],
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """B windows' inputs ``(x float32[n, T', 5], d float32[n, n])`` (:func:`window_features`)
    padded into ``x [B, N, T, 5]``, ``dist [B, N, N]`` (1 off the real graph) and
    ``mask bool[B, N]`` as :class:`GraphBatch` describes them (N at least 1)."""
    B = len(feats)
    N = max(max((f[0].shape[0] for f in feats), default=0), 1)
    T = max((f[0].shape[1] for f in feats), default=1)
    C = feats[0][0].shape[-1] if B else len(NODE_FEATURES)
    x = np.zeros((B, N, T, C), np.float32)
    dist = np.ones((B, N, N), np.float32)
    mask = np.zeros((B, N), bool)
    for b, (xb, db) in enumerate(feats):
        n, t = xb.shape[0], xb.shape[1]
        x[b, :n, T - t :] = xb
        if t < T:  # leading absent frames repeat the first frame's input, like any gap
            x[b, :n, : T - t, :-1] = xb[:, :1, :-1]
        dist[b, :n, :n] = db
        mask[b, :n] = True
    return torch.from_numpy(x), torch.from_numpy(dist), torch.from_numpy(mask)
