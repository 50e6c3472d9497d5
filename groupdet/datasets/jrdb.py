"""JRDB-Act: label and detection files of the stitched panorama, and detector windows.

The one implementation of the format in the project (``docs/jrdb-act.md`` describes it):
folder names, occlusion tags, the reader, the writer, the ground-truth filter and the
window builder. :func:`load_jrdb` reads a dataset root; the simulator writes its sequences
with :func:`write_jrdb_labels` / :func:`write_jrdb_detections` and builds the same windows
in memory with :func:`window_samples`.

Layout: a dataset root holds ``train_dataset_with_activity/`` (train and val sequences) and
``test_dataset_without_labels/`` (test sequences); each of these holds, per sequence,

- ``labels/labels_2d_activity_social_stitched/<seq>.json`` (newer releases) or
  ``labels/labels_2d_stitched/<seq>.json``: ``{"labels": {"000000.jpg": [person, ...]}}``.
  When both exist, the ``activity_social`` file is read (it carries the group fields).
- ``detections/detections_2d_stitched/<seq>.json``:
  ``{"detections": {"000000.jpg": [{"box", "score", "label_id": "person:<int>"}]}}``
  (looked up in the split folder first, then under the dataset root).

A root that directly contains ``labels/`` (and ``detections/``), with any sequence names, is
read too; the simulator writes such roots. Split ``"all"`` means every sequence found; a named
split (``train``, ``val``, ``test``) selects the sequences of :data:`SPLITS` (the official
20 / 7 / 27), which must all be there.

Windows (as in the paper): key frames every :data:`KEY_EVERY` = 15 frames from frame 15 up
to the last frame of the label file; a window has the :data:`WINDOW_FRAMES` = 16 frames
``k - 30, k - 28, ..., k`` (:data:`STRIDE` = 2); frames before 0 are part of ``frames`` but
nobody is present there. The panorama is 3760 x 480 pixels, wraps around in x, 15 fps.

Ground truth of a key frame (:func:`gt_mask`): the people with ``no_eval`` false, a box fully
inside the image (``x >= 0, x + w <= 3760, y >= 0, y + h <= 480, w > 0, h > 0``) and, if
``max_cluster_stat`` is set, ``cluster_stat <= max_cluster_stat`` (the authors' code drops
value 3, i.e. ``max_cluster_stat=2``; the toolkit calls values > 2 difficult; default
``None`` keeps all). Their groups are their ``social_group.cluster_ID`` at the key frame,
renumbered 0, 1, ... in person-id order.

Input boxes:

- ``box_source="gt"``: the nodes are the ground-truth people of the key frame; their tracks are
  all their labelled boxes in the window (by ``label_id``; other frames are not filtered).
- ``box_source="detections"``: the nodes are the detections at the key frame, tracks by the
  detection ``label_id`` (``"person:<int>"``), ``groups`` -1, ``scores`` the detection scores;
  the sample's ``gt`` is the ground truth of the key frame.

Boxes with ``w <= 0`` or ``h <= 0`` are read (they are not a format error) but treated as
absent in tracks. A box across the panorama seam (``x + w > 3760`` or ``x < 0``) is kept in
the input tracks as one unclipped box ``[x, y, x + w, y + h]`` (valid xyxy, x2 > x1): the
window has ``wrap=True`` and the wrap-aware track distance compares circular centres, so the
box keeps its true extent. The toolkit's exchange files need such boxes clipped
(:mod:`groupdet.datasets.toolkit`).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import DataError
from ..fileio import atomic_write_text
from ..tracks import BOX_SOURCES, KeyFrameBoxes, Sample, TrackWindow, canonical_labels

__all__ = [
    "missing_sequences",
    "IMAGE_SIZE",
    "FPS",
    "OCCLUSION_TAGS",
    "KEY_EVERY",
    "WINDOW_FRAMES",
    "STRIDE",
    "TRAIN_SEQUENCES",
    "VAL_SEQUENCES",
    "TEST_SEQUENCES",
    "SPLITS",
    "SPLIT_DIRS",
    "LABEL_DIRS",
    "DETECTION_DIR",
    "JRDBPerson",
    "JRDBDetection",
    "LabelTable",
    "DetectionTable",
    "BoxRows",
    "read_jrdb_labels",
    "read_jrdb_detections",
    "write_jrdb_labels",
    "write_jrdb_detections",
    "label_path",
    "detection_path",
    "jrdb_sequences",
    "inside_image",
    "gt_mask",
    "window_samples",
    "load_jrdb",
    "frame_name",
]

IMAGE_SIZE = (3760, 480)
"""(width, height) of the stitched 360-degree panorama, pixels."""
FPS = 15.0
"""Frame rate of JRDB sequences, frames per second."""
OCCLUSION_TAGS = ("Fully_visible", "Mostly_visible", "Severely_occluded", "Fully_occluded")
"""The ``attributes.occlusion`` values, least occluded first; an occlusion code is an index
into this tuple."""

KEY_EVERY = 15
"""Frames between key frames; the first key frame is frame 15."""
WINDOW_FRAMES = 16
"""Frames per window, the key frame included (2 s at 15 fps with :data:`STRIDE` 2)."""
STRIDE = 2
"""Frames between consecutive window frames."""

TRAIN_SEQUENCES = (
    "bytes-cafe-2019-02-07_0", "clark-center-2019-02-28_0", "clark-center-intersection-2019-02-28_0",
    "cubberly-auditorium-2019-04-22_0", "forbes-cafe-2019-01-22_0", "gates-159-group-meeting-2019-04-03_0",
    "gates-basement-elevators-2019-01-17_1", "gates-to-clark-2019-02-28_1", "hewlett-packard-intersection-2019-01-24_0",
    "huang-basement-2019-01-25_0", "huang-lane-2019-02-12_0", "jordan-hall-2019-04-22_0", "memorial-court-2019-03-16_0",
    "packard-poster-session-2019-03-20_0", "packard-poster-session-2019-03-20_1", "packard-poster-session-2019-03-20_2",
    "stlc-111-2019-04-19_0", "svl-meeting-gates-2-2019-04-08_0", "svl-meeting-gates-2-2019-04-08_1", "tressider-2019-03-16_0",
)  # fmt: skip
VAL_SEQUENCES = (
    "clark-center-2019-02-28_1", "gates-ai-lab-2019-02-08_0", "huang-2-2019-01-25_0", "meyer-green-2019-03-16_0",
    "nvidia-aud-2019-04-18_0", "tressider-2019-03-16_1", "tressider-2019-04-26_2",
)  # fmt: skip
TEST_SEQUENCES = (
    "cubberly-auditorium-2019-04-22_1", "discovery-walk-2019-02-28_0", "discovery-walk-2019-02-28_1",
    "food-trucks-2019-02-12_0", "gates-ai-lab-2019-04-17_0", "gates-basement-elevators-2019-01-17_0", "gates-foyer-2019-01-17_0",
    "gates-to-clark-2019-02-28_0", "hewlett-class-2019-01-23_0", "hewlett-class-2019-01-23_1", "huang-2-2019-01-25_1",
    "huang-intersection-2019-01-22_0", "indoor-coupa-cafe-2019-02-06_0", "lomita-serra-intersection-2019-01-30_0",
    "meyer-green-2019-03-16_1", "nvidia-aud-2019-01-25_0", "nvidia-aud-2019-04-18_1", "nvidia-aud-2019-04-18_2",
    "outdoor-coupa-cafe-2019-02-06_0", "quarry-road-2019-02-28_0", "serra-street-2019-01-30_0", "stlc-111-2019-04-19_1",
    "stlc-111-2019-04-19_2", "tressider-2019-03-16_2", "tressider-2019-04-26_0", "tressider-2019-04-26_1", "tressider-2019-04-26_3",
)  # fmt: skip
SPLITS: dict[str, tuple[str, ...]] = {"train": TRAIN_SEQUENCES, "val": VAL_SEQUENCES, "test": TEST_SEQUENCES}
"""Official sequence names per split; ``"all"`` (every sequence of a root) is also accepted."""
SPLIT_DIRS = {"train": "train_dataset_with_activity", "val": "train_dataset_with_activity", "test": "test_dataset_without_labels"}
"""The folder of a dataset root that holds each split's sequences."""

