"""JRDB-Act's label and detection records: the reader of their JSON files and the column
tables (:class:`LabelTable`, :class:`DetectionTable`) the writers and the columns files hold."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import DataError
from .files import _FRAME_KEY, _LABEL_ID, OCCLUSION_TAGS, frame_name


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
