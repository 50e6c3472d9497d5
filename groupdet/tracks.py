"""Track windows: the one input type shared by every loader, the simulator and the detector.

A :class:`TrackWindow` holds what a group detector sees at one key frame: the people
present at that key frame and, for each, a track of axis-aligned boxes over a short window
of frames ending at the key frame. Tracks may have gaps; a missing box is marked absent in
``present`` (its coordinates are meaningless and set to NaN), never silently zero.

Boxes are ``x1, y1, x2, y2`` in the window's ``units``: ``"pixels"`` for camera images
(JRDB-Act's stitched panorama, an overhead camera) or ``"meters"`` for ground-plane
footprints (ETH/UCY world coordinates, the simulator's ground truth).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from .errors import GroupdetError

__all__ = [
    "TrackWindow",
    "WindowError",
    "UNITS",
    "labels_to_groups",
    "canonical_labels",
    "KeyFrameBoxes",
    "key_frame_boxes",
    "Sample",
    "BOX_SOURCES",
    "fill_gaps",
    "frame_seconds",
]

UNITS = ("pixels", "meters")

#: Where a window's boxes come from: the annotated people (``"gt"``) or a detector and
#: tracker (``"detections"``; groups unknown, scored after matching to the annotation).
BOX_SOURCES = ("gt", "detections")


class WindowError(GroupdetError, ValueError):
    """A track window (or key-frame record) failed validation; the message names the
    person and the frame."""


def _as_array(value, dtype, name: str) -> np.ndarray:
    try:
        return np.ascontiguousarray(np.asarray(value, dtype=dtype))
    except (TypeError, ValueError) as exc:
        raise WindowError(
            f"{name}: cannot convert to {np.dtype(dtype).name} array: {exc}"
        ) from None


@dataclass(frozen=True, eq=False)
class TrackWindow:
    """One key frame's input: n people, each with a box track over T frames.

    Attributes:
        boxes: ``float32[n, T, 4]``, ``x1, y1, x2, y2`` in ``units``; NaN where absent.
        present: ``bool[n, T]``, whether person i has a box at frame t. Every person is
            present at the key frame (the last column).
        person_ids: ``int64[n]``, track ids, unique within the window.
        frames: ``int64[T]``, strictly increasing frame indices of the source sequence;
            ``frames[-1]`` is the key frame.
        groups: ``int64[n]``, ground-truth group label per person, ``-1`` if unknown.
            Labels are arbitrary non-negative ints; equal labels mean the same group.
        scores: ``float32[n, T]``, box confidence in [0, 1] (1 for ground-truth boxes),
            NaN where absent.
        image_size: ``(width, height)`` in pixels for ``units="pixels"``; ``None`` for
            meters.
        wrap: whether x wraps around at ``image_size[0]`` (a 360-degree panorama).
        units: ``"pixels"`` or ``"meters"``.
        fps: frame rate of ``frames`` in frames per second (to turn frame steps into
            seconds), or ``None`` if unknown.
        source: provenance, e.g. ``"jrdb"``, ``"biwi"``, ``"simcrowd"``.
        sequence: sequence or scene name.
        key_frame: the key frame index; equals ``frames[-1]``.
        intrinsics: ``(fx, fy, cx, cy)`` pixels, the focal lengths and principal point of
            the level pinhole camera whose image the boxes are in (a pixel window that does
            not wrap), so that the window can be read on the ground plane
            (:func:`groupdet.lift.lift_panorama` with ``pinhole=True``); None where unknown
            (windows made in memory, as ``simcrowd``'s sensor makes them, carry it, and
            windows files keep it; the JRDB and ETH/UCY layouts have no place for it).

    Construction validates everything; an error names the person id and the frame.
    """

    boxes: np.ndarray
    present: np.ndarray
    person_ids: np.ndarray
    frames: np.ndarray
    groups: np.ndarray | None = None
    scores: np.ndarray | None = None
    image_size: tuple[float, float] | None = None
    wrap: bool = False
    units: str = "pixels"
    fps: float | None = None
    source: str = ""
    sequence: str = ""
    key_frame: int | None = field(default=None)
    intrinsics: tuple[float, float, float, float] | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        boxes = _as_array(self.boxes, np.float32, "boxes")
        present = _as_array(self.present, bool, "present")
        ids = _as_array(self.person_ids, np.int64, "person_ids")
        frames = _as_array(self.frames, np.int64, "frames")
        if frames.ndim != 1:
            raise WindowError(f"frames: expected shape [T], got {frames.shape}")
        T = frames.shape[0]
        if ids.ndim != 1:
            raise WindowError(f"person_ids: expected shape [n], got {ids.shape}")
        n = ids.shape[0]
        if n == 0 and boxes.size == 0:
            boxes = boxes.reshape(0, T, 4)
            present = present.reshape(0, T)
        if boxes.shape != (n, T, 4):
            raise WindowError(f"boxes: expected shape [n={n}, T={T}, 4], got {boxes.shape}")
        if present.shape != (n, T):
            raise WindowError(f"present: expected shape [n={n}, T={T}], got {present.shape}")
        if T == 0:
            raise WindowError("frames: a window needs at least one frame (the key frame)")
        if T > 1 and np.any(np.diff(frames) <= 0):
            raise WindowError(f"frames: must be strictly increasing, got {frames.tolist()}")
        if len(np.unique(ids)) != n:
            uniq, counts = np.unique(ids, return_counts=True)
            raise WindowError(f"person_ids: duplicate ids {uniq[counts > 1].tolist()}")
        if self.units not in UNITS:
            raise WindowError(f"units: expected one of {UNITS}, got {self.units!r}")

        groups = (
            np.full(n, -1, np.int64)
            if self.groups is None
            else _as_array(self.groups, np.int64, "groups")
        )
        if groups.shape != (n,):
            raise WindowError(f"groups: expected shape [n={n}], got {groups.shape}")
        if np.any(groups < -1):
            bad = int(np.argmax(groups < -1))
            raise WindowError(
                f"groups: person {ids[bad]}: label {groups[bad]} < -1 (use -1 for unknown)"
            )

        if self.scores is None:
            scores = np.where(present, np.float32(1.0), np.float32(np.nan)).astype(np.float32)
        else:
            scores = _as_array(self.scores, np.float32, "scores")
            if scores.shape != (n, T):
                raise WindowError(f"scores: expected shape [n={n}, T={T}], got {scores.shape}")
            scores = np.where(present, scores, np.float32(np.nan)).astype(np.float32)

        # Per-box checks, only where present; report the first offender.
        if n:
            if not present[:, -1].all():
                i = int(np.argmin(present[:, -1]))
                raise WindowError(
                    f"person {ids[i]}: absent at the key frame {frames[-1]}; "
                    "a window's people are those present at its key frame"
                )
            finite = np.isfinite(boxes).all(axis=2)
            positive = (boxes[..., 2] > boxes[..., 0]) & (boxes[..., 3] > boxes[..., 1])
            sc_ok = np.isfinite(scores) & (scores >= 0) & (scores <= 1)
            for mask, what in (
                (finite, "non-finite box coordinates"),
                (positive, "box with non-positive width or height"),
                (sc_ok, "score outside [0, 1]"),
            ):
                bad = present & ~mask
                if bad.any():
                    i, t = np.argwhere(bad)[0]
                    raise WindowError(
                        f"person {ids[i]}, frame {frames[t]}: {what}: box {boxes[i, t].tolist()}, "
                        f"score {float(scores[i, t])}"
                    )
        boxes = np.where(present[..., None], boxes, np.float32(np.nan)).astype(np.float32)

        if self.image_size is not None:
            w, h = (float(v) for v in self.image_size)
            if not (w > 0 and h > 0):
                raise WindowError(
                    f"image_size: expected positive (width, height), got {self.image_size}"
                )
            set_(self, "image_size", (w, h))
        elif self.units == "pixels":
            raise WindowError("image_size: required for units='pixels'")
        if self.wrap and self.image_size is None:
            raise WindowError("wrap: a wrapping (panoramic) window needs image_size")
        if self.intrinsics is not None:
            try:
                k = tuple(float(v) for v in self.intrinsics)
            except (TypeError, ValueError):
                k = ()
            if len(k) != 4 or not all(math.isfinite(v) for v in k) or not (k[0] > 0 and k[1] > 0):
                raise WindowError(
                    "intrinsics: expected (fx, fy, cx, cy) pixels, finite, fx and fy > 0, "
                    f"got {self.intrinsics!r}"
                )
            if self.units != "pixels" or self.wrap:
                raise WindowError(
                    "intrinsics: a pinhole camera's, for a pixel window that does not wrap"
                )
            set_(self, "intrinsics", k)
        if self.fps is not None and not self.fps > 0:
            raise WindowError(f"fps: expected a positive frame rate, got {self.fps}")
        if self.key_frame is not None and int(self.key_frame) != int(frames[-1]):
            raise WindowError(
                f"key_frame: {self.key_frame} differs from the last frame {frames[-1]}"
            )

        for arr in (boxes, present, ids, frames, groups, scores):
            arr.flags.writeable = False
        set_(self, "boxes", boxes)
        set_(self, "present", present)
        set_(self, "person_ids", ids)
        set_(self, "frames", frames)
        set_(self, "groups", groups)
        set_(self, "scores", scores)
        set_(self, "wrap", bool(self.wrap))
        set_(self, "key_frame", int(frames[-1]))

    # ------------------------------------------------------------------ views
    @property
    def n(self) -> int:
        """Number of people (graph nodes)."""
        return int(self.person_ids.shape[0])

    @property
    def T(self) -> int:
        """Number of frames in the window."""
        return int(self.frames.shape[0])

    @property
    def key_boxes(self) -> np.ndarray:
        """``float32[n, 4]``: each person's box at the key frame (xyxy, ``units``)."""
        return self.boxes[:, -1]

    @property
    def key_scores(self) -> np.ndarray:
        """``float32[n]``: each person's box confidence at the key frame."""
        return self.scores[:, -1]

    @property
    def centers(self) -> np.ndarray:
        """``float32[n, T, 2]``: box centres (NaN where absent)."""
        b = self.boxes
        return np.stack([(b[..., 0] + b[..., 2]) / 2, (b[..., 1] + b[..., 3]) / 2], axis=-1)

    @property
    def labelled(self) -> bool:
        """True if every person has a ground-truth group label."""
        return bool(np.all(self.groups >= 0))

    def group_lists(self) -> list[list[int]]:
        """Ground-truth groups as lists of person ids (unknown labels become singletons)."""
        return labels_to_groups(self.groups, self.person_ids)

    def with_groups(self, groups: np.ndarray) -> TrackWindow:
        """A copy with other group labels (``int[n]``)."""
        return replace(self, groups=np.asarray(groups))

    def subset(self, index: Sequence[int] | np.ndarray) -> TrackWindow:
        """A window restricted to the people at ``index`` (ints or a boolean mask)."""
        index = np.asarray(index)
        if index.size == 0 and index.dtype != bool:
            index = index.astype(np.int64)  # np.asarray([]) is float64
        return replace(
            self,
            boxes=self.boxes[index],
            present=self.present[index],
            person_ids=self.person_ids[index],
            groups=self.groups[index],
            scores=self.scores[index],
        )

    def __repr__(self) -> str:
        where = "/".join(s for s in (self.source, self.sequence) if s)
        return (
            f"TrackWindow({where or '?'} key_frame={self.key_frame}, n={self.n}, T={self.T}, "
            f"units={self.units}, wrap={self.wrap})"
        )


