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

- ``columns/<seq>.npz`` (optional, :func:`write_jrdb_columns`): every frame of the labels and
  detections as compact columns with the exact numbers of the JSON files and their SHA-256;
  read instead of the JSON when the hashes match the JSON files' bytes (a mismatch is an
  error), with the same samples. ``simcrowd generate`` writes it by default, next to JSON
  files of the key frames only (its ``manifest.json`` lists ``jrdb-keyframes``).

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

import hashlib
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
from .windows import read_npz, write_npz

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
    "jrdb_labels_text",
    "jrdb_detections_text",
    "COLUMNS_DIR",
    "COLUMNS_FORMAT",
    "COLUMNS_VERSION",
    "JRDBColumns",
    "columns_path",
    "write_jrdb_columns",
    "read_jrdb_columns",
    "file_sha256",
    "text_sha256",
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
SPLITS: dict[str, tuple[str, ...]] = {
    "train": TRAIN_SEQUENCES,
    "val": VAL_SEQUENCES,
    "test": TEST_SEQUENCES,
}
"""Official sequence names per split; ``"all"`` (every sequence of a root) is also accepted."""
SPLIT_DIRS = {
    "train": "train_dataset_with_activity",
    "val": "train_dataset_with_activity",
    "test": "test_dataset_without_labels",
}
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
    if isinstance(value, bool) or not (
        isinstance(value, int) or (isinstance(value, float) and value.is_integer())
    ):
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
            raise entry.error(
                key,
                "present (label entries have label_id, box, attributes, social_group)",
                "missing",
            )
    attrs = raw["attributes"]
    if not isinstance(attrs, dict) or "no_eval" not in attrs:
        raise entry.error("attributes", "an object with no_eval (and occlusion, truncated)", attrs)
    occlusion = attrs.get("occlusion", "Fully_visible")
    if not isinstance(occlusion, str):
        raise entry.error("attributes.occlusion", f"one of {OCCLUSION_TAGS}", occlusion)
    group = raw["social_group"]
    if not isinstance(group, dict) or "cluster_ID" not in group:
        raise entry.error(
            "social_group", 'an object {"cluster_ID": int, "cluster_stat": int}', group
        )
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
            raise entry.error(
                key, "present (detection entries have box, score, label_id)", "missing"
            )
    score = raw["score"]
    if not (_is_number(score) and 0.0 <= score <= 1.0):
        raise entry.error("score", "a number in [0, 1]", score)
    return JRDBDetection(
        label_id=_label_id(entry, raw["label_id"], "person"),
        box_xywh=_box(entry, raw["box"]),
        score=float(score),
    )


def _read_frames(path: Path, top_key: str, parse, what: str) -> dict[int, list]:
    try:
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
    except json.JSONDecodeError as exc:
        raise DataError(
            f"{path}: invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
        ) from None
    except UnicodeDecodeError as exc:
        raise DataError(f"{path}: not UTF-8 text ({exc})") from None
    if not isinstance(doc, dict) or top_key not in doc:
        raise DataError(
            f'{path}: expected a JSON object with a "{top_key}" key (frame name -> list of {what})'
        )
    frames_doc = doc[top_key]
    if not isinstance(frames_doc, dict):
        raise DataError(
            f'{path}: "{top_key}": expected an object from frame name ("000000.jpg") to a list of {what}'
        )
    out: dict[int, list] = {}
    for key, entries in frames_doc.items():
        m = _FRAME_KEY.match(key)
        if m is None:
            raise DataError(
                f'{path}: "{top_key}": frame key {key!r}: expected a frame name like "000123.jpg"'
            )
        frame = int(m.group(1))
        if frame in out:
            raise DataError(f'{path}: "{top_key}": frame {frame} appears twice (key {key!r})')
        if not isinstance(entries, list):
            raise DataError(
                f"{path}: frame {key}: expected a list of {what}, got {type(entries).__name__}"
            )
        records = []
        seen: dict[int, int] = {}
        for index, raw in enumerate(entries):
            entry = _Entry(path, key, index)
            rec = parse(entry, raw)
            if rec.label_id in seen:
                raise entry.error(
                    "label_id",
                    f"a track id unique in the frame (also entry {seen[rec.label_id]})",
                    raw["label_id"],
                )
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
def _column(
    owner: str, name: str, value, dtype, m: int | None, tail: tuple[int, ...] = ()
) -> np.ndarray:
    """``value`` as a contiguous ``dtype`` array of shape ``[m, *tail]`` (``m`` None: any)."""
    arr = np.ascontiguousarray(np.asarray(value, dtype=dtype))
    if arr.size == 0:
        arr = arr.reshape((0, *tail))
    if arr.ndim != 1 + len(tail) or arr.shape[1:] != tail or (m is not None and arr.shape[0] != m):
        want = ", ".join(["m" if m is None else str(m), *map(str, tail)])
        raise ValueError(f"{owner}.{name}: expected shape [{want}], got {arr.shape}")
    return arr


