"""The JRDB toolkit's social-grouping exchange files, ``gt_group.txt`` and ``det_group.txt``.

One row per box, 9 space-separated columns::

    seq_id keyframe x1 y1 x2 y2 group_id action_id score

- ``seq_id``: index of the sequence in the **sorted** list of the split's sequence names.
- ``keyframe``: frame index of the key frame (15, 30, 45, ...).
- ``x1 y1 x2 y2``: the box in pixels of the stitched panorama.
- ``group_id``: group id, unique per group within a key frame; written > 0.
- ``action_id``: unused by the grouping tasks; written as 1, the "don't care" value of the
  toolkit's own GT conversion script (its README asks for values > 0).
- ``score``: in GT the difficulty (written 0: not difficult), in detections the box
  confidence.

:func:`write_toolkit_files` writes both files atomically; :func:`read_toolkit_file` reads
either back into :class:`~groupdet.tracks.KeyFrameBoxes` records and reports
malformed input as :class:`~groupdet.errors.DataError` naming the file, the line and the
column.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from ..errors import DataError
from ..fileio import atomic_write_text
from ..params import Options, check_value
from ..tracks import KeyFrameBoxes, TrackWindow

__all__ = ["COLUMNS", "GT_FILE", "DET_FILE", "ACTION_ID", "write_toolkit_files", "read_toolkit_file", "format_rows", "FILE_KIND", "panorama_width"]

COLUMNS = ("seq_id", "keyframe", "x1", "y1", "x2", "y2", "group_id", "action_id", "score")
GT_FILE = "gt_group.txt"
DET_FILE = "det_group.txt"
ACTION_ID = 1
"""The ``action_id`` written in every row (ignored by the grouping tasks)."""
_INT_COLUMNS = {0, 1, 6, 7}
#: The two kinds of toolkit file: ``"gt"`` (last column the difficulty) or ``"det"`` (the score).
FILE_KIND = Options("gt", "det")


def panorama_width(windows: Iterable[TrackWindow]) -> float | None:
    """The image width in pixels of the first wrapping (360-degree) window, None if no
    window wraps: the ``image_width`` that :func:`write_toolkit_files` clips x to."""
    for w in windows:
        if w.wrap:
            return w.image_size[0]
    return None


def _num(value: float) -> str:
    """Shortest text that reads back as the same float32."""
    return np.format_float_positional(np.float32(value), unique=True, trim="-")


def format_rows(
    frames: Sequence[KeyFrameBoxes], seq_ids: dict[str, int], kind: str, image_width: float | None = None
) -> list[str]:
    """The toolkit rows (without newline) of ``frames``, sorted by ``(seq_id, keyframe)``,
    boxes in their input order.

    Args:
        frames: key frames; ``boxes`` ``float32[m, 4]`` xyxy pixels, ``groups`` ``int64[m]``
            non-negative (written as ``group + 1``, so > 0).
        seq_ids: sequence name -> toolkit ``seq_id``.
        kind: ``"gt"`` (last column 0, the difficulty) or ``"det"`` (last column the score).
        image_width: if given, x is clipped to ``[0, image_width]`` (a box across the
            panorama seam keeps its part inside the image). Rows with ``x2 <= x1`` or
            ``y2 <= y1`` (after clipping) are left out, as the evaluator would drop them.
    """
    check_value(kind, [FILE_KIND], "kind")
    keyed = []
    for frame in frames:
        if frame.sequence not in seq_ids:
            raise DataError(f"{kind}: sequence {frame.sequence!r} is not in the sequence list")
        keyed.append(((seq_ids[frame.sequence], frame.key_frame), frame))
    keyed.sort(key=lambda kv: kv[0])
    rows: list[str] = []
    for (sid, kf), frame in keyed:
        boxes = frame.boxes.astype(np.float64)
        if image_width is not None:
            boxes[:, [0, 2]] = np.clip(boxes[:, [0, 2]], 0.0, float(image_width))
        if frame.groups.size and int(frame.groups.min()) < 0:
            raise DataError(f"{kind}: key frame {frame.key}: group ids must be non-negative")
        if kind == "det" and not np.all(np.isfinite(frame.scores)):
            raise DataError(f"det: key frame {frame.key}: scores must be finite")
        keep = (boxes[:, 2] > boxes[:, 0]) & (boxes[:, 3] > boxes[:, 1])
        for i in np.nonzero(keep)[0]:
            x1, y1, x2, y2 = boxes[i]
            last = _num(frame.scores[i]) if kind == "det" else "0"
            rows.append(
                f"{sid} {kf} {_num(x1)} {_num(y1)} {_num(x2)} {_num(y2)} {int(frame.groups[i]) + 1} {ACTION_ID} {last}"
            )
    return rows


def write_toolkit_files(
    out_dir: str | os.PathLike,
    gt: Sequence[KeyFrameBoxes],
    det: Sequence[KeyFrameBoxes],
    sequences: Sequence[str] | None = None,
    image_width: float | None = None,
) -> tuple[Path, Path]:
    """Write ``gt_group.txt`` and ``det_group.txt`` into ``out_dir`` (created if missing).

    Args:
        out_dir: output folder.
        gt: ground-truth key frames (pixels).
        det: predicted key frames (pixels), scores = box confidences.
        sequences: the split's sequence names; ``seq_id`` is the index in their sorted
            list. Default: the sorted names that occur in ``gt`` and ``det``.
        image_width: panorama width in pixels (3760 for JRDB) to clip x to, or None.

    Returns:
        The paths of the GT and the detection file. Each is written to a temporary file
        and renamed, so a failure leaves no partial file.
    """
    names = sorted(set(sequences) if sequences is not None else {f.sequence for f in (*gt, *det)})
    seq_ids = {name: i for i, name in enumerate(names)}
    gt_rows = format_rows(gt, seq_ids, "gt", image_width)
    det_rows = format_rows(det, seq_ids, "det", image_width)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    gt_path = out / GT_FILE
    det_path = out / DET_FILE
    atomic_write_text(gt_path, "".join(r + "\n" for r in gt_rows))
    atomic_write_text(det_path, "".join(r + "\n" for r in det_rows))
    return gt_path, det_path


def read_toolkit_file(path: str | os.PathLike, kind: str = "gt") -> list[KeyFrameBoxes]:
    """Read a toolkit file into one :class:`KeyFrameBoxes` per ``(seq_id, keyframe)``.

    Args:
        path: ``gt_group.txt`` or ``det_group.txt``.
        kind: ``"gt"`` (scores set to 1; the difficulty column is checked but not kept) or
            ``"det"`` (scores = the last column).

    Returns:
        Key frames in order of first appearance, rows in file order; ``sequence`` is
        ``str(seq_id)``, ``groups`` the file's group ids, ``person_ids`` -1. All rows are
        kept (degenerate boxes included: :func:`groupdet.metrics.jrdb_group_ap` drops them).

    Raises:
        DataError: empty file, wrong column count, a non-numeric or non-finite value, a
            non-integer id, or a negative ``seq_id``/``keyframe``/``group_id``; the message
            names the file, the line, the column and what was expected.
    """
    check_value(kind, [FILE_KIND], "kind")
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise DataError(f"{path}: not a text file ({exc.reason} at byte {exc.start})") from None
    frames: dict[tuple[int, int], list[tuple[float, float, float, float, int, float]]] = {}
    rows = 0
    for lineno, line in enumerate(text.splitlines(), start=1):
        tokens = line.split()
        if not tokens:
            continue
        if len(tokens) != len(COLUMNS):
            raise DataError(
                f"{path}: line {lineno}: expected {len(COLUMNS)} space-separated columns "
                f"({' '.join(COLUMNS)}), got {len(tokens)}"
            )
        values: list[float | int] = []
        for col, (name, tok) in enumerate(zip(COLUMNS, tokens)):
            where = f"{path}: line {lineno}, column {col + 1} ({name})"
            if col in _INT_COLUMNS:
                try:
                    v = int(tok)
                except ValueError:
                    raise DataError(f"{where}: expected an integer, got {tok!r}") from None
                if col != 7 and v < 0:
                    raise DataError(f"{where}: expected a non-negative integer, got {tok!r}")
            else:
                try:
                    v = float(tok)
                except ValueError:
                    raise DataError(f"{where}: expected a number, got {tok!r}") from None
                if not math.isfinite(v):
                    raise DataError(f"{where}: expected a finite number, got {tok!r}")
            values.append(v)
        sid, kf, x1, y1, x2, y2, gid, _action, last = values
        frames.setdefault((int(sid), int(kf)), []).append((x1, y1, x2, y2, int(gid), float(last)))
        rows += 1
    if rows == 0:
        raise DataError(f"{path}: empty file, expected rows of {len(COLUMNS)} space-separated columns ({' '.join(COLUMNS)})")
    out: list[KeyFrameBoxes] = []
    for (sid, kf), entries in frames.items():
        arr = np.asarray([e[:4] for e in entries], np.float32)
        groups = np.asarray([e[4] for e in entries], np.int64)
        scores = np.asarray([e[5] for e in entries], np.float32) if kind == "det" else np.ones(len(entries), np.float32)
        out.append(
            KeyFrameBoxes(
                sequence=str(sid),
                key_frame=kf,
                boxes=arr,
                groups=groups,
                scores=scores,
                person_ids=np.full(len(entries), -1, np.int64),
            )
        )
    return out
