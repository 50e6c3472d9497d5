"""Detector windows of a JRDB-Act sequence: the boxes they are built from (:class:`BoxRows`),
the ground-truth filter and the window builder (:func:`window_samples`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ...tracks import BOX_SOURCES, KeyFrameBoxes, Sample, TrackWindow, canonical_labels
from .files import FPS, IMAGE_SIZE, KEY_EVERY, STRIDE, WINDOW_FRAMES
from .labels import JRDBDetection, JRDBPerson, _column


@dataclass(frozen=True, eq=False)
class BoxRows:
    """The boxes of one sequence the windows are built from: m rows, one per (frame, id),
    in any order (labelled people or tracked detections).

    Attributes:
        frame: ``int64[m]`` frame index.
        ids: ``int64[m]`` person or track id, unique per frame.
        boxes: ``float64[m, 4]`` xyxy pixels; rows with ``x2 <= x1`` or ``y2 <= y1`` are
            treated as absent.
        scores: ``float32[m]`` box confidence in [0, 1]; None: 1 (labelled boxes).
        groups: ``int64[m]`` group id: for people their ``cluster_ID``, for detections the
            group of the person behind the box (used with ``label_detections``); -1
            unknown; None: all -1.
        no_eval: ``bool[m]`` excluded from the ground truth; None: all false.
        cluster_stat: ``int64[m]`` group difficulty tag; None: all 0.
    """

    frame: np.ndarray
    ids: np.ndarray
    boxes: np.ndarray
    scores: np.ndarray | None = None
    groups: np.ndarray | None = None
    no_eval: np.ndarray | None = None
    cluster_stat: np.ndarray | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        frame = _column("BoxRows", "frame", self.frame, np.int64, None)
        m = frame.shape[0]
        set_(self, "frame", frame)
        set_(self, "ids", _column("BoxRows", "ids", self.ids, np.int64, m))
        set_(self, "boxes", _column("BoxRows", "boxes", self.boxes, np.float64, m, (4,)))
        for name, dtype, default in (
            ("scores", np.float32, 1),
            ("groups", np.int64, -1),
            ("no_eval", bool, False),
            ("cluster_stat", np.int64, 0),
        ):
            value = getattr(self, name)
            set_(
                self,
                name,
                np.full(m, default, dtype)
                if value is None
                else _column("BoxRows", name, value, dtype, m),
            )

    def __len__(self) -> int:
        return int(self.frame.shape[0])

    def take(self, index: np.ndarray) -> BoxRows:
        """The rows at ``index`` (ints or a boolean mask), in that order."""
        return BoxRows(
            self.frame[index], self.ids[index], self.boxes[index], self.scores[index],
            self.groups[index], self.no_eval[index], self.cluster_stat[index],
        )  # fmt: skip


def inside_image(boxes: np.ndarray, image_size: tuple[float, float] = IMAGE_SIZE) -> np.ndarray:
    """``bool[m]``: xyxy pixel boxes ``float[m, 4]`` fully inside the ``(W, H)`` image with
    positive width and height (``x1 >= 0, y1 >= 0, x2 <= W, y2 <= H``)."""
    W, H = image_size
    b = np.asarray(boxes, np.float64).reshape(-1, 4)
    return (
        (b[:, 2] > b[:, 0])
        & (b[:, 3] > b[:, 1])
        & (b[:, 0] >= 0)
        & (b[:, 1] >= 0)
        & (b[:, 2] <= W)
        & (b[:, 3] <= H)
    )


def gt_mask(
    labels: BoxRows,
    image_size: tuple[float, float] = IMAGE_SIZE,
    max_cluster_stat: int | None = None,
) -> np.ndarray:
    """``bool[m]``: the labelled boxes that are ground truth: ``no_eval`` false, fully inside
    the image (:func:`inside_image`) and, unless ``max_cluster_stat`` is None,
    ``cluster_stat <= max_cluster_stat``."""
    keep = ~labels.no_eval & inside_image(labels.boxes, image_size)
    if max_cluster_stat is not None:
        keep &= labels.cluster_stat <= max_cluster_stat
    return keep


def _valid_sorted(rows: BoxRows, what: str) -> BoxRows:
    """The rows with a positive-size box, sorted by (frame, id); duplicates are an error."""
    b = rows.boxes
    valid = (b[:, 2] > b[:, 0]) & (b[:, 3] > b[:, 1])
    if not valid.all():
        rows = rows.take(np.flatnonzero(valid))
    df, di = np.diff(rows.frame), np.diff(rows.ids)
    if np.all((df > 0) | ((df == 0) & (di > 0))):
        return rows  # already in order, no duplicates (a file's usual order)
    rows = rows.take(np.lexsort((rows.ids, rows.frame)))
    dup = (np.diff(rows.frame) == 0) & (np.diff(rows.ids) == 0)
    if dup.any():
        i = int(np.argmax(dup))
        raise ValueError(
            f"{what}: id {int(rows.ids[i])} has two boxes in frame {int(rows.frame[i])}"
        )
    return rows


def _windows(rows: BoxRows, keys: np.ndarray, offsets: np.ndarray):
    """Per key frame k, the tracks of the ids present at k over the frames ``k + offsets``.

    ``rows`` sorted by (frame, id). Yields ``(frames int64[T], ids int64[n] sorted,
    boxes float32[n, T, 4], present bool[n, T], scores float32[n, T], key_rows int64[n])``,
    ``key_rows`` the rows of the ids at k."""
    T = offsets.size
    starts = np.searchsorted(rows.frame, keys + offsets[0], side="left")
    ends = np.searchsorted(rows.frame, keys, side="right")
    step = int(offsets[1] - offsets[0]) if T > 1 else 1
    for k, a, b in zip(keys.tolist(), starts.tolist(), ends.tolist()):
        fr, ident = rows.frame[a:b], rows.ids[a:b]
        at_key = np.flatnonzero(fr == k)
        ids = ident[at_key]  # sorted: rows are sorted by (frame, id)
        wf = k + offsets
        # Window frames are wf[0], wf[0] + step, ...: membership by arithmetic, ids by search.
        t_all, off = np.divmod(fr - wf[0], step)
        pos = np.minimum(np.searchsorted(ids, ident), max(ids.size - 1, 0))
        keep = (off == 0) & (ids[pos] == ident) if ids.size else np.zeros(fr.size, bool)
        sel = np.flatnonzero(keep)
        t = t_all[sel]
        i = pos[sel]
        B = np.full((ids.size, T, 4), np.nan, np.float32)
        P = np.zeros((ids.size, T), bool)
        S = np.full((ids.size, T), np.nan, np.float32)
        B[i, t] = rows.boxes[a:b][sel]
        P[i, t] = True
        S[i, t] = rows.scores[a:b][sel]
        yield wf, ids, B, P, S, a + at_key


def _check_window_params(**values) -> None:
    for name, v in values.items():
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name}: expected a positive int, got {v!r}")


def window_samples(
    sequence: str,
    labels: BoxRows,
    detections: BoxRows | None = None,
    *,
    last_frame: int,
    box_source: str = "gt",
    label_detections: bool = False,
    image_size: tuple[float, float] = IMAGE_SIZE,
    wrap: bool = True,
    fps: float | None = FPS,
    source: str = "jrdb",
    max_cluster_stat: int | None = None,
    window_frames: int = WINDOW_FRAMES,
    stride: int = STRIDE,
    key_every: int = KEY_EVERY,
    intrinsics: tuple[float, float, float, float] | None = None,
) -> list[Sample]:
    """The samples of one sequence, one per key frame (see the module doc), from its boxes
    in memory; :func:`load_jrdb` calls it after reading the files. ``intrinsics``: the
    windows' ``TrackWindow.intrinsics`` (a level pinhole camera's ``(fx, fy, cx, cy)``
    pixels; None where unknown, as for every file read).

    Args:
        sequence: the sequence name.
        labels: the labelled people (``groups`` their ``cluster_ID``, ``no_eval``,
            ``cluster_stat``).
        detections: the tracked detections; needed for ``box_source="detections"``.
        last_frame: the last frame of the sequence; key frames are ``key_every,
            2 key_every, ...`` up to it, empty ones included.
        box_source: ``"gt"`` (the ground-truth people and their labelled boxes) or
            ``"detections"`` (the tracks present at the key frame, groups -1).
        label_detections: with ``box_source="detections"``, label each track with its
            ``detections.groups`` at the key frame (-1s become singletons), renumbered 0, 1, ...
        image_size, wrap, fps, source: of the windows (pixels; the GT filter uses
            ``image_size``).
        max_cluster_stat: the GT filter's ``cluster_stat`` bound (:func:`gt_mask`).
        window_frames, stride, key_every: window frames ``k - stride (window_frames - 1),
            ..., k`` and key-frame spacing.

    Returns:
        Samples in key-frame order; ``gt`` the key frame's ground truth sorted by person id
        (xyxy pixels, groups numbered 0, 1, ... in that order, scores 1, ``cluster_ids`` the
        labels' ``groups`` (``cluster_ID``) unchanged). With
        ``box_source="gt"`` the window's people are exactly those.
    """
    if box_source not in BOX_SOURCES:
        raise ValueError(f"box_source: expected one of {BOX_SOURCES}, got {box_source!r}")
    _check_window_params(window_frames=window_frames, stride=stride, key_every=key_every)
    if max_cluster_stat is not None and (
        isinstance(max_cluster_stat, bool) or not isinstance(max_cluster_stat, int)
    ):
        raise ValueError(f"max_cluster_stat: expected an int or None, got {max_cluster_stat!r}")
    if box_source == "detections" and detections is None:
        raise ValueError("detections: needed for box_source='detections'")
    labels = _valid_sorted(labels, f"{sequence}: labels")
    is_gt = gt_mask(labels, image_size, max_cluster_stat)
    keys = np.arange(key_every, int(last_frame) + 1, key_every, dtype=np.int64)
    offsets = stride * (np.arange(window_frames, dtype=np.int64) - (window_frames - 1))
    common = dict(
        image_size=image_size,
        wrap=wrap,
        units="pixels",
        fps=fps,
        source=source,
        sequence=sequence,
        intrinsics=intrinsics,
    )
    det_windows = None
    if box_source == "detections":
        detections = _valid_sorted(detections, f"{sequence}: detections")
        det_windows = _windows(detections, keys, offsets)
    out: list[Sample] = []
    for wf, ids, B, P, S, rows in _windows(labels, keys, offsets):
        sel = is_gt[rows]
        gids = ids[sel]
        groups = canonical_labels(labels.groups[rows][sel]) if sel.any() else np.zeros(0, np.int64)
        gt = KeyFrameBoxes(
            sequence=sequence,
            key_frame=int(wf[-1]),
            boxes=labels.boxes[rows][sel].astype(np.float32),
            groups=groups,
            scores=np.ones(gids.size, np.float32),
            person_ids=gids,
            # The labels' own group ids (cluster_ID) as they are: the official toolkit's
            # files and AP use them (groupdet.datasets.jrdb.toolkit).
            cluster_ids=labels.groups[rows][sel],
        )
        if det_windows is None:
            window = TrackWindow(
                boxes=B[sel],
                present=P[sel],
                person_ids=gids,
                frames=wf,
                groups=groups,
                scores=S[sel],
                **common,
            )
        else:
            wf, ids, B, P, S, drows = next(det_windows)
            track_groups = None
            if label_detections:
                track_groups = detections.groups[drows]
                lone = track_groups < 0
                track_groups[lone] = track_groups.max(initial=0) + 1 + np.arange(int(lone.sum()))
                track_groups = canonical_labels(track_groups) if track_groups.size else track_groups
            window = TrackWindow(
                boxes=B,
                present=P,
                person_ids=ids,
                frames=wf,
                groups=track_groups,
                scores=S,
                **common,
            )
        out.append(Sample(window=window, gt=gt))
    return out


def _xyxy(xywh: np.ndarray) -> np.ndarray:
    """``float64[m, 4]`` xyxy of ``(x, y, w, h)`` boxes ``float[m, 4]``."""
    b = np.asarray(xywh, np.float64).reshape(-1, 4)
    return np.concatenate([b[:, :2], b[:, :2] + b[:, 2:]], axis=1)


def _label_rows(frames: Mapping[int, Sequence[JRDBPerson]]) -> BoxRows:
    people = [(f, p) for f in sorted(frames) for p in frames[f]]
    return BoxRows(
        frame=np.array([f for f, _ in people], np.int64),
        ids=np.array([p.label_id for _, p in people], np.int64),
        boxes=_xyxy([p.box_xywh for _, p in people]),
        groups=np.array([p.cluster_id for _, p in people], np.int64),
        no_eval=np.array([p.no_eval for _, p in people], bool),
        cluster_stat=np.array([p.cluster_stat for _, p in people], np.int64),
    )


def _detection_rows(frames: Mapping[int, Sequence[JRDBDetection]]) -> BoxRows:
    dets = [(f, d) for f in sorted(frames) for d in frames[f]]
    return BoxRows(
        frame=np.array([f for f, _ in dets], np.int64),
        ids=np.array([d.label_id for _, d in dets], np.int64),
        boxes=_xyxy([d.box_xywh for _, d in dets]),
        scores=np.array([d.score for _, d in dets], np.float32),
    )
