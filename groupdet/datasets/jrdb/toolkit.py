"""The JRDB toolkit's social-grouping exchange files, ``gt_group.txt`` and ``det_group.txt``.

One row per box, 9 space-separated columns::

    seq_id keyframe x1 y1 x2 y2 group_id action_id score

- ``seq_id``: index of the sequence in the **sorted** list of the split's sequence names.
- ``keyframe``: frame index of the key frame (15, 30, 45, ...).
- ``x1 y1 x2 y2``: the box in pixels of the stitched panorama.
- ``group_id``: group id, unique per group within a key frame: a ground truth's
  ``cluster_ids`` (the labels' ``cluster_ID``, unchanged, as the toolkit's own GT conversion
  script writes them) where it has them, else ``groups + 1`` (so > 0); predictions
  ``groups + 1``. The toolkit's group assignment is indexed by these ids and breaks ties
  by them, so the same partition under other ids can score differently.
- ``action_id``: unused by the grouping tasks; written as 1, the "don't care" value of the
  toolkit's own GT conversion script (its README asks for values > 0).
- ``score``: in GT the difficulty (written 0: not difficult), in detections the box
  confidence.

:func:`toolkit_files` formats both files (:class:`ToolkitFiles`, their text),
:meth:`ToolkitFiles.write` / :func:`write_toolkit_files` write them atomically;
:func:`read_toolkit_file` reads either back into :class:`~groupdet.tracks.KeyFrameBoxes`
records and reports malformed input as :class:`~groupdet.errors.DataError` naming the file,
the line and the column. :meth:`ToolkitFiles.frames` reads the text the same way without a
file: ``groupdet eval`` scores exactly what it writes (the boxes and scores as written, x
clipped, the file's ids), so its JRDB AP equals ``groupdet jrdb-eval`` on its files by
construction.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import DataError
from ...fileio import atomic_write_text
from ...params import Options, check_value
from ...tracks import KeyFrameBoxes, TrackWindow

__all__ = [
    "COLUMNS",
    "GT_FILE",
    "DET_FILE",
    "ACTION_ID",
    "FILE_KIND",
    "ToolkitFiles",
    "toolkit_files",
    "toolkit_group_ids",
    "sequence_ids",
    "write_toolkit_files",
    "read_toolkit_file",
    "parse_toolkit_text",
    "format_rows",
    "panorama_width",
]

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


def toolkit_group_ids(frame: KeyFrameBoxes) -> np.ndarray:
    """``int64[m]``: the ``group_id`` column of ``frame``'s rows: its ``cluster_ids`` (the
    labels' own ids) where it has them, else ``groups + 1``."""
    if frame.cluster_ids is not None:
        return frame.cluster_ids
    return frame.groups + 1


def sequence_ids(names: Iterable[str]) -> dict[str, int]:
    """Sequence name -> toolkit ``seq_id``: its index in the sorted list of ``names``."""
    return {name: i for i, name in enumerate(sorted(set(names)))}


def format_rows(
    frames: Sequence[KeyFrameBoxes],
    seq_ids: dict[str, int],
    kind: str,
    image_width: float | None = None,
) -> list[str]:
    """The toolkit rows (without newline) of ``frames``, sorted by ``(seq_id, keyframe)``,
    boxes in their input order.

    Args:
        frames: key frames; ``boxes`` ``float32[m, 4]`` xyxy pixels; the ``group_id``
            column is :func:`toolkit_group_ids` (``cluster_ids`` as they are where given,
            else ``groups + 1``), non-negative.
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
        ids = toolkit_group_ids(frame)
        if ids.size and int(ids.min()) < 0:
            what = "cluster_ID" if frame.cluster_ids is not None else "group"
            raise DataError(
                f"{kind}: sequence {frame.sequence!r}, key frame {frame.key_frame}: {what} {int(ids.min())}: "
                "the JRDB toolkit needs non-negative group ids"
            )
        if kind == "det" and not np.all(np.isfinite(frame.scores)):
            raise DataError(f"det: key frame {frame.key}: scores must be finite")
        keep = (boxes[:, 2] > boxes[:, 0]) & (boxes[:, 3] > boxes[:, 1])
        for i in np.nonzero(keep)[0]:
            x1, y1, x2, y2 = boxes[i]
            last = _num(frame.scores[i]) if kind == "det" else "0"
            rows.append(
                f"{sid} {kf} {_num(x1)} {_num(y1)} {_num(x2)} {_num(y2)} {int(ids[i])} {ACTION_ID} {last}"
            )
    return rows


@dataclass(frozen=True)
class ToolkitFiles:
    """The text of a ``gt_group.txt`` and a ``det_group.txt`` (rows ending in newlines)."""

    gt: str
    det: str

    @classmethod
    def from_rows(cls, gt_rows: Sequence[str], det_rows: Sequence[str]) -> ToolkitFiles:
        """The files of :func:`format_rows` rows, one per line."""
        return cls(gt="".join(r + "\n" for r in gt_rows), det="".join(r + "\n" for r in det_rows))

    def frames(self) -> tuple[list[KeyFrameBoxes], list[KeyFrameBoxes]]:
        """Both texts read back as :func:`read_toolkit_file` reads the written files:
        ``(gt, det)``; an empty text gives no key frames."""
        return parse_toolkit_text(self.gt, "gt", GT_FILE), parse_toolkit_text(
            self.det, "det", DET_FILE
        )

    def write(self, out_dir: str | os.PathLike) -> tuple[Path, Path]:
        """Write ``out_dir/gt_group.txt`` and ``out_dir/det_group.txt`` (``out_dir`` created
        if missing), each to a temporary file renamed over the target; returns the paths."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        gt_path = out / GT_FILE
        det_path = out / DET_FILE
        atomic_write_text(gt_path, self.gt)
        atomic_write_text(det_path, self.det)
        return gt_path, det_path