def _check_rows(
    owner: str, frames: np.ndarray, frame: np.ndarray, ids: np.ndarray, boxes: np.ndarray
) -> None:
    """The checks a file's rows share: frames increasing, rows in frame order within
    ``frames``, ids non-negative and unique per frame, finite boxes."""
    if frames.size and (frames[0] < 0 or np.any(np.diff(frames) <= 0)):
        raise ValueError(
            f"{owner}.frames: expected non-negative, strictly increasing frame indices"
        )
    if np.any(np.diff(frame) < 0):
        raise ValueError(f"{owner}.frame: rows must be sorted by frame")
    outside = ~np.isin(frame, frames)
    if outside.any():
        raise ValueError(
            f"{owner}.frame: row {int(np.argmax(outside))} has frame {int(frame[outside][0])}, not in frames"
        )
    if np.any(ids < 0):
        raise ValueError(
            f"{owner}: row {int(np.argmax(ids < 0))}: track id {int(ids[ids < 0][0])} < 0"
        )
    bad = ~np.isfinite(boxes).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(
            f"{owner}.box_xywh: row {i} (frame {frame_name(frame[i])}): non-finite box {boxes[i].tolist()}"
        )
    order = np.lexsort((ids, frame))
    dup = (np.diff(frame[order]) == 0) & (np.diff(ids[order]) == 0)
    if dup.any():
        i = order[int(np.argmax(dup))]
        raise ValueError(
            f"{owner}: frame {frame_name(frame[i])}: track id {int(ids[i])} appears twice"
        )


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
            raise ValueError(
                f"LabelTable.occlusion: row {int(np.argmax(bad))}: expected an index into {OCCLUSION_TAGS}"
            )

    def __len__(self) -> int:
        return int(self.frame.shape[0])

    @classmethod
    def from_people(cls, frames: Mapping[int, Sequence[JRDBPerson]]) -> LabelTable:
        """The table of ``frames`` (frame index -> its people, in file order)."""
        keys = sorted(frames)
        people = [(f, p) for f in keys for p in frames[f]]
        tags = {t: i for i, t in enumerate(OCCLUSION_TAGS)}
        for f, p in people:
            if p.occlusion not in tags:
                raise ValueError(
                    f"frame {frame_name(f)}, person {p.label_id}: occlusion {p.occlusion!r}: expected one of {OCCLUSION_TAGS}"
                )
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
        set_(
            self,
            "box_xywh",
            _column("DetectionTable", "box_xywh", self.box_xywh, np.float64, m, (4,)),
        )
        set_(self, "score", _column("DetectionTable", "score", self.score, np.float64, m))
        _check_rows("DetectionTable", self.frames, frame, self.track_id, self.box_xywh)
        bad = ~((self.score >= 0) & (self.score <= 1))
        if bad.any():
            raise ValueError(
                f"DetectionTable.score: row {int(np.argmax(bad))}: {float(self.score[bad][0])} is not in [0, 1]"
            )

    def __len__(self) -> int:
        return int(self.frame.shape[0])

    @classmethod
    def from_detections(cls, frames: Mapping[int, Sequence[JRDBDetection]]) -> DetectionTable:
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


def _frames_json(
    top_key: str, frames: np.ndarray, row_frame: np.ndarray, entries: list[str]
) -> str:
    """``{"<top_key>": {"000000.jpg": [entries of that frame], ...}}``, one frame per line."""
    starts = np.searchsorted(row_frame, frames, side="left").tolist()
    ends = np.searchsorted(row_frame, frames, side="right").tolist()
    parts = [
        f'"{frame_name(f)}": [' + ", ".join(entries[a:b]) + "]"
        for f, a, b in zip(frames.tolist(), starts, ends)
    ]
    return '{"' + top_key + '": {\n' + ",\n".join(parts) + "\n}}\n"


def _frame_subset(
    owner: str, all_frames: np.ndarray, row_frame: np.ndarray, frames
) -> tuple[np.ndarray, np.ndarray | None]:
    """``(the frames to write, the rows in them)``: ``frames`` None is every frame of the
    table (rows None: all); else a strictly increasing subset of ``all_frames``."""
    if frames is None:
        return all_frames, None
    f = _column(owner, "frames", frames, np.int64, None)
    if f.size and np.any(np.diff(f) <= 0):
        raise ValueError(f"{owner}: frames to write: expected strictly increasing frame indices")
    outside = ~np.isin(f, all_frames)
    if outside.any():
        raise ValueError(
            f"{owner}: frames to write: frame {int(f[outside][0])} is not a frame of the table"
        )
    return f, np.flatnonzero(np.isin(row_frame, f))