LABEL_DIRS = ("labels/labels_2d_activity_social_stitched", "labels/labels_2d_stitched")
"""Label folders under a split folder, in order of preference (the simulator writes the last)."""
DETECTION_DIR = "detections/detections_2d_stitched"
"""The detection folder under a split folder."""

_FRAME_KEY = re.compile(r"^(\d+)\.jpg$")
_LABEL_ID = re.compile(r"^[A-Za-z_]+:(\d+)$")


def frame_name(frame: int) -> str:
    """The key of a frame in JRDB files: ``frame_name(123) == "000123.jpg"``."""
    return f"{int(frame):06d}.jpg"


# ----------------------------------------------------------------------------- records
@dataclass(frozen=True)
class JRDBPerson:
    """One labelled person in one frame of a JRDB-Act label file.

    Attributes:
        label_id: track id (``"pedestrian:<label_id>"`` in the file), stable over frames.
        box_xywh: ``(x, y, w, h)`` in panorama pixels.
        occlusion: one of :data:`OCCLUSION_TAGS`.
        truncated: whether the box is truncated (``"true"``/``"false"`` in the file).
        no_eval: excluded from evaluation.
        cluster_id: social group id (``social_group.cluster_ID``); equal ids in a frame are
            one group.
        cluster_stat: group difficulty tag (``social_group.cluster_stat``).
        action_label: action name -> difficulty int.
        social_activity: social activity name -> difficulty int.
    """

    label_id: int
    box_xywh: tuple[float, float, float, float]
    occlusion: str = "Fully_visible"
    truncated: bool = False
    no_eval: bool = False
    cluster_id: int = 0
    cluster_stat: int = 1
    action_label: Mapping[str, int] = field(default_factory=dict)
    social_activity: Mapping[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class JRDBDetection:
    """One detection in one frame of a JRDB detection file.

    Attributes:
        label_id: track id (``"person:<label_id>"`` in the file).
        box_xywh: ``(x, y, w, h)`` in panorama pixels.
        score: detection confidence in [0, 1].
    """

    label_id: int
    box_xywh: tuple[float, float, float, float]
    score: float


# ----------------------------------------------------------------------------- reading
class _Entry:
    """Error context while parsing one entry of a file."""

    __slots__ = ("path", "frame", "index")

    def __init__(self, path, frame: str, index: int):
        self.path, self.frame, self.index = path, frame, index

    def error(self, fieldname: str, expected: str, got) -> DataError:
        return DataError(
            f"{self.path}: frame {self.frame}, entry {self.index}: field {fieldname!r}: expected {expected}, got {got!r}"
        )


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _box(entry: _Entry, value) -> tuple[float, float, float, float]:
    if not (isinstance(value, list) and len(value) == 4 and all(_is_number(v) for v in value)):
        raise entry.error("box", "a list of 4 numbers [x, y, w, h]", value)
    if not all(math.isfinite(v) for v in value):
        raise entry.error("box", "4 finite numbers [x, y, w, h]", value)
    return (float(value[0]), float(value[1]), float(value[2]), float(value[3]))


def _label_id(entry: _Entry, value, prefix: str) -> int:
    m = _LABEL_ID.match(value) if isinstance(value, str) else None
    if m is None:
        raise entry.error("label_id", f'a string "{prefix}:<non-negative int>"', value)
    return int(m.group(1))


def _bool(entry: _Entry, fieldname: str, value) -> bool:
    if isinstance(value, bool):
        return value
    if value in ("true", "false"):
        return value == "true"
    raise entry.error(fieldname, 'true/false or "true"/"false"', value)


def _int(entry: _Entry, fieldname: str, value) -> int:
    if isinstance(value, bool) or not (isinstance(value, int) or (isinstance(value, float) and value.is_integer())):
        raise entry.error(fieldname, "an integer", value)
    return int(value)


def _difficulty_dict(entry: _Entry, fieldname: str, value) -> dict[str, int]:
    if not isinstance(value, dict):
        raise entry.error(fieldname, "an object from label name to an int", value)
    return {str(k): _int(entry, f"{fieldname}.{k}", v) for k, v in value.items()}


def _parse_person(entry: _Entry, raw) -> JRDBPerson:
    if not isinstance(raw, dict):
        raise entry.error("(entry)", "an object with label_id, box, attributes, social_group", raw)
    for key in ("label_id", "box", "attributes", "social_group"):
        if key not in raw:
            raise entry.error(key, "present (label entries have label_id, box, attributes, social_group)", "missing")
    attrs = raw["attributes"]
    if not isinstance(attrs, dict) or "no_eval" not in attrs:
        raise entry.error("attributes", "an object with no_eval (and occlusion, truncated)", attrs)
    occlusion = attrs.get("occlusion", "Fully_visible")
    if not isinstance(occlusion, str):
        raise entry.error("attributes.occlusion", f"one of {OCCLUSION_TAGS}", occlusion)
    group = raw["social_group"]
    if not isinstance(group, dict) or "cluster_ID" not in group:
        raise entry.error("social_group", 'an object {"cluster_ID": int, "cluster_stat": int}', group)
    return JRDBPerson(
        label_id=_label_id(entry, raw["label_id"], "pedestrian"),
        box_xywh=_box(entry, raw["box"]),
        occlusion=occlusion,
        truncated=_bool(entry, "attributes.truncated", attrs.get("truncated", "false")),
        no_eval=_bool(entry, "attributes.no_eval", attrs["no_eval"]),
        cluster_id=_int(entry, "social_group.cluster_ID", group["cluster_ID"]),
        cluster_stat=_int(entry, "social_group.cluster_stat", group.get("cluster_stat", 0)),
        action_label=_difficulty_dict(entry, "action_label", raw.get("action_label", {})),
        social_activity=_difficulty_dict(entry, "social_activity", raw.get("social_activity", {})),
    )


def _parse_detection(entry: _Entry, raw) -> JRDBDetection:
    if not isinstance(raw, dict):
        raise entry.error("(entry)", "an object with box, score, label_id", raw)
    for key in ("box", "score", "label_id"):
        if key not in raw:
            raise entry.error(key, "present (detection entries have box, score, label_id)", "missing")
    score = raw["score"]
    if not (_is_number(score) and 0.0 <= score <= 1.0):
        raise entry.error("score", "a number in [0, 1]", score)
    return JRDBDetection(
        label_id=_label_id(entry, raw["label_id"], "person"), box_xywh=_box(entry, raw["box"]), score=float(score)
    )


def _read_frames(path: Path, top_key: str, parse, what: str) -> dict[int, list]:
    try:
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
    except json.JSONDecodeError as exc:
        raise DataError(f"{path}: invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}") from None
    except UnicodeDecodeError as exc:
        raise DataError(f"{path}: not UTF-8 text ({exc})") from None
    if not isinstance(doc, dict) or top_key not in doc:
        raise DataError(f'{path}: expected a JSON object with a "{top_key}" key (frame name -> list of {what})')
    frames_doc = doc[top_key]
    if not isinstance(frames_doc, dict):
        raise DataError(f'{path}: "{top_key}": expected an object from frame name ("000000.jpg") to a list of {what}')
    out: dict[int, list] = {}
    for key, entries in frames_doc.items():
        m = _FRAME_KEY.match(key)
        if m is None:
            raise DataError(f'{path}: "{top_key}": frame key {key!r}: expected a frame name like "000123.jpg"')
        frame = int(m.group(1))
        if frame in out:
            raise DataError(f'{path}: "{top_key}": frame {frame} appears twice (key {key!r})')
        if not isinstance(entries, list):
            raise DataError(f"{path}: frame {key}: expected a list of {what}, got {type(entries).__name__}")
        records = []
        seen: dict[int, int] = {}
        for index, raw in enumerate(entries):
            entry = _Entry(path, key, index)
            rec = parse(entry, raw)
            if rec.label_id in seen:
                raise entry.error("label_id", f"a track id unique in the frame (also entry {seen[rec.label_id]})", raw["label_id"])
            seen[rec.label_id] = index
            records.append(rec)
        out[frame] = records
    return out


def read_jrdb_labels(path: str | Path) -> dict[int, list[JRDBPerson]]:
    """Read a JRDB-Act label file: frame index -> the people labelled in it.

    Raises :class:`DataError` naming the file, the frame (``"000123.jpg"``), the entry index,
    the field and what was expected (invalid JSON reports its line and column)."""
    return _read_frames(Path(path), "labels", _parse_person, "people")


def read_jrdb_detections(path: str | Path) -> dict[int, list[JRDBDetection]]:
    """Read a JRDB detection file: frame index -> its detections (errors as
    :func:`read_jrdb_labels`)."""
    return _read_frames(Path(path), "detections", _parse_detection, "detections")


# ----------------------------------------------------------------------------- writing
def _column(owner: str, name: str, value, dtype, m: int | None, tail: tuple[int, ...] = ()) -> np.ndarray:
    """``value`` as a contiguous ``dtype`` array of shape ``[m, *tail]`` (``m`` None: any)."""
    arr = np.ascontiguousarray(np.asarray(value, dtype=dtype))
    if arr.size == 0:
        arr = arr.reshape((0, *tail))
    if arr.ndim != 1 + len(tail) or arr.shape[1:] != tail or (m is not None and arr.shape[0] != m):
        want = ", ".join(["m" if m is None else str(m), *map(str, tail)])
        raise ValueError(f"{owner}.{name}: expected shape [{want}], got {arr.shape}")
    return arr


def _check_rows(owner: str, frames: np.ndarray, frame: np.ndarray, ids: np.ndarray, boxes: np.ndarray) -> None:
    """The checks a file's rows share: frames increasing, rows in frame order within
    ``frames``, ids non-negative and unique per frame, finite boxes."""
    if frames.size and (frames[0] < 0 or np.any(np.diff(frames) <= 0)):
        raise ValueError(f"{owner}.frames: expected non-negative, strictly increasing frame indices")
    if np.any(np.diff(frame) < 0):
        raise ValueError(f"{owner}.frame: rows must be sorted by frame")
    outside = ~np.isin(frame, frames)
    if outside.any():
        raise ValueError(f"{owner}.frame: row {int(np.argmax(outside))} has frame {int(frame[outside][0])}, not in frames")
    if np.any(ids < 0):
        raise ValueError(f"{owner}: row {int(np.argmax(ids < 0))}: track id {int(ids[ids < 0][0])} < 0")
    bad = ~np.isfinite(boxes).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f"{owner}.box_xywh: row {i} (frame {frame_name(frame[i])}): non-finite box {boxes[i].tolist()}")
    order = np.lexsort((ids, frame))
    dup = (np.diff(frame[order]) == 0) & (np.diff(ids[order]) == 0)
    if dup.any():
        i = order[int(np.argmax(dup))]
        raise ValueError(f"{owner}: frame {frame_name(frame[i])}: track id {int(ids[i])} appears twice")


