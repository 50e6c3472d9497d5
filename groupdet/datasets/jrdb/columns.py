"""Columns files (``columns/<seq>.npz``): every frame of a sequence's labels and detections
as compact columns, with the SHA-256 of the JSON files they match."""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import DataError
from ..windows import read_npz, write_npz
from .labels import DetectionTable, LabelTable
from .windows import BoxRows, _xyxy
from .writer import _json_objects, _number_format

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