def _take(values: Sequence | None, rows: np.ndarray | None) -> Sequence | None:
    """``values`` at ``rows`` (None: all); None stays None."""
    return values if values is None or rows is None else [values[i] for i in rows.tolist()]


def jrdb_labels_text(labels: LabelTable, box_decimals: int | None = None, frames=None) -> str:
    """The text of a JRDB-Act label file ``{"labels": {"000000.jpg": [...]}}`` (what
    :func:`write_jrdb_labels` writes).

    Args:
        labels: the rows; every frame of ``frames`` gets a key, one per line, its people in
            row order.
        box_decimals: box numbers with this many decimals (``"%.2f"`` for 2); None writes
            the shortest text that reads back as the same float.
        frames: ``int[F']`` the frames to write, a strictly increasing subset of
            ``labels.frames`` (e.g. the key frames only); None: all of them. A frame's
            line is the same whichever other frames are written.
    """
    b = _number_format(box_decimals)
    keys, rows = _frame_subset("LabelTable", labels.frames, labels.frame, frames)
    fmt = (
        '{"label_id": "pedestrian:%d", "box": [' + ", ".join([b] * 4) + "], "
        '"attributes": {"occlusion": "%s", "truncated": "%s", "no_eval": %s}, '
        '"social_group": {"cluster_ID": %d, "cluster_stat": %d}, "action_label": %s, "social_activity": %s}'
    )
    take = (lambda a: a) if rows is None else (lambda a: a[rows])
    xywh = take(labels.box_xywh)
    m = xywh.shape[0]
    rows_ = zip(
        take(labels.person_id).tolist(),
        xywh[:, 0].tolist(),
        xywh[:, 1].tolist(),
        xywh[:, 2].tolist(),
        xywh[:, 3].tolist(),
        [OCCLUSION_TAGS[c] for c in take(labels.occlusion).tolist()],
        ["true" if t else "false" for t in take(labels.truncated).tolist()],
        ["true" if t else "false" for t in take(labels.no_eval).tolist()],
        take(labels.cluster_id).tolist(),
        take(labels.cluster_stat).tolist(),
        _json_objects(_take(labels.action_label, rows), m),
        _json_objects(_take(labels.social_activity, rows), m),
    )
    entries = [fmt % row for row in rows_]
    return _frames_json("labels", keys, take(labels.frame), entries)


def jrdb_detections_text(
    detections: DetectionTable,
    box_decimals: int | None = None,
    score_decimals: int | None = None,
    frames=None,
) -> str:
    """The text of a JRDB detection file ``{"detections": {"000000.jpg": [...]}}`` (what
    :func:`write_jrdb_detections` writes; arguments as :func:`jrdb_labels_text`,
    ``score_decimals`` for the scores)."""
    b = _number_format(box_decimals)
    keys, rows = _frame_subset("DetectionTable", detections.frames, detections.frame, frames)
    take = (lambda a: a) if rows is None else (lambda a: a[rows])
    fmt = (
        '{"box": ['
        + ", ".join([b] * 4)
        + '], "score": '
        + _number_format(score_decimals)
        + ', "label_id": "person:%d"}'
    )
    xywh = take(detections.box_xywh)
    rows_ = zip(
        xywh[:, 0].tolist(), xywh[:, 1].tolist(), xywh[:, 2].tolist(), xywh[:, 3].tolist(),
        take(detections.score).tolist(), take(detections.track_id).tolist(),
    )  # fmt: skip
    entries = [fmt % row for row in rows_]
    return _frames_json("detections", keys, take(detections.frame), entries)


def _write(path: str | Path, text: str) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, text)


def write_jrdb_labels(
    path: str | Path, labels: LabelTable, box_decimals: int | None = None, frames=None
) -> None:
    """Write a JRDB-Act label file ``{"labels": {"000000.jpg": [...]}}`` atomically.

    Args:
        path: the file (parents are created), e.g. :func:`label_path` of a root.
        labels, box_decimals, frames: as :func:`jrdb_labels_text`.
    """
    _write(path, jrdb_labels_text(labels, box_decimals, frames))


def write_jrdb_detections(
    path: str | Path,
    detections: DetectionTable,
    box_decimals: int | None = None,
    score_decimals: int | None = None,
    frames=None,
) -> None:
    """Write a JRDB detection file ``{"detections": {"000000.jpg": [...]}}`` atomically
    (arguments as :func:`jrdb_detections_text`)."""
    _write(path, jrdb_detections_text(detections, box_decimals, score_decimals, frames))


