"""ETH/UCY ("BIWI format") scene folders: trajectories with social-group labels.

A scene folder holds (see ``groupdet/data/ucy/README.md``):

- ``obsmat.txt``: 8 whitespace-separated columns per row,
  ``frame id pos_x pos_z pos_y v_x v_z v_y``; positions in meters on the ground plane,
  velocities in m/s (``pos_z``, ``v_z`` unused). ``frame`` is a video frame index; rows come
  every ``frame_step`` video frames (10 for UCY), i.e. at 2.5 Hz (0.4 s per annotation step).
  The step is the most common gap between annotated frames (real files have a few irregular
  gaps); a frame off the grid goes to the nearest step.
- ``groups.txt``: one group per line, whitespace-separated person ids; people on no line walk
  alone. Overlapping lines are merged (union-find), blank lines and repeated ids ignored, and a
  single-token *first* line is a count header (students03 starts with ``103``, the number of
  group lines that follow) and skipped.
- ``H.txt`` and/or ``H-old.txt``: a 3x3 homography image -> world,
  ``[x, y, 1]^T ~ H [row, col, 1]^T``. Default rule: ``H-old.txt`` when the folder has one,
  else ``H.txt`` (zara02's ``H.txt`` is a copy of zara01's and wrong; students03's ``H-old.txt``
  is the one matching its ``obsmat.txt``; zara01 only has ``H.txt``).

Windows follow the ETH/UCY evaluation protocol (``docs/metrics.md``): ``window_steps`` = 15 annotation
steps (6 s) ending at a key frame, a key frame every ``key_every`` = 5 steps (2 s). The step
grid is regular in time, ``first_frame + frame_step * i``; the first key frame is the step
``window_steps - 1`` (the first one with a full window behind it) and every grid step
``key_every`` later up to the last annotated frame. A key frame nobody is annotated at is not
a window (there is nothing to group) and is skipped. The nodes are the people present at the key frame, their tracks
their boxes in the window (gaps allowed); ground truth: the labelled groups restricted to the
people present, everyone else a singleton.

Boxes:

- ``mode="world"``: an axis-aligned square footprint of ``FOOTPRINT_M`` = 0.6 m centred on the
  person, xyxy in meters (``x`` = ``pos_x``, ``y`` = ``pos_y``), ``image_size=None``.
- ``mode="image"``: the footprint's four corners projected with the inverse homography to
  ``(row, col)``; the box is the enclosing axis-aligned pixel box (``x`` = col, ``y`` = row),
  optionally extended upwards (towards smaller rows) by ``body_height`` meters times the local
  scale, where the local scale (px/m) is ``sqrt(area of the projected footprint) / 0.6``. Boxes
  are not clipped to the image (a few people stand at its border).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError, DataError, SpecError, did_you_mean
from ..params import Interval, Options, check_params
from ..tracks import Sample, TrackWindow, key_frame_boxes

__all__ = [
    "ANNOTATION_HZ",
    "FOOTPRINT_M",
    "IMAGE_SIZE",
    "ObsMat",
    "read_obsmat",
    "obsmat_from_rows",
    "read_groups",
    "merge_groups",
    "read_homography",
    "default_homography",
    "world_to_image",
    "load_biwi",
    "scene_samples",
    "scene_statistics",
    "UCY_DIR",
    "UCY_SCENES",
    "ucy_scene_dir",
]

ANNOTATION_HZ = 2.5
"""Annotation rate of ETH/UCY trajectories: one row per person every 0.4 s."""
FOOTPRINT_M = 0.6
"""Side of the square footprint box around a person, meters."""
IMAGE_SIZE = (720, 576)
"""(width, height) in pixels of the UCY videos (zara01, zara02, students03)."""

UCY_DIR = Path(__file__).resolve().parent.parent / "data" / "ucy"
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


def _footprint_boxes(
    positions: np.ndarray, mode: str, H: np.ndarray | None, body_height: float | None
) -> np.ndarray:
    """``float64[N, 4]`` xyxy boxes (meters or pixels) of the 0.6 m footprints at ``positions``."""
    half = FOOTPRINT_M / 2
    if mode == "world":
        return np.concatenate([positions - half, positions + half], axis=1)
    offsets = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])
    corners = world_to_image(H, positions[:, None, :] + offsets[None])  # [N, 4, 2] (x, y) px
    lo, hi = corners.min(axis=1), corners.max(axis=1)
    boxes = np.concatenate([lo, hi], axis=1)
    if body_height is not None:
        x, y = corners[..., 0], corners[..., 1]
        area = 0.5 * np.abs(np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1))
        scale = np.sqrt(area) / FOOTPRINT_M  # px per meter at the person
        boxes[:, 1] -= body_height * scale
    return boxes


def _scene_files(scene_dir: Path) -> tuple[Path, Path]:
    if not scene_dir.is_dir():
        raise DataError(
            f"{scene_dir}: not a scene folder (expected a folder with obsmat.txt and groups.txt)"
        )
    obsmat, groups = scene_dir / "obsmat.txt", scene_dir / "groups.txt"
    for f in (obsmat, groups):
        if not f.is_file():
            raise DataError(
                f"{scene_dir}: missing {f.name} (a BIWI/UCY scene folder has obsmat.txt and groups.txt)"
            )
    return obsmat, groups


#: Accepted values of :func:`load_biwi`'s options (:mod:`groupdet.params`).
LOAD_CONSTRAINTS = {
    "mode": [Options("world", "image")],
    "window_steps": [Interval(int, 1, None)],
    "key_every": [Interval(int, 1, None)],
    "body_height": [None, Interval(float, 0, math.inf, closed="neither")],
}


def load_biwi(
    scene_dir: str | Path,
    mode: str = "world",
    homography: str | Path | None = None,
    body_height: float | None = None,
    window_steps: int = 15,
    key_every: int = 5,
    progress: bool = False,
    image_size: tuple[int, int] = IMAGE_SIZE,
) -> list[Sample]:
    """Load a BIWI/UCY scene folder as detector windows (see the module doc for the protocol).

    Args:
        scene_dir: folder with ``obsmat.txt``, ``groups.txt`` and (for ``mode="image"``) a
            homography file.
        mode: ``"world"`` (0.6 m square footprints in meters) or ``"image"`` (their enclosing
            pixel boxes through the homography).
        homography: image mode only: a file name inside ``scene_dir`` or a path; default
            :func:`default_homography` (``H-old.txt`` if present, else ``H.txt``).
        body_height: image mode only: extend each box upwards by this height in meters at the
            local scale (1.7 for oblique views); ``None`` keeps the footprint box.
        window_steps: annotation steps per window, key frame included (15 = 6 s).
        key_every: annotation steps between key frames (5 = 2 s).
        progress: show a tqdm progress bar over key frames.
        image_size: image mode only: ``(width, height)`` in pixels (720 x 576 for UCY).

    Returns:
        Samples sorted by key frame; ``window.frames`` are video frame indices (``fps`` =
        video frames per second, 25 for UCY), ``source="biwi"``, ``sequence`` = the folder
        name; ``gt`` = the key-frame boxes with the group labels.
    """
    check_params(
        {
            "mode": mode,
            "window_steps": window_steps,
            "key_every": key_every,
            "body_height": body_height,
        },
        LOAD_CONSTRAINTS,
    )
    if mode == "world" and (homography is not None or body_height is not None):
        raise ConfigError("mode", "homography and body_height apply to mode='image' only")
    scene_dir = Path(scene_dir)
    obsmat_path, groups_path = _scene_files(scene_dir)
    obs = read_obsmat(obsmat_path)
    H = None
    if mode == "image":
        if homography is None:
            hpath = default_homography(scene_dir)
        else:
            hpath = Path(homography)
            if not hpath.is_absolute() and (scene_dir / hpath).is_file():
                hpath = scene_dir / hpath
        if not hpath.is_file():
            raise DataError(f"{hpath}: homography file not found")
        H = read_homography(hpath)
    groups = read_groups(groups_path, known_ids=obs.ids)
    return scene_samples(
        obs,
        groups,
        scene_dir.name,
        mode=mode,
        homography=H,
        body_height=body_height,
        window_steps=window_steps,
        key_every=key_every,
        progress=progress,
        image_size=image_size,
    )


def scene_samples(
    obs: ObsMat,
    groups: list[list[int]],
    sequence: str,
    mode: str = "world",
    homography: np.ndarray | None = None,
    body_height: float | None = None,
    window_steps: int = 15,
    key_every: int = 5,
    progress: bool = False,
    image_size: tuple[int, int] = IMAGE_SIZE,
) -> list[Sample]:
    """The protocol's windows of a scene already in memory: the one implementation behind
    :func:`load_biwi` (which reads the files first) and the simulator's in-memory ETH/UCY
    export (``simcrowd generate --formats windows``).

    Args:
        obs: the rows (:func:`read_obsmat` or :func:`obsmat_from_rows`).
        groups: the groups, lists of person ids (:func:`read_groups` or :func:`merge_groups`,
            restricted to ``obs.ids``).
        sequence: the windows' ``sequence`` name (``load_biwi``: the folder's name).
        mode, body_height, window_steps, key_every, progress, image_size: as
            :func:`load_biwi`.
        homography: image mode: the ``float64[3, 3]`` image -> world matrix; None in world mode.

    Returns:
        Samples sorted by key frame (see :func:`load_biwi`), ``source="biwi"``.
    """
    check_params(
        {
            "mode": mode,
            "window_steps": window_steps,
            "key_every": key_every,
            "body_height": body_height,
        },
        LOAD_CONSTRAINTS,
    )
    if mode == "image" and homography is None:
        raise ConfigError("homography", "mode='image' needs the image -> world homography")
    if mode == "world" and (homography is not None or body_height is not None):
        raise ConfigError("mode", "homography and body_height apply to mode='image' only")
    H = homography
    label_of = {pid: g for g, members in enumerate(groups) for pid in members}

    boxes_all = _footprint_boxes(obs.positions, mode, H, body_height).astype(np.float32)
    step = obs.frame_step
    first = int(obs.frames[0])
    step_idx = obs.steps  # int64[N], the annotation step of each row (off-grid frames snapped)
    n_steps = int(step_idx[-1]) + 1
    # Row lookup per step: rows are sorted by frame, so each step is a contiguous slice.
    starts = np.searchsorted(step_idx, np.arange(n_steps + 1))
    key_steps = range(window_steps - 1, n_steps, key_every)

    unit = "pixels" if mode == "image" else "meters"
    size = (float(image_size[0]), float(image_size[1])) if mode == "image" else None
    iterator = key_steps
    if progress:
        from tqdm.auto import tqdm

        iterator = tqdm(key_steps, desc=f"biwi {sequence}", unit="window", disable=None)
    samples: list[Sample] = []
    T = window_steps
    for ks in iterator:
        lo, hi = starts[ks], starts[ks + 1]
        people = obs.person_ids[lo:hi]  # sorted ids present at the key frame
        n = people.shape[0]
        if n == 0:
            continue  # nobody annotated: nothing to group, not a window
        boxes = np.full((n, T, 4), np.nan, np.float32)
        present = np.zeros((n, T), bool)
        w0 = ks - T + 1
        rlo, rhi = starts[max(w0, 0)], hi
        if n:
            rows = np.arange(rlo, rhi)
            col = np.searchsorted(people, obs.person_ids[rows])
            col_ok = (col < n) & (people[np.minimum(col, n - 1)] == obs.person_ids[rows])
            rows, col = rows[col_ok], col[col_ok]
            t = step_idx[rows] - w0
            boxes[col, t] = boxes_all[rows]
            present[col, t] = True
        groups_w = _window_groups(people, label_of)
        window = TrackWindow(
            boxes=boxes,
            present=present,
            person_ids=people,
            frames=first + step * np.arange(w0, ks + 1),
            groups=groups_w,
            image_size=size,
            wrap=False,
            units=unit,
            fps=obs.fps,
            source="biwi",
            sequence=sequence,
        )
        samples.append(Sample(window=window, gt=key_frame_boxes(window)))
    return samples


def _window_groups(people: np.ndarray, label_of: dict[int, int]) -> np.ndarray:
    """``int64[n]`` labels: the labelled groups restricted to ``people``, the rest singletons.

    A labelled group with a single member present is a singleton too. Labels are the
    canonical 0, 1, ... in order of first appearance."""
    raw = [label_of.get(int(p), -1 - k) for k, p in enumerate(people.tolist())]
    counts = Counter(raw)
    out = np.empty(len(raw), np.int64)
    seen: dict[object, int] = {}
    for k, lab in enumerate(raw):
        key = lab if (lab >= 0 and counts[lab] >= 2) else ("alone", k)
        out[k] = seen.setdefault(key, len(seen))
    return out


def scene_statistics(scene_dir: str | Path) -> dict:
    """The statistics of a scene folder, as tabulated in ``groupdet/data/ucy/README.md``.

    Returns a dict:
        ``people``: distinct person ids in ``obsmat.txt``;
        ``groups``: groups of >= 2 people (after merging overlapping lines);
        ``group_sizes``: ``{size: count}``;
        ``alone``: people in no group;
        ``mean_people_per_step``: rows / distinct annotated frames;
        ``median_group_distance_m``: median over the pairs of members of a group of their
            mean distance (meters) over the frames both are annotated in (pairs never
            annotated together are left out).
    """
    scene_dir = Path(scene_dir)
    obsmat_path, groups_path = _scene_files(scene_dir)
    obs = read_obsmat(obsmat_path)
    ids = obs.ids
    groups = read_groups(groups_path, known_ids=ids)
    # Position table [person, step] for the pair distances.
    step_idx = obs.steps
    col = np.searchsorted(ids, obs.person_ids)
    table = np.full((ids.size, int(step_idx[-1]) + 1, 2), np.nan)
    table[col, step_idx] = obs.positions
    pair_means = []
    for members in groups:
        rows = table[np.searchsorted(ids, members)]
        for a in range(len(members)):
            for b in range(a + 1, len(members)):
                d = np.linalg.norm(rows[a] - rows[b], axis=1)
                d = d[np.isfinite(d)]
                if d.size:
                    pair_means.append(float(d.mean()))
    in_groups = sum(len(g) for g in groups)
    return {
        "people": int(ids.size),
        "groups": len(groups),
        "group_sizes": dict(sorted(Counter(len(g) for g in groups).items())),
        "alone": int(ids.size - in_groups),
        "mean_people_per_step": len(obs) / int(np.unique(obs.frames).size),
        "median_group_distance_m": float(np.median(pair_means)) if pair_means else float("nan"),
    }