def labels_to_groups(labels: np.ndarray, ids: np.ndarray | None = None) -> list[list[int]]:
    """Turn per-person labels ``int[n]`` into groups (lists of ids, or of indices if ``ids`` is None).

    Label ``-1`` means unknown: such a person forms a group alone. Groups are ordered by
    their first member, members in input order, so the output is deterministic.
    """
    labels = np.asarray(labels)
    ids = np.arange(len(labels)) if ids is None else np.asarray(ids)
    out: dict[object, list[int]] = {}
    for k, (lab, pid) in enumerate(zip(labels.tolist(), ids.tolist())):
        key = ("alone", k) if lab < 0 else lab
        out.setdefault(key, []).append(pid)
    return list(out.values())


def canonical_labels(labels: np.ndarray) -> np.ndarray:
    """Relabel ``int[n]`` so groups are numbered 0, 1, ... in order of first appearance."""
    labels = np.asarray(labels)
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    order = np.argsort(np.argsort(first))
    return order[inverse].astype(np.int64)


# ------------------------------------------------------------ key frames and samples


@dataclass(frozen=True, eq=False)
class KeyFrameBoxes:
    """The boxes of one key frame with their group ids: a ground truth or a prediction.

    Attributes:
        sequence: sequence (scene) name.
        key_frame: frame index of the key frame.
        boxes: ``float32[m, 4]`` xyxy, in the units of the source (pixels or meters).
        groups: ``int64[m]`` group id per box, non-negative.
        scores: ``float32[m]``: box confidence for predictions, 1 for ground truth.
        person_ids: ``int64[m]`` track ids where known (else -1).
        cluster_ids: ``int64[m]`` the group ids as the dataset's label files hold them
            (JRDB ``social_group.cluster_ID``), or None where there are none (predictions,
            datasets without such ids). The JRDB toolkit's files and AP use these ids when
            given (:mod:`groupdet.datasets.jrdb.toolkit`), ``groups + 1`` otherwise.
    """

    sequence: str
    key_frame: int
    boxes: np.ndarray
    groups: np.ndarray
    scores: np.ndarray
    person_ids: np.ndarray
    cluster_ids: np.ndarray | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        boxes = np.asarray(self.boxes, np.float32).reshape(-1, 4)
        m = boxes.shape[0]
        groups = np.asarray(self.groups, np.int64).reshape(-1)
        scores = np.asarray(self.scores, np.float32).reshape(-1)
        ids = np.asarray(self.person_ids, np.int64).reshape(-1)
        cluster = (
            None if self.cluster_ids is None else np.asarray(self.cluster_ids, np.int64).reshape(-1)
        )
        for name, arr in (
            ("groups", groups),
            ("scores", scores),
            ("person_ids", ids),
            ("cluster_ids", cluster),
        ):
            if arr is not None and arr.shape[0] != m:
                raise WindowError(f"KeyFrameBoxes.{name}: expected {m} entries, got {arr.shape[0]}")
        set_(self, "boxes", boxes)
        set_(self, "groups", groups)
        set_(self, "scores", scores)
        set_(self, "person_ids", ids)
        set_(self, "cluster_ids", cluster)
        set_(self, "key_frame", int(self.key_frame))

    @property
    def key(self) -> tuple[str, int]:
        return (self.sequence, self.key_frame)

    def __len__(self) -> int:
        return int(self.boxes.shape[0])