# ----------------------------------------------------------------------------- columns files
COLUMNS_DIR = "columns"
"""The folder of a split folder (or a root with ``labels/``) that holds the columns files."""
COLUMNS_FORMAT = "groupdet-jrdb-columns"
"""The ``format`` key of every columns file."""
COLUMNS_VERSION = 1
"""The ``version`` key this code writes and reads."""

_COLUMNS_WHAT = f"JRDB columns file (format {COLUMNS_FORMAT!r})"


def columns_path(root: str | Path, sequence: str) -> Path:
    """``root/columns/<sequence>.npz``, the columns file of a sequence."""
    return Path(root) / COLUMNS_DIR / f"{sequence}.npz"


def file_sha256(path: str | Path) -> str:
    """Hex SHA-256 of the bytes of ``path``."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def text_sha256(text: str) -> str:
    """Hex SHA-256 of ``text`` as the writers store it (UTF-8): equal to
    :func:`file_sha256` of the written file."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _fixed_point(values: np.ndarray, decimals: int) -> tuple[np.ndarray, np.ndarray]:
    """The numbers a file with ``decimals`` fixed decimals holds, as integers.

    Returns ``(n int64[...], neg_zero int64[k])``: ``n`` the digits of ``"%.{decimals}f" % v``
    for each ``v`` (so ``n / 10**decimals`` is exactly the float that text reads back
    as), ``neg_zero`` the flat indices whose text is a negative zero (``"-0.00"``)."""
    v = np.asarray(values, np.float64)
    flat = v.reshape(-1)
    s = flat * 10.0**decimals
    if not np.isfinite(s).all() or np.any(np.abs(s) >= 2.0**62):
        raise ValueError(f"columns: numbers must be finite and below {2.0**62 / 10**decimals:g}")
    n = np.rint(s).astype(np.int64)
    # Away from a tie (and below 2**31 scaled) the float product cannot round the wrong
    # way; the few others are read from the text itself.
    unsure = np.flatnonzero((np.abs(s - np.floor(s) - 0.5) < 1e-6) | (np.abs(s) >= 2.0**31))
    if unsure.size:
        fmt = f"%.{decimals}f"
        n[unsure] = [int((fmt % x).replace(".", "")) for x in flat[unsure].tolist()]
    neg_zero = np.flatnonzero((n == 0) & np.signbit(flat))
    return n.reshape(v.shape), neg_zero.astype(np.int64)


def _from_fixed(n: np.ndarray, neg_zero: np.ndarray, decimals: int) -> np.ndarray:
    """Inverse of :func:`_fixed_point`: ``float64`` of the same shape as ``n``."""
    out = np.asarray(n, np.int64) / 10.0**decimals  # correctly rounded: float("123.45") exactly
    out.reshape(-1)[neg_zero] = -0.0
    return out


def _small_int(values: np.ndarray) -> np.ndarray:
    """``values`` in the smallest signed int dtype that holds them (the reader widens)."""
    v = np.asarray(values, np.int64)
    lo, hi = (int(v.min()), int(v.max())) if v.size else (0, 0)
    for dt in (np.int8, np.int16, np.int32):
        info = np.iinfo(dt)
        if info.min <= lo and hi <= info.max:
            return v.astype(dt)
    return v


def _numbers(prefix: str, values: np.ndarray, decimals: int | None) -> dict[str, np.ndarray]:
    """The arrays of a column of numbers: fixed-point digits (``decimals`` an int) or the
    float64 values themselves (None)."""
    if decimals is None:
        return {
            f"{prefix}": np.asarray(values, np.float64),
            f"{prefix}_decimals": np.array(-1, np.int64),
        }
    digits, neg_zero = _fixed_point(values, _check_decimals(decimals))
    return {
        f"{prefix}": _small_int(digits),
        f"{prefix}_neg_zero": neg_zero,
        f"{prefix}_decimals": np.array(decimals, np.int64),
    }


def _check_decimals(decimals: int) -> int:
    _number_format(decimals)  # the same check as the writers'
    return decimals


def _vocabulary(
    mappings: Sequence[Mapping[str, int]] | None, m: int
) -> tuple[np.ndarray, np.ndarray]:
    """``(texts str[V], index int[m])``: the distinct JSON texts of ``mappings`` (as the
    label writer writes them) and each row's."""
    texts = _json_objects(mappings, m)
    vocab: dict[str, int] = {}
    index = np.array([vocab.setdefault(t, len(vocab)) for t in texts], np.int64)
    return np.array(list(vocab) or ["{}"], dtype=str), _small_int(index)


