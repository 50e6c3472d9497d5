"""JRDB-Act: label and detection files of the stitched panorama, as detector windows.

Layout (``/work/shared/docs/jrdb-act.md``): a dataset root holds
``train_dataset_with_activity/`` (train and val sequences) and ``test_dataset_without_labels/``
(test sequences); each of these holds, per sequence,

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

Windows (as in the paper): key frames every ``key_every`` = 15 frames from frame 15 up to the
last frame of the label file; a window has the ``window_frames`` = 16 frames
``k - 30, k - 28, ..., k`` (``stride`` = 2); frames before 0 are part of ``frames`` but
nobody is present there. The panorama is 3760 x 480 pixels, wraps around in x, 15 fps.

Ground truth of a key frame: the people with ``no_eval`` false, a box fully inside the image
(``x >= 0, x + w <= 3760, y >= 0, y + h <= 480, w > 0, h > 0``) and, if ``max_cluster_stat``
is set, ``cluster_stat <= max_cluster_stat`` (the authors' code drops value 3, i.e.
``max_cluster_stat=2``; the toolkit calls values > 2 difficult; default ``None`` keeps all).
Their groups are their ``social_group.cluster_ID`` at the key frame.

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
box keeps its true extent. Files in the toolkit format must clip such boxes (jrdb-act.md).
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
from ..tracks import TrackWindow
from ..tracks import BOX_SOURCES, KeyFrameBoxes, Sample

__all__ = [
    "IMAGE_SIZE",
    "FPS",
    "OCCLUSIONS",
    "TRAIN_SEQUENCES",
    "VAL_SEQUENCES",
    "TEST_SEQUENCES",
    "SPLITS",
    "LABEL_DIRS",
    "DETECTION_DIR",
    "JRDBPerson",
    "JRDBDetection",
    "read_jrdb_labels",
    "read_jrdb_detections",
    "write_jrdb_labels",
    "write_jrdb_detections",
    "label_path",
    "detection_path",
    "jrdb_sequences",
    "load_jrdb",
    "frame_name",
]

IMAGE_SIZE = (3760, 480)
"""(width, height) of the stitched 360-degree panorama, pixels."""
FPS = 15.0
"""Frame rate of JRDB sequences, frames per second."""
OCCLUSIONS = ("Fully_visible", "Mostly_visible", "Severely_occluded", "Fully_occluded")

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
_SPLIT_DIR = {"train": "train_dataset_with_activity", "val": "train_dataset_with_activity", "test": "test_dataset_without_labels"}

LABEL_DIRS = ("labels/labels_2d_activity_social_stitched", "labels/labels_2d_stitched")
"""Label folders under a split folder, in order of preference."""
DETECTION_DIR = "detections/detections_2d_stitched"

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
        occlusion: one of :data:`OCCLUSIONS`.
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

    def inside_image(self, image_size: tuple[float, float] = IMAGE_SIZE) -> bool:
        """Whether the box lies fully inside the panorama with positive size (the GT filter)."""
        x, y, w, h = self.box_xywh
        return w > 0 and h > 0 and x >= 0 and y >= 0 and x + w <= image_size[0] and y + h <= image_size[1]

    def to_json(self) -> dict:
        """The person as a label-file entry (the JSON layout of jrdb-act.md)."""
        return {
            "label_id": f"pedestrian:{int(self.label_id)}",
            "box": [float(v) for v in self.box_xywh],
            "attributes": {
                "occlusion": self.occlusion,
                "truncated": "true" if self.truncated else "false",
                "no_eval": bool(self.no_eval),
            },
            "social_group": {"cluster_ID": int(self.cluster_id), "cluster_stat": int(self.cluster_stat)},
            "action_label": {str(k): int(v) for k, v in self.action_label.items()},
            "social_activity": {str(k): int(v) for k, v in self.social_activity.items()},
        }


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

    def to_json(self) -> dict:
        return {"box": [float(v) for v in self.box_xywh], "score": float(self.score), "label_id": f"person:{int(self.label_id)}"}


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
        raise entry.error("attributes.occlusion", f"one of {OCCLUSIONS}", occlusion)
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
def _atomic_write_json(path: Path, doc: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(doc, allow_nan=False))


def _frames_doc(path: Path, frames: Mapping[int, Sequence], record_type, parse, top_key: str) -> dict:
    doc: dict[str, list] = {}
    for frame in sorted(frames):
        if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)) or frame < 0:
            raise ValueError(f"{path}: frame keys must be non-negative ints, got {frame!r}")
        key = frame_name(frame)
        items = []
        for index, item in enumerate(frames[frame]):
            if isinstance(item, record_type):
                raw = item.to_json()
            elif isinstance(item, dict):
                raw = item
            else:
                raise ValueError(f"{path}: frame {key}, entry {index}: expected a {record_type.__name__} or a dict, got {type(item).__name__}")
            parse(_Entry(path, key, index), raw)  # validate what is written
            items.append(raw)
        doc[key] = items
    return {top_key: doc}


def write_jrdb_labels(path: str | Path, frames: Mapping[int, Sequence[JRDBPerson | dict]]) -> None:
    """Write a JRDB-Act label file ``{"labels": {"000000.jpg": [...]}}`` atomically.

    Args:
        path: the file (parents are created), e.g. :func:`label_path` of a root.
        frames: frame index -> people, as :class:`JRDBPerson` records or entry dicts in the
            file layout (validated like the reader does). Frames are written in order.
    """
    path = Path(path)
    _atomic_write_json(path, _frames_doc(path, frames, JRDBPerson, _parse_person, "labels"))


def write_jrdb_detections(path: str | Path, frames: Mapping[int, Sequence[JRDBDetection | dict]]) -> None:
    """Write a JRDB detection file ``{"detections": {"000000.jpg": [...]}}`` atomically
    (arguments as :func:`write_jrdb_labels`, with :class:`JRDBDetection` records)."""
    path = Path(path)
    _atomic_write_json(path, _frames_doc(path, frames, JRDBDetection, _parse_detection, "detections"))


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
        names = sorted({_SPLIT_DIR[split]} if split != "all" else set(_SPLIT_DIR.values()))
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
class _Frame:
    """One frame's boxes as arrays sorted by track id."""

    __slots__ = ("ids", "boxes", "scores")

    def __init__(self, ids: np.ndarray, boxes_xywh: np.ndarray, scores: np.ndarray):
        order = np.argsort(ids, kind="stable")
        self.ids = ids[order]
        b = boxes_xywh[order]
        self.boxes = np.concatenate([b[:, :2], b[:, :2] + b[:, 2:]], axis=1).astype(np.float32)
        self.scores = scores[order].astype(np.float32)


