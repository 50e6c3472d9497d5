"""The files of an ETH/UCY scene folder: ``obsmat.txt`` (trajectories), ``groups.txt`` (social
groups) and the homography; the bundled UCY scenes."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import DataError, SpecError, did_you_mean

ANNOTATION_HZ = 2.5
"""Annotation rate of ETH/UCY trajectories: one row per person every 0.4 s."""
FOOTPRINT_M = 0.6
"""Side of the square footprint box around a person, meters."""
IMAGE_SIZE = (720, 576)
"""(width, height) in pixels of the UCY videos (zara01, zara02, students03)."""

UCY_DIR = Path(__file__).resolve().parents[2] / "data" / "ucy"
"""The UCY scenes bundled with the package (files as published, with their credit README)."""
UCY_SCENES = ("zara01", "zara02", "students03")


def ucy_scene_dir(scene: str) -> Path:
    """The folder of a bundled UCY scene (one of :data:`UCY_SCENES`)."""
    if scene not in UCY_SCENES:
        raise SpecError(
            f"unknown UCY scene {scene!r}; {did_you_mean(scene, UCY_SCENES, 'bundled scenes:')}"
        )
    path = UCY_DIR / scene
    if not (path / "obsmat.txt").is_file():
        raise DataError(f"{path}: bundled UCY scene missing (is the package data installed?)")
    return path


_COLUMNS = ("frame", "id", "pos_x", "pos_z", "pos_y", "v_x", "v_z", "v_y")


@dataclass(frozen=True, eq=False)
class ObsMat:
    """The rows of an ``obsmat.txt``, sorted by (frame, person id).

    Attributes:
        path: the file read.
        frames: ``int64[N]`` video frame index per row.
        person_ids: ``int64[N]`` person id per row.
        positions: ``float64[N, 2]`` ground-plane position ``(pos_x, pos_y)``, meters.
        velocities: ``float64[N, 2]`` ground-plane velocity ``(v_x, v_y)``, m/s.
        frame_step: video frames between annotation steps: the most common gap between
            consecutive distinct annotated frames (the smallest of equally common ones; 10
            for UCY, 1 if the file has a single frame). Real files have irregular gaps (a
            scene annotated every 6 frames with a few gaps of 395, 112 or 54 frames), so
            neither their gcd nor their minimum is the annotation rate.
        steps: ``int64[N]`` annotation step of each row, ``(frame - first_frame) /
            frame_step`` rounded to the nearest integer (halves up): a frame off the grid
            goes to the nearest step.
    """

    path: str
    frames: np.ndarray
    person_ids: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    frame_step: int
    steps: np.ndarray

    def __len__(self) -> int:
        return int(self.frames.shape[0])

    @property
    def ids(self) -> np.ndarray:
        """``int64[P]``: the distinct person ids, sorted."""
        return np.unique(self.person_ids)

    @property
    def fps(self) -> float:
        """Video frame rate implied by the 2.5 Hz annotation rate, frames per second."""
        return self.frame_step * ANNOTATION_HZ


def _obsmat_error(path: Path | str, lineno: int, msg: str, unit: str = "line") -> DataError:
    return DataError(f"{path}: {unit} {lineno}: {msg}")


def read_obsmat(path: str | Path) -> ObsMat:
    """Read an ``obsmat.txt`` (8 whitespace-separated numeric columns, see the module doc).

    Blank lines are skipped. Raises :class:`DataError` naming the file, the line and the column
    for a line without 8 values, a value that is not a finite number, a frame or id that is not
    a non-negative integer, or a person appearing twice in one frame.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except UnicodeDecodeError as exc:
        raise DataError(f"{path}: not a text file ({exc})") from None
    linenos: list[int] = []
    tokens: list[str] = []
    for lineno, line in enumerate(text.splitlines(), 1):
        parts = line.split()
        if not parts:
            continue
        if len(parts) != 8:
            raise _obsmat_error(
                path,
                lineno,
                f"expected 8 whitespace-separated columns ({' '.join(_COLUMNS)}), got {len(parts)}",
            )
        linenos.append(lineno)
        tokens.extend(parts)
    if not linenos:
        raise DataError(f"{path}: no rows; expected lines of 8 columns ({' '.join(_COLUMNS)})")
    try:
        values = np.array(tokens, dtype=np.float64).reshape(-1, 8)
    except ValueError:
        for k, tok in enumerate(tokens):
            try:
                float(tok)
            except ValueError:
                row, col = divmod(k, 8)
                raise _obsmat_error(
                    path,
                    linenos[row],
                    f"column {col + 1} ({_COLUMNS[col]}): expected a number, got {tok!r}",
                ) from None
        raise  # pragma: no cover - every token converted one by one
    return obsmat_from_rows(values, path, linenos)