def write_jrdb_columns(
    path: str | Path,
    labels: LabelTable,
    detections: DetectionTable | None = None,
    *,
    box_decimals: int | None = None,
    score_decimals: int | None = None,
    label_sha256: str = "",
    detection_sha256: str = "",
) -> None:
    """Write a columns file: a label table (and a detection table) as a compressed ``.npz``
    of columns, atomically and deterministically (see ``docs/jrdb-act.md``).

    The numbers are those the JSON writers write with the same ``box_decimals`` /
    ``score_decimals`` (fixed-point digits, or the float64 values for None), so
    :func:`read_jrdb_columns` gives back exactly the values that reading those JSON files
    gives. ``label_sha256`` / ``detection_sha256`` are the hex SHA-256 of the JSON files
    the columns stand next to (:func:`text_sha256` of their text; "" for none):
    :func:`load_jrdb` refuses a columns file whose JSON files have other bytes.

    Args:
        path: the file (parents are created), e.g. :func:`columns_path` of a root.
        labels: every frame and row of the sequence's labels.
        detections: the sequence's detections, or None.
    """
    for name, digest in (("label_sha256", label_sha256), ("detection_sha256", detection_sha256)):
        if not (isinstance(digest, str) and re.fullmatch(r"(|[0-9a-f]{64})", digest)):
            raise ValueError(f"{name}: expected a hex SHA-256 or '', got {digest!r}")
    action, action_index = _vocabulary(labels.action_label, len(labels))
    activity, activity_index = _vocabulary(labels.social_activity, len(labels))
    arrays: dict[str, np.ndarray] = {
        "format": np.array(COLUMNS_FORMAT),
        "version": np.array(COLUMNS_VERSION, np.int64),
        "label_sha256": np.array(label_sha256),
        "detection_sha256": np.array(detection_sha256),
        "frames": _small_int(labels.frames),
        "count": _small_int(
            np.searchsorted(labels.frame, labels.frames, "right")
            - np.searchsorted(labels.frame, labels.frames, "left")
        ),
        "person_id": _small_int(labels.person_id),
        **_numbers("box", labels.box_xywh, box_decimals),
        "occlusion": labels.occlusion,
        "truncated": labels.truncated,
        "no_eval": labels.no_eval,
        "cluster_id": _small_int(labels.cluster_id),
        "cluster_stat": _small_int(labels.cluster_stat),
        "action_label": action,
        "action_index": action_index,
        "social_activity": activity,
        "social_activity_index": activity_index,
        "has_detections": np.array(detections is not None),
    }
    if detections is not None:
        d = detections
        arrays.update({
            "det_frames": _small_int(d.frames),
            "det_count": _small_int(np.searchsorted(d.frame, d.frames, "right") - np.searchsorted(d.frame, d.frames, "left")),
            "det_track_id": _small_int(d.track_id),
            **_numbers("det_box", d.box_xywh, box_decimals),
            **_numbers("det_score", d.score, score_decimals),
        })  # fmt: skip
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_npz(path, arrays)


@dataclass(frozen=True, eq=False)
class JRDBColumns:
    """The content of a columns file (:func:`read_jrdb_columns`).

    Attributes:
        labels: the label table, every frame.
        detections: the detection table, or None (written without).
        label_sha256: hex SHA-256 of the label JSON file written with it ("" none).
        detection_sha256: hex SHA-256 of the detection JSON file written with it ("" none).
    """

    labels: LabelTable
    detections: DetectionTable | None
    label_sha256: str
    detection_sha256: str