@dataclass(frozen=True, eq=False)
class LabelTable:
    """The content of one label file as columns: m rows, one per (frame, person).

    Attributes:
        frames: ``int64[F]`` every frame the file has a key for, strictly increasing (a
            frame without people is written as an empty list).
        frame: ``int64[m]`` the frame of each row; rows sorted by frame, written in row order.
        person_id: ``int64[m]`` track id (``"pedestrian:<id>"``), non-negative, unique per frame.
        box_xywh: ``float64[m, 4]`` ``(x, y, w, h)`` panorama pixels, finite.
        occlusion: ``int8[m]`` index into :data:`OCCLUSION_TAGS`.
        truncated: ``bool[m]``.
        no_eval: ``bool[m]``.
        cluster_id: ``int64[m]`` ``social_group.cluster_ID``.
        cluster_stat: ``int64[m]`` ``social_group.cluster_stat``.
        action_label: m mappings from action name to difficulty int; None: ``{}`` for all.
        social_activity: m mappings from activity name to difficulty int; None: ``{}`` for all.
    """

    frames: np.ndarray
    frame: np.ndarray
    person_id: np.ndarray
    box_xywh: np.ndarray
    occlusion: np.ndarray
    truncated: np.ndarray
    no_eval: np.ndarray
    cluster_id: np.ndarray
    cluster_stat: np.ndarray
    action_label: Sequence[Mapping[str, int]] | None = None
    social_activity: Sequence[Mapping[str, int]] | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        frame = _column("LabelTable", "frame", self.frame, np.int64, None)
        m = frame.shape[0]
        set_(self, "frames", _column("LabelTable", "frames", self.frames, np.int64, None))
        set_(self, "frame", frame)
        for name, dtype, tail in (
            ("person_id", np.int64, ()),
            ("box_xywh", np.float64, (4,)),
            ("occlusion", np.int8, ()),
            ("truncated", bool, ()),
            ("no_eval", bool, ()),
            ("cluster_id", np.int64, ()),
            ("cluster_stat", np.int64, ()),
        ):
            set_(self, name, _column("LabelTable", name, getattr(self, name), dtype, m, tail))
        for name in ("action_label", "social_activity"):
            value = getattr(self, name)
            if value is not None and len(value) != m:
                raise ValueError(f"LabelTable.{name}: expected {m} mappings, got {len(value)}")
        _check_rows("LabelTable", self.frames, frame, self.person_id, self.box_xywh)
        bad = (self.occlusion < 0) | (self.occlusion >= len(OCCLUSION_TAGS))
        if bad.any():
            raise ValueError(f"LabelTable.occlusion: row {int(np.argmax(bad))}: expected an index into {OCCLUSION_TAGS}")

    def __len__(self) -> int:
        return int(self.frame.shape[0])

    @classmethod
    def from_people(cls, frames: Mapping[int, Sequence[JRDBPerson]]) -> "LabelTable":
        """The table of ``frames`` (frame index -> its people, in file order)."""
        keys = sorted(frames)
        people = [(f, p) for f in keys for p in frames[f]]
        tags = {t: i for i, t in enumerate(OCCLUSION_TAGS)}
        for f, p in people:
            if p.occlusion not in tags:
                raise ValueError(f"frame {frame_name(f)}, person {p.label_id}: occlusion {p.occlusion!r}: expected one of {OCCLUSION_TAGS}")
        return cls(
            frames=keys,
            frame=[f for f, _ in people],
            person_id=[p.label_id for _, p in people],
            box_xywh=[p.box_xywh for _, p in people],
            occlusion=[tags[p.occlusion] for _, p in people],
            truncated=[p.truncated for _, p in people],
            no_eval=[p.no_eval for _, p in people],
            cluster_id=[p.cluster_id for _, p in people],
            cluster_stat=[p.cluster_stat for _, p in people],
            action_label=[p.action_label for _, p in people],
            social_activity=[p.social_activity for _, p in people],
        )