def _frame_arrays(records: Sequence[JRDBPerson | JRDBDetection]) -> _Frame:
    """Arrays of a frame's valid boxes (positive width and height)."""
    keep = [r for r in records if r.box_xywh[2] > 0 and r.box_xywh[3] > 0]
    ids = np.array([r.label_id for r in keep], np.int64)
    boxes = np.array([r.box_xywh for r in keep], np.float64).reshape(-1, 4)
    scores = np.array([getattr(r, "score", 1.0) for r in keep], np.float32)
    return _Frame(ids, boxes, scores)


def _gt_people(people: Sequence[JRDBPerson], max_cluster_stat: int | None) -> list[JRDBPerson]:
    return [
        p
        for p in people
        if not p.no_eval and p.inside_image() and (max_cluster_stat is None or p.cluster_stat <= max_cluster_stat)
    ]


def _canonical(values: Sequence[int]) -> np.ndarray:
    """Relabel arbitrary ints as 0, 1, ... in order of first appearance: ``int64[n]``."""
    seen: dict[int, int] = {}
    return np.array([seen.setdefault(int(v), len(seen)) for v in values], np.int64)


def _track_window(
    nodes: np.ndarray, frames: np.ndarray, table: dict[int, _Frame], groups, sequence: str
) -> TrackWindow:
    n, T = nodes.shape[0], frames.shape[0]
    boxes = np.full((n, T, 4), np.nan, np.float32)
    scores = np.full((n, T), np.nan, np.float32)
    present = np.zeros((n, T), bool)
    if n:
        for t, f in enumerate(frames.tolist()):
            fr = table.get(f)
            if fr is None or fr.ids.size == 0:
                continue
            pos = np.searchsorted(fr.ids, nodes)
            pos_c = np.minimum(pos, fr.ids.size - 1)
            hit = fr.ids[pos_c] == nodes
            boxes[hit, t] = fr.boxes[pos_c[hit]]
            scores[hit, t] = fr.scores[pos_c[hit]]
            present[hit, t] = True
    return TrackWindow(
        boxes=boxes,
        present=present,
        person_ids=nodes,
        frames=frames,
        groups=groups,
        scores=scores,
        image_size=IMAGE_SIZE,
        wrap=True,
        units="pixels",
        fps=FPS,
        source="jrdb",
        sequence=sequence,
    )


