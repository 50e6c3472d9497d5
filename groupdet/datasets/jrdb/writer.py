"""The writer of JRDB-Act label and detection files: the exact text of a table, written
atomically."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ...fileio import atomic_write_text
from .files import OCCLUSION_TAGS, frame_name
from .labels import DetectionTable, LabelTable, _column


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