@dataclass(frozen=True, eq=False)
class DetectionTable:
    """The content of one detection file as columns: m rows, one per (frame, track).

    Attributes:
        frames: ``int64[F]`` every frame the file has a key for, strictly increasing.
        frame: ``int64[m]`` the frame of each row; rows sorted by frame, written in row order.
        track_id: ``int64[m]`` track id (``"person:<id>"``), non-negative, unique per frame.
        box_xywh: ``float64[m, 4]`` ``(x, y, w, h)`` panorama pixels, finite.
        score: ``float64[m]`` confidence in [0, 1].
    """

    frames: np.ndarray
    frame: np.ndarray
    track_id: np.ndarray
    box_xywh: np.ndarray
    score: np.ndarray

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        frame = _column("DetectionTable", "frame", self.frame, np.int64, None)
        m = frame.shape[0]
        set_(self, "frames", _column("DetectionTable", "frames", self.frames, np.int64, None))
        set_(self, "frame", frame)
        set_(self, "track_id", _column("DetectionTable", "track_id", self.track_id, np.int64, m))
        set_(self, "box_xywh", _column("DetectionTable", "box_xywh", self.box_xywh, np.float64, m, (4,)))
        set_(self, "score", _column("DetectionTable", "score", self.score, np.float64, m))
        _check_rows("DetectionTable", self.frames, frame, self.track_id, self.box_xywh)
        bad = ~((self.score >= 0) & (self.score <= 1))
        if bad.any():
            raise ValueError(f"DetectionTable.score: row {int(np.argmax(bad))}: {float(self.score[bad][0])} is not in [0, 1]")

    def __len__(self) -> int:
        return int(self.frame.shape[0])

    @classmethod
    def from_detections(cls, frames: Mapping[int, Sequence[JRDBDetection]]) -> "DetectionTable":
        """The table of ``frames`` (frame index -> its detections, in file order)."""
        keys = sorted(frames)
        dets = [(f, d) for f in keys for d in frames[f]]
        return cls(
            frames=keys,
            frame=[f for f, _ in dets],
            track_id=[d.label_id for _, d in dets],
            box_xywh=[d.box_xywh for _, d in dets],
            score=[d.score for _, d in dets],
        )