def obsmat_from_rows(
    values: np.ndarray, path: str | Path = "<memory>", linenos: list[int] | None = None
) -> ObsMat:
    """An :class:`ObsMat` from the rows of an ``obsmat.txt`` already in memory.

    :func:`read_obsmat` parses the file and calls this; a writer that holds the rows (the
    simulator's ETH/UCY export) calls it directly and gets what reading its file back gives.

    Args:
        values: ``float64[N, 8]``, the columns ``frame id pos_x pos_z pos_y v_x v_z v_y``
            (meters, m/s), any row order, N >= 1.
        path: the file (or a name of the in-memory source) errors name.
        linenos: the file line of each row, for the errors; None: errors name the row index.

    Raises:
        DataError: a value that is not a finite number, a frame or id that is not a
            non-negative integer, a person twice in one frame, no rows or not 8 columns.
    """
    values = np.asarray(values, np.float64)
    if values.ndim != 2 or values.shape[1] != 8:
        raise DataError(
            f"{path}: expected rows of 8 columns ({' '.join(_COLUMNS)}), got an array of shape {values.shape}"
        )
    if values.shape[0] == 0:
        raise DataError(f"{path}: no rows; expected lines of 8 columns ({' '.join(_COLUMNS)})")
    unit = "line" if linenos is not None else "row"
    if linenos is None:
        linenos = list(range(values.shape[0]))
    finite = np.isfinite(values)
    if not finite.all():
        row, col = np.argwhere(~finite)[0]
        raise _obsmat_error(
            path,
            linenos[row],
            f"column {col + 1} ({_COLUMNS[col]}): expected a finite number, got {values[row, col]}",
            unit,
        )
    for col in (0, 1):
        v = values[:, col]
        bad = (v != np.round(v)) | (v < 0)
        if bad.any():
            row = int(np.argmax(bad))
            raise _obsmat_error(
                path,
                linenos[row],
                f"column {col + 1} ({_COLUMNS[col]}): expected a non-negative integer, got {v[row]}",
                unit,
            )
    frames = values[:, 0].astype(np.int64)
    ids = values[:, 1].astype(np.int64)
    order = np.lexsort((ids, frames))
    f_sorted, i_sorted = frames[order], ids[order]
    dup = (np.diff(f_sorted) == 0) & (np.diff(i_sorted) == 0)
    if dup.any():
        k = int(np.argmax(dup))
        rows = np.sort(order[k : k + 2])
        raise _obsmat_error(
            path,
            linenos[rows[1]],
            f"person {i_sorted[k]} appears twice at frame {f_sorted[k]} (also on {unit} {linenos[rows[0]]})",
            unit,
        )
    step = annotation_step(f_sorted)
    steps = (2 * (f_sorted - f_sorted[0]) + step) // (2 * step)  # nearest step, halves up
    values = values[order]
    # Two rows of one person snapped onto one step: keep the one nearer the grid.
    keep = _nearest_per_step(i_sorted, steps, np.abs(f_sorted - (f_sorted[0] + steps * step)))
    order2 = np.lexsort((i_sorted[keep], steps[keep]))
    keep = keep[order2]
    return ObsMat(
        path=str(path),
        frames=f_sorted[keep],
        person_ids=i_sorted[keep],
        positions=np.ascontiguousarray(values[keep][:, [2, 4]]),
        velocities=np.ascontiguousarray(values[keep][:, [5, 7]]),
        frame_step=step,
        steps=steps[keep],
    )


def annotation_step(frames: np.ndarray) -> int:
    """The annotation step of ``int[N]`` frame indices, in video frames: the most common gap
    between consecutive distinct frames (the smallest of equally common ones), 1 for fewer
    than two distinct frames."""
    distinct = np.unique(np.asarray(frames, np.int64))
    if distinct.size < 2:
        return 1
    gaps, counts = np.unique(np.diff(distinct), return_counts=True)
    return int(gaps[np.argmax(counts)])  # np.unique sorts: argmax takes the smallest of ties


def _nearest_per_step(ids: np.ndarray, steps: np.ndarray, off_grid: np.ndarray) -> np.ndarray:
    """``int64[M]`` row indices keeping, for each (person, step), the row nearest the grid
    (the earlier row on a tie)."""
    order = np.lexsort((np.arange(ids.size), off_grid, steps, ids))
    a, b = ids[order], steps[order]
    first = np.ones(order.size, bool)
    first[1:] = (a[1:] != a[:-1]) | (b[1:] != b[:-1])
    return np.sort(order[first])