class _ColumnsReader:
    """Checked access to the arrays of one columns file: errors name the file and key."""

    def __init__(self, path: Path, arrays: dict[str, np.ndarray]):
        self.path, self.arrays = path, arrays

    def error(self, key: str, expected: str, got) -> DataError:
        return DataError(f"{self.path}: key {key!r}: expected {expected}, got {got}")

    def get(self, key: str, kind: str, shape: tuple) -> np.ndarray:
        """The array ``key`` of dtype kind ``kind`` (``"i"`` int, ``"b"`` bool, ``"f"``
        float, ``"U"`` str) and ``shape`` (None entries: any length)."""
        if key not in self.arrays:
            raise DataError(
                f"{self.path}: key {key!r} missing (a {_COLUMNS_WHAT} of version {COLUMNS_VERSION})"
            )
        a = self.arrays[key]
        if (
            a.dtype.kind != kind
            or a.ndim != len(shape)
            or any(w is not None and w != g for w, g in zip(shape, a.shape))
        ):
            want = (
                _KIND_NAMES[kind]
                + "["
                + ", ".join("*" if w is None else str(w) for w in shape)
                + "]"
            )
            raise self.error(key, want, f"{a.dtype}{list(a.shape)}")
        return a

    def scalar(self, key: str, kind: str):
        return self.get(key, kind, ()).item()

    def numbers(self, prefix: str, shape: tuple) -> np.ndarray:
        decimals = int(self.scalar(f"{prefix}_decimals", "i"))
        if decimals < 0:
            return self.get(prefix, "f", shape).astype(np.float64)
        digits = self.get(prefix, "i", shape)
        neg_zero = self.get(f"{prefix}_neg_zero", "i", (None,))
        if neg_zero.size and (neg_zero.min() < 0 or neg_zero.max() >= digits.size):
            raise self.error(
                f"{prefix}_neg_zero", f"indices into {prefix}", "an index out of range"
            )
        return _from_fixed(digits, neg_zero, decimals)

    def rows(self, frames_key: str, count_key: str) -> tuple[np.ndarray, np.ndarray]:
        """``(frames int64[F], frame int64[m])`` from the per-frame row counts."""
        frames = self.get(frames_key, "i", (None,)).astype(np.int64)
        count = self.get(count_key, "i", (frames.size,)).astype(np.int64)
        if (count < 0).any():
            raise self.error(count_key, "row counts >= 0", int(count.min()))
        return frames, np.repeat(frames, count)


_KIND_NAMES = {"i": "int", "b": "bool", "f": "float", "U": "str"}
_COLUMNS_HEADER = ("format", "version", "label_sha256", "detection_sha256", "has_detections")


def _columns_reader(
    path: Path, header_only: bool = False, keys: tuple[str, ...] | None = None
) -> _ColumnsReader:
    """The arrays of a columns file (only its header keys with ``header_only``, only
    ``keys`` if given), its format and version checked."""
    r = _ColumnsReader(
        path, read_npz(path, _COLUMNS_WHAT, _COLUMNS_HEADER if header_only else keys)
    )
    fmt = r.arrays.get("format")
    if fmt is None or fmt.shape != () or str(fmt) != COLUMNS_FORMAT:
        got = "no 'format' key" if fmt is None else f"format {str(fmt)!r}"
        raise DataError(
            f"{path}: key 'format': expected {COLUMNS_FORMAT!r} (a JRDB columns file), got {got}"
        )
    version = int(r.scalar("version", "i"))
    if version != COLUMNS_VERSION:
        raise DataError(
            f"{path}: key 'version': this groupdet reads columns files of version {COLUMNS_VERSION}, got {version}"
        )
    return r


def read_jrdb_columns(path: str | Path) -> JRDBColumns:
    """Read a columns file written by :func:`write_jrdb_columns`.

    Raises:
        DataError: the file is missing, not a ``.npz`` archive, not a columns file, of
            another version, or its arrays are malformed or do not fit together (the
            message names the file and the key).
    """
    path = Path(path)
    r = _columns_reader(path)
    frames, frame = r.rows("frames", "count")
    m = frame.size
    action, activity = r.get("action_label", "U", (None,)), r.get("social_activity", "U", (None,))
    action_index = r.get("action_index", "i", (m,))
    activity_index = r.get("social_activity_index", "i", (m,))
    try:
        action_maps = [json.loads(t) for t in action.tolist()]
        activity_maps = [json.loads(t) for t in activity.tolist()]
        for key, idx, vocab in (
            ("action_index", action_index, action_maps),
            ("social_activity_index", activity_index, activity_maps),
        ):
            if idx.size and (idx.min() < 0 or idx.max() >= len(vocab)):
                raise r.error(key, f"indices into its {len(vocab)} texts", "an index out of range")
        labels = LabelTable(
            frames=frames,
            frame=frame,
            person_id=r.get("person_id", "i", (m,)),
            box_xywh=r.numbers("box", (m, 4)),
            occlusion=r.get("occlusion", "i", (m,)),
            truncated=r.get("truncated", "b", (m,)),
            no_eval=r.get("no_eval", "b", (m,)),
            cluster_id=r.get("cluster_id", "i", (m,)),
            cluster_stat=r.get("cluster_stat", "i", (m,)),
            action_label=[action_maps[i] for i in action_index.tolist()],
            social_activity=[activity_maps[i] for i in activity_index.tolist()],
        )
        detections = None
        if bool(r.scalar("has_detections", "b")):
            dframes, dframe = r.rows("det_frames", "det_count")
            k = dframe.size
            detections = DetectionTable(
                frames=dframes,
                frame=dframe,
                track_id=r.get("det_track_id", "i", (k,)),
                box_xywh=r.numbers("det_box", (k, 4)),
                score=r.numbers("det_score", (k,)),
            )
    except json.JSONDecodeError as exc:
        raise DataError(
            f"{path}: action_label / social_activity: invalid JSON text ({exc})"
        ) from None
    except ValueError as exc:  # a table's own checks (frame order, duplicate ids, ...)
        raise DataError(f"{path}: {exc}") from None
    return JRDBColumns(
        labels,
        detections,
        str(r.scalar("label_sha256", "U")),
        str(r.scalar("detection_sha256", "U")),
    )