def _number_format(decimals: int | None) -> str:
    """``%``-format of one number: fixed ``decimals``, or None for the shortest text that
    reads back as the same float (what ``json.dumps`` writes)."""
    if decimals is None:
        return "%r"
    if isinstance(decimals, bool) or not isinstance(decimals, int) or decimals < 0:
        raise ValueError(f"decimals: expected a non-negative int or None, got {decimals!r}")
    return f"%.{decimals}f"


def _json_objects(mappings: Sequence[Mapping[str, int]] | None, m: int) -> list[str]:
    """JSON text of each mapping (name -> int); each distinct content is encoded once."""
    if mappings is None:
        return ["{}"] * m
    memo: dict[tuple, str] = {}
    out = []
    for d in mappings:
        key = tuple(d.items())
        text = memo.get(key)
        if text is None:
            text = memo[key] = json.dumps({str(k): int(v) for k, v in key})
        out.append(text)
    return out


def _frames_json(top_key: str, frames: np.ndarray, row_frame: np.ndarray, entries: list[str]) -> str:
    """``{"<top_key>": {"000000.jpg": [entries of that frame], ...}}``, one frame per line."""
    starts = np.searchsorted(row_frame, frames, side="left").tolist()
    ends = np.searchsorted(row_frame, frames, side="right").tolist()
    parts = [f'"{frame_name(f)}": [' + ", ".join(entries[a:b]) + "]" for f, a, b in zip(frames.tolist(), starts, ends)]
    return '{"' + top_key + '": {\n' + ",\n".join(parts) + "\n}}\n"