def read_groups(path: str | Path, known_ids=None) -> list[list[int]]:
    """Read a ``groups.txt``: the social groups of >= 2 people, lists of person ids.

    Lines are merged when they share an id (union-find), blank lines and repeated ids are
    ignored, and a single-token first line is a count header and skipped. Single-person lines
    elsewhere add nobody to a group. If ``known_ids`` (e.g. the ids of ``obsmat.txt``) is
    given, ids outside it are dropped. Groups are sorted by their smallest id, members
    ascending. Raises :class:`DataError` (file, line, token) for a token that is not a
    non-negative integer.
    """
    path = Path(path)
    lines: list[tuple[int, list[int]]] = []
    for lineno, line in enumerate(path.read_text().splitlines(), 1):
        parts = line.split()
        if not parts:
            continue
        ids: list[int] = []
        for tok in parts:
            if not tok.isdigit():
                raise DataError(
                    f"{path}: line {lineno}: expected person ids (non-negative integers), got {tok!r}"
                )
            ids.append(int(tok))
        lines.append((lineno, ids))
    if lines and len(lines[0][1]) == 1:
        lines = lines[1:]  # count header (students03: "103")
    return merge_groups([ids for _, ids in lines], known_ids)


def merge_groups(lines, known_ids=None) -> list[list[int]]:
    """The social groups of >= 2 people from lines of person ids (the lines of a
    ``groups.txt`` without its count header, or a writer's groups in memory).

    Lines that share an id are merged (union-find), repeated ids ignored, single-id lines
    add nobody to a group; with ``known_ids`` (``int[P]``) ids outside it are dropped.
    Returns groups sorted by their smallest id, members ascending.
    """
    known = (
        None if known_ids is None else {int(i) for i in np.asarray(known_ids).reshape(-1).tolist()}
    )

    parent: dict[int, int] = {}

    def find(x: int) -> int:
        root = x
        while parent[root] != root:
            root = parent[root]
        while parent[x] != root:
            parent[x], x = root, parent[x]
        return root

    for ids in lines:
        ids = [int(i) for i in ids]
        if known is not None:
            ids = [i for i in ids if i in known]
        for i in ids:
            parent.setdefault(i, i)
        for i in ids[1:]:
            a, b = find(ids[0]), find(i)
            if a != b:
                parent[max(a, b)] = min(a, b)
    members: dict[int, list[int]] = {}
    for i in parent:
        members.setdefault(find(i), []).append(i)
    groups = [sorted(m) for m in members.values() if len(m) >= 2]
    return sorted(groups)


def read_homography(path: str | Path) -> np.ndarray:
    """Read a 3x3 homography (image ``(row, col)`` -> world meters): ``float64[3, 3]``."""
    path = Path(path)
    rows = [line.split() for line in path.read_text().splitlines() if line.strip()]
    try:
        H = np.array([[float(v) for v in r] for r in rows], dtype=np.float64)
    except ValueError as exc:
        raise DataError(f"{path}: expected a 3x3 matrix of numbers: {exc}") from None
    if H.shape != (3, 3) or not np.isfinite(H).all():
        raise DataError(
            f"{path}: expected a 3x3 matrix of finite numbers, got {len(rows)} rows {[len(r) for r in rows]}"
        )
    if abs(np.linalg.det(H)) < 1e-15:
        raise DataError(f"{path}: the homography is singular (determinant {np.linalg.det(H):.3g})")
    return H


def default_homography(scene_dir: str | Path) -> Path:
    """The homography file of a scene folder: ``H-old.txt`` if present, else ``H.txt``."""
    scene_dir = Path(scene_dir)
    for name in ("H-old.txt", "H.txt"):
        if (scene_dir / name).is_file():
            return scene_dir / name
    raise DataError(f"{scene_dir}: no homography file (expected H-old.txt or H.txt)")


def world_to_image(H: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Project ground-plane points ``float[..., 2]`` (meters) to pixels ``float64[..., 2]``
    ordered ``(x = col, y = row)``, with the inverse of the image -> world homography ``H``
    (which maps ``(row, col)``)."""
    xy = np.asarray(xy, np.float64)
    Hinv = np.linalg.inv(H)
    p = xy @ Hinv[:, :2].T + Hinv[:, 2]
    rc = p[..., :2] / p[..., 2:3]
    return rc[..., ::-1].copy()