def key_frame_boxes(
    window: TrackWindow, groups: np.ndarray | None = None, scores: np.ndarray | None = None
) -> KeyFrameBoxes:
    """The key-frame boxes of ``window`` with ``groups`` (default: the window's labels, with
    unknown labels turned into singletons) and ``scores`` (default: the key-frame box scores)."""
    if groups is None:
        groups = np.asarray(window.groups).copy()
        unknown = groups < 0
        groups[unknown] = groups.max(initial=-1) + 1 + np.arange(int(unknown.sum()))
    return KeyFrameBoxes(
        sequence=window.sequence,
        key_frame=window.key_frame,
        boxes=window.key_boxes,
        groups=groups,
        scores=window.key_scores if scores is None else scores,
        person_ids=window.person_ids,
    )


@dataclass(frozen=True, eq=False)
class Sample:
    """One key frame of a dataset: the detector's input and the ground truth."""

    window: TrackWindow
    gt: KeyFrameBoxes


def fill_gaps(window: TrackWindow, max_seconds: float = float("inf")) -> TrackWindow:
    """``window`` with each track's missed frames between two of its sightings filled in, as a
    tracker's interpolation does: the box and score are interpolated linearly in time between
    the sightings before and after, and the frame is marked present.

    Only gaps inside a track are filled: frames before a person's first sighting in the
    window stay absent (they may not have been there), and every person is seen at the key
    frame, so the filling is causal (it uses no frame after the key frame). A gap is filled
    when the time between the two sightings that bracket it is at most ``max_seconds``
    (``frames`` difference over ``window.fps``). On a panorama (``window.wrap``) the later box
    is first moved by a multiple of the image width to the copy nearest the earlier one, so a
    person crossing the seam is interpolated the short way round.

    Args:
        window: any window.
        max_seconds: the longest gap to fill, in seconds; 0 fills nothing, ``inf`` every gap
            (the only positive value a window without ``fps`` accepts).

    Returns:
        A new window (``window`` itself when nothing is filled).

    Raises:
        WindowError: a negative or NaN ``max_seconds``, or a finite positive one for a window
            without ``fps``.
    """
    if not max_seconds >= 0:
        raise WindowError(f"fill_gaps: max_seconds must be >= 0 seconds, got {max_seconds!r}")
    present = window.present
    if max_seconds == 0 or window.n == 0 or present.all():
        return window
    if np.isfinite(max_seconds) and window.fps is None:
        raise WindowError(
            f"fill_gaps: window {window.sequence!r} at frame {window.key_frame} has no fps, so a "
            f"gap of at most {max_seconds} s cannot be measured; fill every gap (inf) or none (0)"
        )
    T = window.T
    t = np.arange(T)
    before = np.maximum.accumulate(np.where(present, t, -1), axis=1)  # last sighting <= t
    after = np.minimum.accumulate(np.where(present, t, T)[:, ::-1], axis=1)[:, ::-1]  # >= t
    gap = ~present & (before >= 0) & (after < T)
    if np.isfinite(max_seconds):
        frames = window.frames.astype(np.float64)
        span = (frames[np.minimum(after, T - 1)] - frames[np.maximum(before, 0)]) / window.fps
        gap &= span <= max_seconds
    if not gap.any():
        return window
    i, f = np.nonzero(gap)
    a, c = before[i, f], after[i, f]
    frames = window.frames.astype(np.float64)
    w = ((frames[f] - frames[a]) / (frames[c] - frames[a]))[:, None]
    box_a = window.boxes[i, a].astype(np.float64)
    box_c = window.boxes[i, c].astype(np.float64)
    if window.wrap:
        width = window.image_size[0]
        mid = lambda b: (b[:, 0] + b[:, 2]) * 0.5
        shift = np.round((mid(box_a) - mid(box_c)) / width) * width
        box_c[:, 0] += shift
        box_c[:, 2] += shift
    boxes = window.boxes.copy()
    boxes[i, f] = (box_a * (1 - w) + box_c * w).astype(np.float32)
    scores = window.scores.copy()
    scores[i, f] = (window.scores[i, a] * (1 - w[:, 0]) + window.scores[i, c] * w[:, 0]).astype(
        np.float32
    )
    return _derived(window, boxes=boxes, present=present | gap, scores=scores)


def _derived(window: TrackWindow, **arrays: np.ndarray) -> TrackWindow:
    """``window`` with some of its arrays replaced by ones that keep every invariant that
    construction checks (same shapes and dtypes; boxes finite and positive and scores in
    [0, 1] where present; NaN where absent), without checking them again: for hot paths
    (:func:`fill_gaps`) whose arrays are derived from a valid window's."""
    new = copy.copy(window)
    for name, arr in arrays.items():
        arr.flags.writeable = False
        object.__setattr__(new, name, arr)
    return new


def frame_seconds(window: TrackWindow) -> float | None:
    """Seconds between a window's frames: the median step of ``frames`` over ``fps``; None
    for a window of one frame or without ``fps``."""
    if window.fps is None or window.T < 2:
        return None
    return float(np.median(np.diff(window.frames))) / float(window.fps)