def _write(path: str | Path, text: str) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, text)


def write_jrdb_labels(path: str | Path, labels: LabelTable, box_decimals: int | None = None) -> None:
    """Write a JRDB-Act label file ``{"labels": {"000000.jpg": [...]}}`` atomically.

    Args:
        path: the file (parents are created), e.g. :func:`label_path` of a root.
        labels: the rows; every frame of ``labels.frames`` gets a key, one per line, its
            people in row order.
        box_decimals: box numbers with this many decimals (``"%.2f"`` for 2); None writes
            the shortest text that reads back as the same float.
    """
    b = _number_format(box_decimals)
    fmt = (
        '{"label_id": "pedestrian:%d", "box": [' + ", ".join([b] * 4) + '], '
        '"attributes": {"occlusion": "%s", "truncated": "%s", "no_eval": %s}, '
        '"social_group": {"cluster_ID": %d, "cluster_stat": %d}, "action_label": %s, "social_activity": %s}'
    )
    xywh = labels.box_xywh
    m = len(labels)
    rows = zip(
        labels.person_id.tolist(),
        xywh[:, 0].tolist(),
        xywh[:, 1].tolist(),
        xywh[:, 2].tolist(),
        xywh[:, 3].tolist(),
        [OCCLUSION_TAGS[c] for c in labels.occlusion.tolist()],
        ["true" if t else "false" for t in labels.truncated.tolist()],
        ["true" if t else "false" for t in labels.no_eval.tolist()],
        labels.cluster_id.tolist(),
        labels.cluster_stat.tolist(),
        _json_objects(labels.action_label, m),
        _json_objects(labels.social_activity, m),
    )
    entries = [fmt % row for row in rows]
    _write(path, _frames_json("labels", labels.frames, labels.frame, entries))


def write_jrdb_detections(
    path: str | Path, detections: DetectionTable, box_decimals: int | None = None, score_decimals: int | None = None
) -> None:
    """Write a JRDB detection file ``{"detections": {"000000.jpg": [...]}}`` atomically
    (arguments as :func:`write_jrdb_labels`; ``score_decimals`` for the scores)."""
    b = _number_format(box_decimals)
    fmt = '{"box": [' + ", ".join([b] * 4) + '], "score": ' + _number_format(score_decimals) + ', "label_id": "person:%d"}'
    xywh = detections.box_xywh
    rows = zip(
        xywh[:, 0].tolist(), xywh[:, 1].tolist(), xywh[:, 2].tolist(), xywh[:, 3].tolist(),
        detections.score.tolist(), detections.track_id.tolist(),
    )  # fmt: skip
    entries = [fmt % row for row in rows]
    _write(path, _frames_json("detections", detections.frames, detections.frame, entries))


def label_path(root: str | Path, sequence: str, layout: str = "labels_2d_stitched") -> Path:
    """``root/labels/<layout>/<sequence>.json``; ``layout`` is ``"labels_2d_stitched"`` or
    ``"labels_2d_activity_social_stitched"``."""
    if f"labels/{layout}" not in LABEL_DIRS:
        raise ValueError(f"layout: expected one of {[d.split('/')[1] for d in LABEL_DIRS]}, got {layout!r}")
    return Path(root) / "labels" / layout / f"{sequence}.json"


def detection_path(root: str | Path, sequence: str) -> Path:
    """``root/detections/detections_2d_stitched/<sequence>.json``."""
    return Path(root) / DETECTION_DIR / f"{sequence}.json"


# ----------------------------------------------------------------------------- discovery
def _label_files(split_dir: Path) -> dict[str, Path]:
    """Sequence name -> its label file in ``split_dir`` (preferring the activity_social layout)."""
    found: dict[str, Path] = {}
    for sub in reversed(LABEL_DIRS):  # later (preferred) layouts overwrite
        d = split_dir / sub
        if d.is_dir():
            for f in d.glob("*.json"):
                found[f.stem] = f
    return found