def toolkit_files(
    gt: Sequence[KeyFrameBoxes],
    det: Sequence[KeyFrameBoxes],
    sequences: Sequence[str] | None = None,
    image_width: float | None = None,
) -> ToolkitFiles:
    """The two toolkit files of ``gt`` and ``det`` (see :func:`format_rows`).

    Args:
        gt: ground-truth key frames (pixels).
        det: predicted key frames (pixels), scores = box confidences.
        sequences: the split's sequence names; ``seq_id`` is the index in their sorted
            list. Default: the sorted names that occur in ``gt`` and ``det``.
        image_width: panorama width in pixels (3760 for JRDB) to clip x to, or None.
    """
    seq_ids = sequence_ids(
        sequences if sequences is not None else (f.sequence for f in (*gt, *det))
    )
    return ToolkitFiles.from_rows(
        format_rows(gt, seq_ids, "gt", image_width), format_rows(det, seq_ids, "det", image_width)
    )


def write_toolkit_files(
    out_dir: str | os.PathLike,
    gt: Sequence[KeyFrameBoxes],
    det: Sequence[KeyFrameBoxes],
    sequences: Sequence[str] | None = None,
    image_width: float | None = None,
) -> tuple[Path, Path]:
    """Write ``gt_group.txt`` and ``det_group.txt`` of ``gt`` and ``det`` into ``out_dir``
    (:func:`toolkit_files`, then :meth:`ToolkitFiles.write`); returns their paths."""
    return toolkit_files(gt, det, sequences, image_width).write(out_dir)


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
    frames = parse_toolkit_text(text, kind, str(path))
    if not frames:
        raise DataError(
            f"{path}: empty file, expected rows of {len(COLUMNS)} space-separated columns ({' '.join(COLUMNS)})"
        )
    return frames


def parse_toolkit_text(text: str, kind: str, source: str) -> list[KeyFrameBoxes]:
    """The key frames of a toolkit file's ``text``, as :func:`read_toolkit_file` returns
    them (an empty text gives ``[]``); errors name ``source`` as the file."""
    check_value(kind, [FILE_KIND], "kind")
    frames: dict[tuple[int, int], list[tuple[float, float, float, float, int, float]]] = {}
    for lineno, line in enumerate(text.splitlines(), start=1):
        tokens = line.split()
        if not tokens:
            continue
        if len(tokens) != len(COLUMNS):
            raise DataError(
                f"{source}: line {lineno}: expected {len(COLUMNS)} space-separated columns "
                f"({' '.join(COLUMNS)}), got {len(tokens)}"
            )
        values: list[float | int] = []
        for col, (name, tok) in enumerate(zip(COLUMNS, tokens)):
            where = f"{source}: line {lineno}, column {col + 1} ({name})"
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
    out: list[KeyFrameBoxes] = []
    for (sid, kf), entries in frames.items():
        arr = np.asarray([e[:4] for e in entries], np.float32)
        groups = np.asarray([e[4] for e in entries], np.int64)
        scores = (
            np.asarray([e[5] for e in entries], np.float32)
            if kind == "det"
            else np.ones(len(entries), np.float32)
        )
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