_ROWS_KEYS = (
    "format",
    "version",
    "frames",
    "count",
    "person_id",
    "box",
    "box_neg_zero",
    "box_decimals",
    "no_eval",
    "cluster_id",
    "cluster_stat",
    "has_detections",
)
_DET_ROWS_KEYS = (
    "det_frames",
    "det_count",
    "det_track_id",
    "det_box",
    "det_box_neg_zero",
    "det_box_decimals",
    "det_score",
    "det_score_neg_zero",
    "det_score_decimals",
)


def _read_columns_rows(path: Path, detections: bool) -> tuple[BoxRows, BoxRows | None, int]:
    """What the windows need of a columns file, without building its tables: ``(label
    rows, detection rows or None, last frame)``. Only those columns are decompressed;
    their shapes and dtypes are checked (ids unique per frame: by :func:`window_samples`)."""
    r = _columns_reader(path, keys=_ROWS_KEYS + (_DET_ROWS_KEYS if detections else ()))
    frames, frame = r.rows("frames", "count")
    m = frame.size
    labels = BoxRows(
        frame=frame,
        ids=r.get("person_id", "i", (m,)),
        boxes=_xyxy(r.numbers("box", (m, 4))),
        groups=r.get("cluster_id", "i", (m,)),
        no_eval=r.get("no_eval", "b", (m,)),
        cluster_stat=r.get("cluster_stat", "i", (m,)),
    )
    dets = None
    if detections:
        if not bool(r.scalar("has_detections", "b")):
            raise DataError(f"{path}: holds no detections (key 'has_detections' false)")
        _, dframe = r.rows("det_frames", "det_count")
        k = dframe.size
        score = r.numbers("det_score", (k,))
        if not ((score >= 0) & (score <= 1)).all():
            raise r.error(
                "det_score", "scores in [0, 1]", float(score[~((score >= 0) & (score <= 1))][0])
            )
        dets = BoxRows(
            frame=dframe,
            ids=r.get("det_track_id", "i", (k,)),
            boxes=_xyxy(r.numbers("det_box", (k, 4))),
            scores=score,
        )
    for rows, key in ((labels, "box"), (dets, "det_box")):
        if rows is not None and not np.isfinite(rows.boxes).all():
            raise r.error(key, "finite numbers", "a non-finite box")
    return labels, dets, int(frames[-1]) if frames.size else -1


def label_path(root: str | Path, sequence: str, layout: str = "labels_2d_stitched") -> Path:
    """``root/labels/<layout>/<sequence>.json``; ``layout`` is ``"labels_2d_stitched"`` or
    ``"labels_2d_activity_social_stitched"``."""
    if f"labels/{layout}" not in LABEL_DIRS:
        raise ValueError(
            f"layout: expected one of {[d.split('/')[1] for d in LABEL_DIRS]}, got {layout!r}"
        )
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
    if not isinstance(listed, list) or not all(
        isinstance(e, dict) and isinstance(e.get("name"), str) for e in listed
    ):
        raise DataError(f'{path}: sequences: expected a list of {{"name": ...}} entries')
    have = {
        name
        for d in ([root] if (root / "labels").is_dir() else [root / n for n in SPLIT_DIRS.values()])
        if d.is_dir()
        for name in _label_files(d)
    }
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
        raise DataError(
            f"{root}: no label files (expected <sequence>.json in {' or '.join(LABEL_DIRS)})"
        )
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
        image_size=image_size, wrap=wrap, units="pixels", fps=fps, source=source, sequence=sequence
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
            # files and AP use them (groupdet.datasets.toolkit).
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


def _keyframe_json_root(root: Path) -> bool:
    """Whether ``root/manifest.json`` (``simcrowd generate``'s) lists the ``jrdb-keyframes``
    format: its JSON files hold the key frames only, every frame is in the columns files."""
    path = root / "manifest.json"
    if not path.is_file():
        return False
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DataError(f"{path}: not valid JSON ({exc})") from None
    formats = manifest.get("formats") if isinstance(manifest, dict) else None
    return isinstance(formats, list) and "jrdb-keyframes" in formats