def missing_sequences(root: str | Path) -> tuple[list[str], int]:
    """The sequences a dataset's ``manifest.json`` lists (``{"sequences": [{"name": ...}]}``,
    what ``simcrowd generate`` writes before it starts) that have no label file in ``root``:
    an interrupted generation. ``([], 0)`` when there is no such manifest.

    Returns:
        ``(missing names in the manifest's order, number of sequences it lists)``.

    Raises:
        DataError: the manifest is not valid JSON or its ``sequences`` entry is malformed.
    """
    root = Path(root)
    path = root / "manifest.json"
    if not path.is_file():
        return [], 0
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DataError(f"{path}: not valid JSON ({exc})") from None
    listed = manifest.get("sequences") if isinstance(manifest, dict) else None
    if listed is None:
        return [], 0
    if not isinstance(listed, list) or not all(isinstance(e, dict) and isinstance(e.get("name"), str) for e in listed):
        raise DataError(f"{path}: sequences: expected a list of {{\"name\": ...}} entries")
    have = {name for d in ([root] if (root / "labels").is_dir() else [root / n for n in SPLIT_DIRS.values()])
            if d.is_dir() for name in _label_files(d)}
    return [e["name"] for e in listed if e["name"] not in have], len(listed)


def jrdb_sequences(root: str | Path, split: str = "all") -> list[tuple[str, Path, Path]]:
    """The sequences of ``split`` in ``root``: sorted ``(name, label file, split folder)``.

    ``root`` is a JRDB-Act root (with ``train_dataset_with_activity/`` and/or
    ``test_dataset_without_labels/``) or a folder that directly contains ``labels/``.
    Raises :class:`DataError` when the root has no label files or a named split's sequences
    are missing."""
    root = Path(root)
    if split not in ("all", *SPLITS):
        raise ValueError(f"split: expected one of {['all', *SPLITS]}, got {split!r}")
    if not root.is_dir():
        raise DataError(f"{root}: not a folder (expected a JRDB-Act root)")
    if (root / "labels").is_dir():
        dirs = [root]
    else:
        names = sorted({SPLIT_DIRS[split]} if split != "all" else set(SPLIT_DIRS.values()))
        dirs = [root / n for n in names if (root / n).is_dir()]
        if not dirs:
            raise DataError(
                f"{root}: not a JRDB-Act root: expected {' or '.join(names)}/ or a labels/ folder "
                f"({' or '.join(LABEL_DIRS)})"
            )
    found: dict[str, tuple[Path, Path]] = {}
    for d in dirs:
        for name, f in _label_files(d).items():
            found.setdefault(name, (f, d))
    if split != "all":
        wanted = SPLITS[split]
        missing = [s for s in wanted if s not in found]
        if missing:
            where = " or ".join(str(d / sub) for d in dirs for sub in LABEL_DIRS)
            raise DataError(
                f"{root}: split {split!r}: {len(missing)} of {len(wanted)} sequences have no label file "
                f"(looked in {where}), e.g. {missing[0]}.json"
                + ("; JRDB-Act test labels are not public" if split == "test" else "")
            )
        found = {s: found[s] for s in wanted}
    if not found:
        raise DataError(f"{root}: no label files (expected <sequence>.json in {' or '.join(LABEL_DIRS)})")
    return [(name, f, d) for name, (f, d) in sorted(found.items())]


# ----------------------------------------------------------------------------- windows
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
            set_(self, name, np.full(m, default, dtype) if value is None else _column("BoxRows", name, value, dtype, m))

    def __len__(self) -> int:
        return int(self.frame.shape[0])

    def take(self, index: np.ndarray) -> "BoxRows":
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
    return (b[:, 2] > b[:, 0]) & (b[:, 3] > b[:, 1]) & (b[:, 0] >= 0) & (b[:, 1] >= 0) & (b[:, 2] <= W) & (b[:, 3] <= H)


def gt_mask(labels: BoxRows, image_size: tuple[float, float] = IMAGE_SIZE, max_cluster_stat: int | None = None) -> np.ndarray:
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
    rows = rows.take(np.flatnonzero((b[:, 2] > b[:, 0]) & (b[:, 3] > b[:, 1])))
    rows = rows.take(np.lexsort((rows.ids, rows.frame)))
    dup = (np.diff(rows.frame) == 0) & (np.diff(rows.ids) == 0)
    if dup.any():
        i = int(np.argmax(dup))
        raise ValueError(f"{what}: id {int(rows.ids[i])} has two boxes in frame {int(rows.frame[i])}")
    return rows