def load_jrdb(
    root: str | Path,
    split: str = "all",
    box_source: str = "gt",
    max_cluster_stat: int | None = None,
    window_frames: int = 16,
    stride: int = 2,
    key_every: int = 15,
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
        Samples sorted by (sequence, key frame): ``window`` ``pixels`` on the 3760 x 480
        panorama with ``wrap=True``, ``fps`` 15, ``source="jrdb"``; ``gt`` the filtered
        ground-truth boxes of the key frame (xyxy pixels, groups from ``cluster_ID``, scores 1).
    """
    if box_source not in BOX_SOURCES:
        raise ValueError(f"box_source: expected one of {BOX_SOURCES}, got {box_source!r}")
    for name, v in (("window_frames", window_frames), ("stride", stride), ("key_every", key_every)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"{name}: expected a positive int, got {v!r}")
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
    offsets = stride * np.arange(-(window_frames - 1), 1, dtype=np.int64)
    samples: list[Sample] = []
    for name, lpath, d in iterator:
        labels = read_jrdb_labels(lpath)
        if box_source == "detections":
            dets = read_jrdb_detections(det_files[name])
            table = {f: _frame_arrays(recs) for f, recs in dets.items()}
        else:
            table = {f: _frame_arrays(recs) for f, recs in labels.items()}
        last = max(labels, default=-1)
        for k in range(key_every, last + 1, key_every):
            gt_people = _gt_people(labels.get(k, []), max_cluster_stat)
            gt_ids = np.array([p.label_id for p in gt_people], np.int64)
            gt_groups = _canonical([p.cluster_id for p in gt_people])
            gt_boxes = np.array([p.box_xywh for p in gt_people], np.float64).reshape(-1, 4)
            gt_boxes = np.concatenate([gt_boxes[:, :2], gt_boxes[:, :2] + gt_boxes[:, 2:]], axis=1)
            if box_source == "gt":
                order = np.argsort(gt_ids, kind="stable")
                gt_boxes, gt_groups, gt_ids = gt_boxes[order], _canonical(gt_groups[order]), gt_ids[order]
                window = _track_window(gt_ids, k + offsets, table, gt_groups, name)
            else:
                key = table.get(k)
                nodes = key.ids if key is not None else np.zeros(0, np.int64)
                window = _track_window(nodes, k + offsets, table, None, name)
            gt = KeyFrameBoxes(
                sequence=name,
                key_frame=k,
                boxes=gt_boxes,
                groups=gt_groups,
                scores=np.ones(len(gt_people), np.float32),
                person_ids=gt_ids,
            )
            samples.append(Sample(window=window, gt=gt))
    return samples