@dataclass(frozen=True)
class _SequenceSource:
    """Where one sequence's boxes come from: its columns file (checked to match its JSON
    files) or its JSON files."""

    name: str
    label_json: Path
    columns: Path | None
    detection_json: Path | None
    columns_have_detections: bool = False  # the columns file's 'has_detections'

    def read(self, box_source: str) -> tuple[BoxRows, BoxRows | None, int]:
        """``(label rows, detection rows or None, last frame)``."""
        want_det = box_source == "detections"
        if self.columns is not None:
            has_det = self.columns_have_detections
            labels, detections, last = _read_columns_rows(self.columns, want_det and has_det)
            if want_det and not has_det:
                detections = _detection_rows(read_jrdb_detections(self.detection_json))
            return labels, detections, last
        labels = read_jrdb_labels(self.label_json)
        detections = (
            _detection_rows(read_jrdb_detections(self.detection_json)) if want_det else None
        )
        return _label_rows(labels), detections, max(labels, default=-1)


def _sources(
    root: str | Path, sequences: list[tuple[str, Path, Path]], box_source: str
) -> list[_SequenceSource]:
    """Each sequence's :class:`_SequenceSource`. A columns file next to the JSON files
    (``<split folder>/columns/<seq>.npz``) is read instead of them when the SHA-256 it
    stores of the label file (and, for ``box_source="detections"``, of the detection file)
    matches the file's bytes; a mismatch is an error, as are a missing detection file that
    is needed and a missing columns file where the root's ``manifest.json`` lists the
    ``jrdb-keyframes`` format (JSON of the key frames only)."""
    out = []
    keyframes_only = _keyframe_json_root(Path(root))
    for name, lpath, d in sequences:
        cpath = columns_path(d, name)
        det_candidates = [detection_path(d, name), detection_path(root, name)]
        det_hits = [c for c in det_candidates if c.is_file()]
        det_json = det_hits[0] if det_hits else None
        if not cpath.is_file():
            if keyframes_only:
                raise DataError(
                    f"{cpath}: columns file not found: {Path(root) / 'manifest.json'} says the JSON files hold the key frames "
                    f"only (--formats jrdb-keyframes), and the windows need every frame, which {cpath.name} holds; "
                    "regenerate the sequence (simcrowd generate resumes an interrupted run)"
                )
            if box_source == "detections" and det_json is None:
                raise DataError(
                    f"{det_candidates[0]}: detection file not found (needed for box_source='detections')"
                )
            out.append(_SequenceSource(name, lpath, None, det_json))
            continue
        head = _columns_reader(cpath, header_only=True)
        checks = [("label_sha256", lpath)]
        has_det = bool(head.scalar("has_detections", "b"))
        if box_source == "detections":
            if not has_det and det_json is None:
                raise DataError(
                    f"{det_candidates[0]}: detection file not found (needed for box_source='detections'; "
                    f"the columns file {cpath} holds no detections)"
                )
            if det_json is not None:
                checks.append(("detection_sha256", det_json))
        for key, json_path in checks:
            stored = str(head.scalar(key, "U"))
            if stored != file_sha256(json_path):
                raise DataError(
                    f"{cpath}: does not match {json_path} (the SHA-256 of that file differs from the one the columns file "
                    f"was written with{'' if stored else ' (none)'}: one of them was changed or replaced); regenerate the "
                    "sequence, or, if the JSON file holds every frame, delete the columns file to read the JSON"
                )
        out.append(_SequenceSource(name, lpath, cpath, det_json, has_det))
    return out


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
    if max_cluster_stat is not None and (
        isinstance(max_cluster_stat, bool) or not isinstance(max_cluster_stat, int)
    ):
        raise ValueError(f"max_cluster_stat: expected an int or None, got {max_cluster_stat!r}")
    sources = _sources(
        root, jrdb_sequences(root, split), box_source
    )  # every file checked before any is read
    iterator = sources
    if progress:
        from tqdm.auto import tqdm

        iterator = tqdm(sources, desc="jrdb", unit="seq", disable=None)
    samples: list[Sample] = []
    for src in iterator:
        labels, detections, last_frame = src.read(box_source)
        try:
            samples += window_samples(
                src.name,
                labels,
                detections,
                last_frame=last_frame,
                box_source=box_source,
                max_cluster_stat=max_cluster_stat,
                window_frames=window_frames,
                stride=stride,
                key_every=key_every,
            )
        except (
            ValueError
        ) as exc:  # rows a columns file should not have (the JSON reader catches them itself)
            raise DataError(f"{src.columns or src.label_json}: {exc}") from None
    return samples