def _windows(rows: BoxRows, keys: np.ndarray, offsets: np.ndarray):
    """Per key frame k, the tracks of the ids present at k over the frames ``k + offsets``.

    ``rows`` sorted by (frame, id). Yields ``(frames int64[T], ids int64[n] sorted,
    boxes float32[n, T, 4], present bool[n, T], scores float32[n, T], key_rows int64[n])``,
    ``key_rows`` the rows of the ids at k."""
    T = offsets.size
    starts = np.searchsorted(rows.frame, keys + offsets[0], side="left")
    ends = np.searchsorted(rows.frame, keys, side="right")
    for k, a, b in zip(keys.tolist(), starts.tolist(), ends.tolist()):
        fr, ident = rows.frame[a:b], rows.ids[a:b]
        at_key = np.flatnonzero(fr == k)
        ids = ident[at_key]
        wf = k + offsets
        sel = np.flatnonzero(np.isin(fr, wf) & np.isin(ident, ids))
        t = np.searchsorted(wf, fr[sel])
        i = np.searchsorted(ids, ident[sel])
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
) -> list[Sample]:
    """The samples of one sequence, one per key frame (see the module doc), from its boxes
    in memory; :func:`load_jrdb` calls it after reading the files.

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
    if max_cluster_stat is not None and (isinstance(max_cluster_stat, bool) or not isinstance(max_cluster_stat, int)):
        raise ValueError(f"max_cluster_stat: expected an int or None, got {max_cluster_stat!r}")
    if box_source == "detections" and detections is None:
        raise ValueError("detections: needed for box_source='detections'")
    labels = _valid_sorted(labels, f"{sequence}: labels")
    is_gt = gt_mask(labels, image_size, max_cluster_stat)
    keys = np.arange(key_every, int(last_frame) + 1, key_every, dtype=np.int64)
    offsets = stride * (np.arange(window_frames, dtype=np.int64) - (window_frames - 1))
    common = dict(image_size=image_size, wrap=wrap, units="pixels", fps=fps, source=source, sequence=sequence)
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
            # files and AP use them (groupdet.datasets.toolkit).
            cluster_ids=labels.groups[rows][sel],
        )
        if det_windows is None:
            window = TrackWindow(boxes=B[sel], present=P[sel], person_ids=gids, frames=wf, groups=groups, scores=S[sel], **common)
        else:
            wf, ids, B, P, S, drows = next(det_windows)
            track_groups = None
            if label_detections:
                track_groups = detections.groups[drows]
                lone = track_groups < 0
                track_groups[lone] = track_groups.max(initial=0) + 1 + np.arange(int(lone.sum()))
                track_groups = canonical_labels(track_groups) if track_groups.size else track_groups
            window = TrackWindow(boxes=B, present=P, person_ids=ids, frames=wf, groups=track_groups, scores=S, **common)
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


def load_jrdb(
    root: str | Path,
    split: str = "all",
    box_source: str = "gt",
    max_cluster_stat: int | None = None,
    window_frames: int = WINDOW_FRAMES,
    stride: int = STRIDE,
    key_every: int = KEY_EVERY,
    progress: bool = False,
) -> list[Sample]:
    """Load JRDB-Act (or a root in its format) as detector windows; see the module doc.

    Args:
        root: a JRDB-Act root or a folder that directly contains ``labels/``.
        split: ``"all"``, ``"train"``, ``"val"`` or ``"test"``.
        box_source: ``"gt"`` (labelled boxes as input) or ``"detections"`` (the detection files).
        max_cluster_stat: keep GT people with ``cluster_stat <= max_cluster_stat``; None
            keeps all (the authors' code uses 2).
        window_frames: frames per window, key frame included (16).
        stride: frames between window frames (2).
        key_every: frames between key frames; the first key frame is ``key_every`` (15).
        progress: show a tqdm progress bar over sequences.

    Returns:
        Samples sorted by (sequence, key frame) (:func:`window_samples`): ``window``
        ``pixels`` on the 3760 x 480 panorama with ``wrap=True``, ``fps`` 15,
        ``source="jrdb"``; ``gt`` the filtered ground-truth boxes of the key frame (xyxy
        pixels, groups from ``cluster_ID``, scores 1).
    """
    if box_source not in BOX_SOURCES:
        raise ValueError(f"box_source: expected one of {BOX_SOURCES}, got {box_source!r}")
    _check_window_params(window_frames=window_frames, stride=stride, key_every=key_every)
    if max_cluster_stat is not None and (isinstance(max_cluster_stat, bool) or not isinstance(max_cluster_stat, int)):
        raise ValueError(f"max_cluster_stat: expected an int or None, got {max_cluster_stat!r}")
    sequences = jrdb_sequences(root, split)
    det_files: dict[str, Path] = {}
    if box_source == "detections":
        for name, _, d in sequences:
            candidates = [detection_path(d, name), detection_path(root, name)]
            hit = [c for c in candidates if c.is_file()]
            if not hit:
                raise DataError(f"{candidates[0]}: detection file not found (needed for box_source='detections')")
            det_files[name] = hit[0]
    iterator = sequences
    if progress:
        from tqdm.auto import tqdm

        iterator = tqdm(sequences, desc="jrdb", unit="seq", disable=None)
    samples: list[Sample] = []
    for name, lpath, _ in iterator:
        labels = read_jrdb_labels(lpath)
        detections = _detection_rows(read_jrdb_detections(det_files[name])) if box_source == "detections" else None
        samples += window_samples(
            name,
            _label_rows(labels),
            detections,
            last_frame=max(labels, default=-1),
            box_source=box_source,
            max_cluster_stat=max_cluster_stat,
            window_frames=window_frames,
            stride=stride,
            key_every=key_every,
        )
    return samples
